"""Everyday manners of the ``pcbl`` command: a file written is announced on stderr,
a long run shows progress on a terminal only, a run-time fault is printed once, a
scenario or a motor of another robot is refused or faults, help texts are plain text,
and docs/language.md lists every command."""
from __future__ import annotations

import argparse
import io
import itertools
import json
import os
import re
import sys

import pytest
from conftest import ROOT

from pcbl.cli import commands as cli
from pcbl.cli import progress
from sim2d.options import Range

BUMPER = str(ROOT / "controllers" / "examples" / "cart_bumper.pcbl")
GENGHIS = str(ROOT / "controllers" / "genghis" / "genghis.pcbl")
ARGOS = str(ROOT / "controllers" / "argos" / "argos.pcbl")

LEARNER = """\
robot cart
learner Drive {
  register last: float = 0.0
  feature near = sensor.position > 6.0
  motor drive {
    action slow: motor.force <- 0.0
    action push: motor.force <- 1.0
  }
  reward = sensor.position - last
  decide when slice % 2 == 0
  whenever true { last = sensor.position }
}
"""


def write(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


FAULTS_ONCE = """\
behavior Fragile {
  register r: float = 0.0
  whenever slice == 2 { r = 1 / (slice - 2) }
}
behavior Sturdy {
  every 2 { log "still running" }
}
"""


# -- wrote PATH -----------------------------------------------------------------------

def test_run_says_which_files_it_wrote_on_stderr(tmp_path, capsys, saved_figures):
    trace, plot, position = (str(tmp_path / n) for n in ("t.jsonl", "p.png", "x.png"))
    assert cli.main(["run", BUMPER, "--slices", "20", "--json", "--trace", trace,
                     "--plot", plot, "--plot-position", position]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["slices"] == 20          # stdout: the JSON alone
    assert [line for line in captured.err.splitlines() if line.startswith("wrote ")] == [
        f"wrote {trace}", f"wrote {plot}", f"wrote {position}"]
    assert all(os.path.exists(p) for p in (trace, plot, position))


def test_wrote_escapes_the_path_and_stays_with_quiet(tmp_path, capsys):
    trace = str(tmp_path / "a\nwrote b.jsonl")
    assert cli.main(["--quiet", "run", BUMPER, "--slices", "2", "--trace", trace]) == 0
    assert capsys.readouterr().err == f"wrote {str(tmp_path)}/a\\nwrote b.jsonl\n"


def test_learn_says_it_wrote_the_learned_program(tmp_path, capsys):
    out = str(tmp_path / "learned.pcbl")
    assert cli.main(["learn", write(tmp_path, "drive.pcbl", LEARNER), "--slices", "40",
                     "--out", out]) == 0
    captured = capsys.readouterr()
    assert captured.out == "learned for 40 slices (Drive: 5 rules)\n"
    assert captured.err == f"wrote {out}\n"
    assert cli.main(["learn", write(tmp_path, "drive.pcbl", LEARNER), "--slices", "40",
                     "--out", out, "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["out"] == out and captured.err == f"wrote {out}\n"


def test_experiment_plot_says_it_wrote_it(tmp_path, capsys, experiment_registry):
    import dataclasses

    @dataclasses.dataclass
    class Params:
        size: int = 2
        """How many."""
        RANGES = {"size": Range(int, 1, 10)}

    def plot(report, path):
        with open(path, "w", encoding="utf-8") as f:
            f.write("picture")

    experiment_registry.register(experiment_registry.Experiment(
        "tiny-plot", "a test experiment", Params, run=lambda p, progress=None: {"n": p.size},
        format=str, plot=plot))
    pytest.importorskip("matplotlib")
    out = str(tmp_path / "e.png")
    assert cli.main(["experiment", "tiny-plot", "--plot", out, "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out) == {"n": 2} and captured.err == f"wrote {out}\n"


# -- progress -------------------------------------------------------------------------

class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture
def ticking(monkeypatch):
    """The progress clock, 0.3 s later at each reading."""
    ticks = itertools.count(0.0, 0.3)
    monkeypatch.setattr(progress, "clock", lambda: next(ticks))


def test_progress_chunks_add_up_and_are_one_when_off(monkeypatch):
    ticks = itertools.count(0.0, 0.01)         # quick chunks: each one twice the last
    monkeypatch.setattr(progress, "clock", lambda: next(ticks))
    on = progress.Progress(1000, stream=Terminal())
    off = progress.Progress(1000, stream=io.StringIO())
    assert off.enabled is False and list(off.chunks(1000)) == [1000] and off.done == 1000
    sizes = list(on.chunks(1000))
    assert sum(sizes) == 1000 == on.done and sizes[:5] == [1, 2, 4, 8, 16]
    assert list(on.chunks(0)) == [] and list(progress.Progress(quiet=True).chunks(0)) == []


def test_progress_draws_after_a_delay_and_erases_itself(ticking):
    stream = Terminal()
    with progress.Progress(10, stream=stream) as line:
        line.advance(1)                        # at 0.3 s: too early to draw
        assert stream.getvalue() == ""
        for _ in range(9):
            line.advance(1)
    text = stream.getvalue()
    assert text.startswith("\r") and "\r10/10 slices (" in text and "slices/s)" in text
    drawn = text.split("\r")
    assert drawn[-1] == "" and drawn[-2].strip() == ""          # erased at the end
    assert "\n" not in text


def test_progress_is_silent_off_a_terminal_and_with_quiet(ticking):
    for line in (progress.Progress(5, stream=io.StringIO()),
                 progress.Progress(5, stream=Terminal(), quiet=True)):
        for _ in range(5):
            line.advance()
        line.text("run 1/2")
        line.clear()
        assert line.stream.getvalue() == ""


@pytest.fixture
def pty_stderr(monkeypatch):
    """A function that puts sys.stderr on a pseudo-terminal (called in the test itself:
    pytest's capture sets sys.stderr after the fixtures) and returns a function
    giving what the terminal received since it last asked."""
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    terminal = open(slave, "w", encoding="utf-8")
    os.set_blocking(master, False)

    def received() -> str:
        terminal.flush()
        chunks = []
        try:
            while data := os.read(master, 65536):
                chunks.append(data)
        except BlockingIOError:
            pass
        return b"".join(chunks).decode()

    def attach():
        monkeypatch.setattr(sys, "stderr", terminal)
        return received

    yield attach
    monkeypatch.undo()
    terminal.close()
    os.close(master)


def test_run_shows_progress_on_a_terminal(capsys, pty_stderr, ticking, tmp_path):
    received = pty_stderr()
    path = write(tmp_path, "once.pcbl", FAULTS_ONCE)
    assert cli.main(["run", path, "--slices", "12", "--json"]) == 0
    shown = received()
    assert "\r12/12 slices (" in shown
    assert shown.endswith("\r") and shown.split("\r")[-2].strip() == ""
    lines = [piece for piece in re.split(r"[\r\n]+", shown) if piece.strip()]
    assert [line for line in lines if "slices/s" not in line] == [   # erased before each
        "t=0 Sturdy: still running",
        f"{path}:3:25: runtime error: division by zero in Fragile at slice 2; behavior stopped",
        "      whenever slice == 2 { r = 1 / (slice - 2) }",
        "                            ^~~~~~~~~~~~~~~~~~~",
        *[f"t={t} Sturdy: still running" for t in (2, 4, 6, 8, 10)]]
    assert json.loads(capsys.readouterr().out)["slices"] == 12


def test_quiet_run_shows_no_progress_on_a_terminal(capsys, pty_stderr, ticking):
    received = pty_stderr()
    assert cli.main(["run", BUMPER, "--slices", "30", "--quiet"]) == 0
    assert cli.main(["--quiet", "run", BUMPER, "--slices", "30"]) == 0
    assert received() == ""


def test_scenario_and_learn_show_progress_on_a_terminal(capsys, pty_stderr, ticking, tmp_path):
    received = pty_stderr()
    cli.main(["run", GENGHIS, "--scenario", "abrupt", "--seed", "1", "--slices", "8"])
    assert "\r8/8 slices (" in received()
    cli.main(["learn", write(tmp_path, "drive.pcbl", LEARNER), "--slices", "20",
              "--out", str(tmp_path / "out.pcbl")])
    shown = received()                         # the terminal shows a newline as \r\n
    assert "\r20/20 slices (" in shown and shown.endswith(f"\rwrote {tmp_path}/out.pcbl\r\n")


def test_experiment_progress_only_on_a_terminal(capsys, pty_stderr, ticking,
                                                experiment_registry):
    import dataclasses

    received = pty_stderr()

    @dataclasses.dataclass
    class Params:
        runs: int = 4
        """Runs."""
        RANGES = {"runs": Range(int, 1, 10)}

    def run(params, progress=None):
        for k in range(params.runs):
            if progress is not None:
                progress(f"tiny: run {k + 1}/{params.runs}")
        return {"runs": params.runs}

    experiment_registry.register(experiment_registry.Experiment(
        "tiny-progress", "a test experiment", Params, run=run, format=str))
    assert cli.main(["experiment", "tiny-progress", "--runs", "8"]) == 0
    assert "\rtiny: run 8/8" in received()
    assert cli.main(["experiment", "tiny-progress", "--quiet"]) == 0
    assert received() == ""


def test_no_progress_when_stderr_is_no_terminal(capsys):
    assert cli.main(["run", BUMPER, "--slices", "300", "--json"]) == 0
    captured = capsys.readouterr()
    assert "\r" not in captured.err and "slices/s" not in captured.err
    assert captured.err.splitlines() == [f"t={t} Avoid: bump {n} at 10.0"
                                         for n, t in enumerate((127, 162, 197, 232, 267), 1)]


# -- a fault printed once --------------------------------------------------------------


FAULTS_EVERYWHERE = """\
behavior Leg[leg in 1..8] {
  register r: float = 0.0
  whenever true { r = 1 / (slice - slice) }
}
"""


def test_on_fault_receives_the_fault_instead_of_log():
    import pcbl

    echoed, reported = [], []
    session = pcbl.loads(FAULTS_ONCE, path="f.pcbl").bind(
        None, log=echoed.append, on_fault=lambda fault, t: reported.append((fault, t)))
    session.run(4)
    assert echoed == ["t=0 Sturdy: still running", "t=2 Sturdy: still running"]
    assert [(str(f.span), f.instance, t) for f, t in reported] == [("f.pcbl:3:25", "Fragile", 2)]
    assert session.logs[1] == ("t=2 Fragile: runtime error at f.pcbl:3:25: division by zero; "
                               "behavior stopped")


def test_a_fault_is_printed_once(tmp_path, capsys):
    path = write(tmp_path, "once.pcbl", FAULTS_ONCE)
    assert cli.main(["run", path, "--slices", "6"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "t=0 Sturdy: still running\nt=2 Sturdy: still running\n" \
                           "t=4 Sturdy: still running\n"
    assert captured.err.splitlines() == [
        f"{path}:3:25: runtime error: division by zero in Fragile at slice 2; behavior stopped",
        "      whenever slice == 2 { r = 1 / (slice - 2) }",
        "                            ^~~~~~~~~~~~~~~~~~~"]
    assert cli.main(["run", path, "--slices", "6", "--strict"]) == 1
    assert capsys.readouterr().err.count("runtime error") == 1


def test_the_same_fault_again_is_counted(tmp_path, capsys):
    path = write(tmp_path, "everywhere.pcbl", FAULTS_EVERYWHERE)
    assert cli.main(["run", path, "--slices", "5", "--json"]) == 0
    captured = capsys.readouterr()
    assert len(json.loads(captured.out)["faults"]) == 8
    err = captured.err.splitlines()
    assert err[0] == f"{path}:3:19: runtime error: division by zero in Leg[1] at slice 0; " \
                     "behavior stopped"
    assert err[3:] == [f"{path}:3:19: note: the fault above (division by zero) happened 8 "
                       "times in all, in Leg[1], Leg[2], Leg[3], Leg[4], Leg[5], Leg[6] and 2 more"]


def test_a_fault_in_every_seed_of_a_scenario_is_printed_once(tmp_path, capsys):
    path = write(tmp_path, "g.pcbl", "robot genghis\n" + FAULTS_ONCE)
    assert cli.main(["run", path, "--scenario", "abrupt", "--slices", "3"]) == cli.ERRORS
    err = capsys.readouterr().err
    assert err.count("runtime error") == 1 and err.count("still running") == 20 * 2
    assert err.rstrip().endswith("happened 20 times in all, in Fragile")


# -- another robot's scenario or motor -------------------------------------------------

@pytest.mark.parametrize("argv,message", [
    ([BUMPER, "--scenario", "step-climb"], "scenario step-climb runs on genghis and argos, "
     f"but {BUMPER} is a program for cart (`robot cart`)"),
    ([GENGHIS, "--scenario", "slope"], f"slope is a scenario of argos, but {GENGHIS} is a "
     "program for genghis (`robot genghis`), whose scenarios are step-climb, "),
    ([ARGOS, "--scenario", "inversion"], "inversion is a scenario of genghis, but "),
    ([GENGHIS, "--scenario", "cliff", "--sim", "argos"], "scenario cliff runs on argos, "
     f"but {GENGHIS} is a program for genghis"),
    ([ARGOS, "--scenario", "cliff", "--sim", "genghis"], "cliff is a scenario of argos, but "
     "--sim genghis asks for one of genghis's: step-climb"),
])
def test_a_scenario_of_another_robot_is_a_usage_error(argv, message, capsys):
    assert cli.main(["run", *argv]) == cli.USAGE
    err = capsys.readouterr().err
    assert err.startswith(f"pcbl: error: {message}") and err.count("\n") == 1


FOR_GENGHIS = """\
robot genghis
behavior Reach {
  output foot: vec2
  whenever true { foot <- vec(1.0, -20.0) }
  every 2 { log "reaching" }
}
behavior Other {
  every 2 { log "other" }
}
connect Reach.foot -> motor.leg[1].target
"""


def test_a_send_to_a_motor_the_robot_lacks_faults_at_the_wire(tmp_path):
    import pcbl

    program = pcbl.loads(FOR_GENGHIS, path="g.pcbl")
    session = program.bind("cart", log=None)
    session.run(4)
    (fault,) = session.faults
    assert (str(fault.span), fault.instance) == ("g.pcbl:10:1", "Reach")
    assert fault.message == "robot `cart` has no motor `leg[1].target`"
    assert session.logs == [
        "t=0 Reach: reaching", "t=0 Other: other",
        "t=0 Reach: runtime error at g.pcbl:10:1: robot `cart` has no motor `leg[1].target`; "
        "behavior stopped", "t=2 Other: other"]
    assert session.commands == {} and session.stopped == {"Reach"}
    with pytest.raises(pcbl.RuntimeFault, match="has no motor"):
        program.bind("cart", log=None, strict=True).run(1)
    headless = program.bind(None, log=None)                 # no robot: commands computed
    headless.run(2)
    assert headless.faults == [] and headless.commands == {"leg[1].target": (1.0, -20.0)}


def test_a_send_to_a_motor_of_the_declared_robot_is_checked():
    import pcbl

    with pytest.raises(pcbl.PCBLError) as caught:
        pcbl.loads("robot cart\nbehavior X {\n  output y: float\n  whenever true { y <- 1.0 }\n"
                   "}\nconnect X.y -> motor.nosuch\n", path="c.pcbl")
    (problem,) = caught.value.diagnostics
    assert (str(problem.span), problem.message) == ("c.pcbl:6:16", "robot `cart` has no motor `nosuch`")


def test_run_with_another_sim_reports_the_missing_motor_once(tmp_path, capsys):
    path = write(tmp_path, "g.pcbl", FOR_GENGHIS)
    assert cli.main(["run", path, "--sim", "cart", "--slices", "4"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "t=0 Reach: reaching\nt=0 Other: other\nt=2 Other: other\n"
    assert captured.err.count("has no motor `leg[1].target` in Reach at slice 0") == 1


# -- help texts and the command list -------------------------------------------------

def _helps(parser: argparse.ArgumentParser, name: str = "pcbl"):
    """(command line, help text) of ``parser`` and of every sub-command under it."""
    yield name, parser.format_help()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub, child in action.choices.items():
                yield from _helps(child, f"{name} {sub}")


MARKUP = re.compile(r"[\w/.-]+\.py\b|``|:[a-z]+:`|(?<![\w*])\*[^*\s][^*]*\*(?![\w*])")
"""A source path, or reStructuredText: ``code``, a :role:`target`, *emphasis*."""


def test_help_texts_are_plain_text():
    helps = dict(_helps(cli.build_parser()))
    assert len(helps) > 10 and "pcbl experiment gait-speed" in helps
    found = {name: MARKUP.findall(text) for name, text in helps.items()}
    assert {name: hits for name, hits in found.items() if hits} == {}
    assert MARKUP.findall("see pcbl/lang/layers.py, ``x``, :mod:`y`, *z*") == [
        "pcbl/lang/layers.py", "``", "``", ":mod:`", "*z*"]


def test_plain_turns_rest_into_plain_text():
    assert cli._plain("a ``--runs 10`` and :class:`~pcbl.api.Session`, *once*") == \
        "a `--runs 10` and `Session`, once"


def _commands_of(parser: argparse.ArgumentParser) -> set[str]:
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return set(sub.choices)


def test_the_command_section_lists_every_command():
    reference = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    section = reference[reference.index("## 10. The command line"):]
    block = section[section.index("```\n") + 4:section.index("\n```", section.index("```\n"))]
    listed = {m.group(1) for m in re.finditer(r"^pcbl ([a-z]+)\b", block, re.M)}
    assert listed == _commands_of(cli.build_parser(with_experiments=False))
