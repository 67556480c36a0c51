"""One error model for every command (issue 10, class 10): a mistake of the user is
found before any work starts and exits 1 (the program) or 2 (the call: options,
files); anything else that goes wrong is a bug of PCBL, reported as an internal error
with exit 3, whatever the command -- never dressed up as bad usage.  Files that
cannot be written (a full disk: /dev/full) are bad usage, exit 2, without a
traceback."""
from __future__ import annotations

import errno
import io
import os

import pytest
from conftest import ROOT

from pcbl.cli import commands as cli
from sim2d import cart, genghis

GENGHIS = str(ROOT / "controllers" / "genghis" / "genghis.pcbl")
LEARNER = str(ROOT / "controllers" / "genghis" / "learned_gait.pcbl")
FOLLOW = str(ROOT / "controllers" / "examples" / "cart_follow.pcbl")
BUG = "pcbl: internal error: ValueError: a bug in the simulator — this is a bug in PCBL"


@pytest.fixture
def broken_simulators(monkeypatch):
    """Both simulators' step raise the ValueError a bug in them would."""
    def step(self, commands):
        raise ValueError("a bug in the simulator")

    monkeypatch.setattr(genghis.Genghis, "step", step)
    monkeypatch.setattr(cart.Cart, "step", step)


@pytest.mark.parametrize("argv", [
    ["run", GENGHIS, "--sim", "genghis", "--slices", "2"],
    ["run", FOLLOW, "--slices", "2"],
    ["run", GENGHIS, "--scenario", "inversion", "--slices", "2"],
    ["bench", "sim", "--slices", "2", "--repeat", "1"],
    ["bench", "genghis", "--slices", "2", "--repeat", "1"],
    ["experiment", "gait-speed", "--postures", "1", "--slices", "2", "--strategies", "tripod",
     "--quiet"],
    ["experiment", "gait-incompatible", "--runs", "1", "--slices", "2",
     "--algorithms", "qlearning", "--quiet"],
])
def test_a_bug_in_the_simulator_is_an_internal_error_in_every_command(argv, broken_simulators,
                                                                       capsys):
    assert cli.main(argv) == cli.INTERNAL
    err = capsys.readouterr().err
    assert BUG in err and "please report it" in err and "Traceback" not in err


def test_a_bug_while_learning_is_an_internal_error(broken_simulators, tmp_path, capsys):
    out = tmp_path / "learned.pcbl"
    assert cli.main(["learn", LEARNER, "--out", str(out), "--slices", "2"]) == cli.INTERNAL
    assert BUG in capsys.readouterr().err


def test_a_learned_program_that_does_not_check_is_a_bug(monkeypatch, tmp_path, capsys):
    from pcbl import api

    monkeypatch.setattr(api.Session, "learned_program", lambda self, path: "behavior {")
    out = tmp_path / "learned.pcbl"
    assert cli.main(["learn", LEARNER, "--out", str(out), "--slices", "2"]) == cli.INTERNAL
    assert "internal error: RuntimeError: the learned program" in capsys.readouterr().err


@pytest.mark.parametrize("argv, code, message", [
    (["run", FOLLOW, "--option", "length=nan"], cli.USAGE, "cart option 'length' must be"),
    (["run", GENGHIS, "--scenario", "inversion", "--option", "cell=0"], cli.USAGE,
     "genghis option 'cell' must be a number in 1..6000, got 0"),
    (["run", GENGHIS, "--scenario", "inversion", "--upto", "nope"], cli.USAGE, "nope"),
    (["learn", FOLLOW, "--out", "x.pcbl"], cli.USAGE, "has no learner block"),
    (["bench", "genghis", "--terrain", "mud"], cli.USAGE, "--terrain must be one of"),
    (["experiment", "gait-speed", "--holes", "0.5"], cli.USAGE, "abrupt terrain only"),
    (["run", GENGHIS, "--scenario", "step-climb", "--slices", "3"], cli.ERRORS, "FAILED"),
])
def test_the_users_mistakes_stay_exit_1_or_2(argv, code, message, capsys, tmp_path,
                                             monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv) == code
    captured = capsys.readouterr()
    assert message in captured.out + captured.err
    assert "internal error" not in captured.err and "Traceback" not in captured.err


# -- files that cannot be written -----------------------------------------------------

FULL = "/dev/full"
needs_dev_full = pytest.mark.skipif(not os.path.exists(FULL), reason="no /dev/full")


@needs_dev_full
def test_a_trace_on_a_full_disk_is_a_clean_error(capsys):
    # the writes fail when a buffer is flushed: in the middle of the run
    assert cli.main(["run", FOLLOW, "--slices", "3000", "--trace", FULL]) == cli.USAGE
    err = capsys.readouterr().err
    assert "pcbl: error: cannot write '/dev/full': No space left on device" in err
    assert err.count("pcbl: error:") == 1 and "Traceback" not in err


@needs_dev_full
def test_a_short_trace_on_a_full_disk_fails_when_it_is_closed(capsys):
    assert cli.main(["run", FOLLOW, "--slices", "2", "--trace", FULL]) == cli.USAGE
    assert "No space left on device" in capsys.readouterr().err


@needs_dev_full
def test_learned_output_on_a_full_disk_is_a_clean_error(capsys):
    assert cli.main(["learn", LEARNER, "--out", FULL, "--slices", "2"]) == cli.USAGE
    assert "cannot write '/dev/full': No space left on device" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["run", FOLLOW, "--trace", "{dir}"],
    ["run", FOLLOW, "--trace", "{dir}/missing/t.jsonl"],
    ["run", FOLLOW, "--trace", "t\0.jsonl"],
    ["run", FOLLOW, "--plot", "{dir}"],
    ["run", FOLLOW, "--plot-position", "{dir}/missing/p.png"],
    ["run", GENGHIS, "--scenario", "inversion", "--plot", "{dir}"],
    ["learn", LEARNER, "--out", "{dir}"],
    ["learn", LEARNER, "--out", "{dir}/missing/l.pcbl"],
    ["experiment", "gait-speed", "--plot", "{dir}"],
])
def test_an_unwritable_output_is_refused_before_the_run(argv, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    argv = [a.replace("{dir}", str(tmp_path)) for a in argv]
    assert cli.main(argv) == cli.USAGE
    err = capsys.readouterr().err
    assert "pcbl: error: cannot write" in err and "Traceback" not in err


class _FullStream(io.StringIO):
    def write(self, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_standard_output_is_a_clean_error(monkeypatch, capsys):
    monkeypatch.setattr("sys.stdout", _FullStream())
    assert cli.main(["sims"]) == cli.USAGE
    assert "cannot write the standard output: No space left on device" in capsys.readouterr().err


def test_an_oserror_of_pcbl_itself_is_still_an_internal_error(monkeypatch, capsys):
    def broken(args):
        raise OSError(errno.EIO, "a bug reading a resource")

    monkeypatch.setitem(cli.COMMANDS, "sims", broken)
    assert cli.main(["sims"]) == cli.INTERNAL
    assert "internal error: OSError" in capsys.readouterr().err
