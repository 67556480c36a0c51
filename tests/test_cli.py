"""The ``pcbl`` command, called in-process through ``main(argv)`` (plus one run of
the installed console script)."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, tick_labels

from pcbl.cli import commands as cli

EXAMPLES = sorted((ROOT / "controllers" / "examples").glob("*.pcbl"))
FOLLOW = str(ROOT / "controllers" / "examples" / "cart_follow.pcbl")

HELLO = """\
behavior Hello {
  register n: int = 0
  whenever true { n = n + 1 }
  every 3 { log "hello", n }
}
"""

FAULTY = """\
behavior Divider {
  register n: int = 0
  register ratio: float = 0.0
  whenever true {
    n = n + 1
  }
  whenever slice == 2 { ratio = 10 / (slice - 2) }
}

behavior Healthy {
  every 2 { log "still here" }
}
"""


def write(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def no_traceback(captured) -> None:
    assert "Traceback" not in captured.out + captured.err


# ---------------------------------------------------------------- usage

def test_no_command_is_usage_error(capsys):
    assert cli.main([]) == 2
    assert "missing command" in capsys.readouterr().err


def test_unknown_command_is_usage_error(capsys):
    assert cli.main(["frobnicate"]) == 2
    captured = capsys.readouterr()
    assert "invalid choice" in captured.err
    no_traceback(captured)


def test_help_exits_zero(capsys):
    assert cli.main(["--help"]) == 0
    assert "check" in capsys.readouterr().out


def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("pcbl ")


@pytest.mark.parametrize("command", ["check", "compile", "run"])
def test_missing_file_is_usage_error(command, capsys, tmp_path):
    missing = str(tmp_path / "nope.pcbl")
    assert cli.main([command, missing]) == 2
    captured = capsys.readouterr()
    assert "nope.pcbl" in captured.err and "no such file" in captured.err
    no_traceback(captured)


def test_bad_slice_count_is_usage_error(capsys):
    assert cli.main(["run", FOLLOW, "--slices", "many"]) == 2
    assert "--slices: must be a whole number in 0..1000000, got 'many'" in capsys.readouterr().err


def test_parse_option():
    assert cli.parse_option("length=5") == ("length", 5)
    assert cli.parse_option("friction=0.25") == ("friction", 0.25)
    assert cli.parse_option("flat=true") == ("flat", True)
    assert cli.parse_option("terrain=abrupt") == ("terrain", "abrupt")
    with pytest.raises(cli.UsageError):
        cli.parse_option("length")


def test_sims_lists_cart(capsys):
    assert cli.main(["sims"]) == 0
    out = capsys.readouterr().out
    assert "cart:" in out and "sensor.wheel[1..2].speed: float" in out


def test_internal_error_is_reported_without_traceback(monkeypatch, capsys, tmp_path):
    def broken(args):
        raise ZeroDivisionError("boom")

    monkeypatch.setitem(cli.COMMANDS, "check", broken)
    path = write(tmp_path, "a.pcbl", HELLO)
    assert cli.main(["check", path]) == 3
    captured = capsys.readouterr()
    assert "internal error: ZeroDivisionError: boom" in captured.err
    assert "--debug" in captured.err
    no_traceback(captured)
    assert cli.main(["--debug", "check", path]) == 3
    assert "Traceback" in capsys.readouterr().err


# ---------------------------------------------------------------- check

def test_check_examples_are_clean(capsys):
    assert EXAMPLES, "controllers/examples/ has no .pcbl files"
    assert cli.main(["check", *map(str, EXAMPLES)]) == 0
    captured = capsys.readouterr()
    assert captured.out.count(": ok\n") == len(EXAMPLES)        # ok, and no warnings
    assert captured.err == ""


def test_check_syntax_error(capsys, tmp_path):
    path = write(tmp_path, "bad.pcbl", "behavior Broken {\n  whenever { }\n}\n")
    assert cli.main(["check", path]) == 1
    captured = capsys.readouterr()
    assert f"{path}:2:" in captured.err and ": error: " in captured.err
    assert "^" in captured.err
    no_traceback(captured)


def test_check_reports_all_errors_sorted(capsys, tmp_path):
    text = ("behavior A {\n  register x: int = 0\n  whenever true { x = undefined_one }\n"
            "  whenever true { x = undefined_two }\n}\n")
    path = write(tmp_path, "names.pcbl", text)
    assert cli.main(["check", path]) == 1
    err = capsys.readouterr().err
    first, second = err.find(f"{path}:3:"), err.find(f"{path}:4:")
    assert 0 <= first < second, err
    assert "undefined_one" in err and "undefined_two" in err


def test_check_hint_for_misspelled_name(capsys, tmp_path):
    text = "behavior A {\n  register count: int = 0\n  whenever true { count = cuont + 1 }\n}\n"
    path = write(tmp_path, "typo.pcbl", text)
    assert cli.main(["check", path]) == 1
    err = capsys.readouterr().err
    assert f"{path}:3:27: error: unknown name `cuont`" in err
    assert "    hint: did you mean `count`?" in err


def test_check_several_files_worst_code_wins(capsys, tmp_path):
    good = write(tmp_path, "good.pcbl", HELLO)
    bad = write(tmp_path, "bad.pcbl", "behavior {\n")
    assert cli.main(["check", good, bad]) == 1
    assert cli.main(["check", good, str(tmp_path / "missing.pcbl")]) == 2
    assert f"{good}: ok" in capsys.readouterr().out


# ---------------------------------------------------------------- compile

def test_compile_emit_ast(capsys):
    assert cli.main(["compile", FOLLOW, "--emit", "ast"]) == 0
    out = capsys.readouterr().out
    assert "Follower" in out and "Leader" in out


def test_compile_emit_afsm(capsys):
    assert cli.main(["compile", FOLLOW, "--emit", "afsm"]) == 0
    first = capsys.readouterr().out
    assert "Follower" in first
    assert cli.main(["compile", FOLLOW, "--emit", "afsm"]) == 0
    assert capsys.readouterr().out == first          # stable text


def test_compile_emit_python(capsys):
    assert cli.main(["compile", FOLLOW, "--emit", "python"]) == 0
    out = capsys.readouterr().out
    compile(out, "<emitted>", "exec")                # it is valid Python


def test_compile_program_error_exits_1(capsys, tmp_path):
    path = write(tmp_path, "bad.pcbl", "behavior {\n")
    for emit in ("ast", "afsm", "python"):
        assert cli.main(["compile", path, "--emit", emit]) == 1
    no_traceback(capsys.readouterr())


# ---------------------------------------------------------------- run

def test_run_prints_log_lines(capsys, tmp_path):
    path = write(tmp_path, "hello.pcbl", HELLO)
    assert cli.main(["run", path, "--slices", "7"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["t=0 Hello: hello 1", "t=3 Hello: hello 4", "t=6 Hello: hello 7"]


def test_run_json_summary(capsys):
    assert cli.main(["run", FOLLOW, "--slices", "200", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    for key in ("sim", "slices", "seed", "distance", "falls", "wall_s", "slices_per_s",
                "faults"):
        assert key in summary, key
    assert summary["sim"] == "cart" and summary["slices"] == 200 and summary["seed"] == 0
    assert summary["slices_per_s"] == pytest.approx(200 / summary["wall_s"], rel=1e-2)
    assert summary["faults"] == [] and summary["falls"] == 0
    assert summary["distance"] > 3.0                  # it followed the goal forward
    assert "caught up" in captured.err                # log lines go to stderr with --json


def test_run_sim_none_and_options(capsys):
    assert cli.main(["run", FOLLOW, "--sim", "cart", "--option", "length=2", "--json",
                     "--slices", "150"]) == 0
    assert json.loads(capsys.readouterr().out)["distance"] <= 2.0


def test_run_unknown_sim_or_option_is_usage_error(capsys):
    assert cli.main(["run", FOLLOW, "--sim", "warp"]) == 2
    assert "unknown simulator 'warp'" in capsys.readouterr().err
    assert cli.main(["run", FOLLOW, "--option", "lenght=2"]) == 2
    captured = capsys.readouterr()
    assert "unknown cart option 'lenght'" in captured.err
    no_traceback(captured)


def test_run_trace_one_object_per_slice(tmp_path, capsys):
    trace = tmp_path / "run.jsonl"
    assert cli.main(["run", FOLLOW, "--slices", "25", "--trace", str(trace)]) == 0
    records = [json.loads(line) for line in trace.read_text().splitlines()]
    assert [r["slice"] for r in records] == list(range(25))
    assert all(set(r) == {"schema", "slice", "delivered", "registers", "shared", "logs",
                          "faults"} for r in records)
    assert any(d["to"] == "motor.force" for r in records for d in r["delivered"])


def test_run_is_deterministic(tmp_path, capsys):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for out in (a, b):
        assert cli.main(["run", FOLLOW, "--slices", "60", "--seed", "3",
                         "--trace", str(out), "--option", "noise=0.01"]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert len(a.read_text().splitlines()) == 60


def test_run_fault_continues_unless_strict(capsys, tmp_path):
    path = write(tmp_path, "faulty.pcbl", FAULTY)
    assert cli.main(["run", path, "--slices", "6", "--json"]) == 0
    captured = capsys.readouterr()
    summary = json.loads(captured.out)
    assert len(summary["faults"]) == 1 and "Divider" in summary["faults"][0]
    assert f"{path}:7:" in captured.err               # the fault's source location
    assert captured.err.count("still here") == 3      # the other instance ran on
    no_traceback(captured)

    assert cli.main(["run", path, "--slices", "6", "--strict"]) == 1
    captured = capsys.readouterr()
    assert f"{path}:7:" in captured.err
    no_traceback(captured)


def test_run_program_error_exits_1(capsys, tmp_path):
    path = write(tmp_path, "bad.pcbl", "behavior A { whenever true { x = 1 } }\n")
    assert cli.main(["run", path]) == 1
    captured = capsys.readouterr()
    assert f"{path}:1:" in captured.err
    no_traceback(captured)


# ---------------------------------------------------------------- the installed command

def _installed_pcbl() -> str | None:
    beside = Path(sys.executable).parent / "pcbl"
    return str(beside) if beside.exists() else shutil.which("pcbl")


@pytest.mark.slow
def test_installed_console_script(tmp_path):
    script = _installed_pcbl()
    if script is None:
        pytest.skip("no installed `pcbl` command (pip install . puts one next to python)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([script, "run", FOLLOW, "--slices", "20", "--json"],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["slices"] == 20
    done = subprocess.run([script, "check", str(tmp_path / "missing.pcbl")],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr


# ---------------------------------------------------------------- more run options

def test_check_warnings_exit_zero(capsys, tmp_path):
    path = write(tmp_path, "warn.pcbl", "behavior A {\n  whenever false { log \"never\" }\n}\n")
    assert cli.main(["check", path]) == 0
    captured = capsys.readouterr()
    assert f"{path}:2:" in captured.err and "warning:" in captured.err
    assert f"{path}: ok (1 warning)" in captured.out


def test_run_plot_draws_every_numeric_sensor(tmp_path, capsys, saved_figures):
    out = tmp_path / "run.png"
    assert cli.main(["run", FOLLOW, "--slices", "30", "--plot", str(out)]) == 0
    position, speed, bumper = saved_figures[out].axes                  # a panel per unit
    assert out.stat().st_size > 0
    assert [[line.get_label() for line in axes.lines] for axes in (position, speed, bumper)] == [
        ["position"], ["velocity", "wheel[1].speed", "wheel[2].speed"], ["bumper"]]
    assert [axes.get_ylabel() for axes in (position, speed, bumper)] == [
        "position (m)", "(m/s)", "bumper"]
    assert tick_labels(bumper.get_yticklabels()) == ["false", "true"]
    assert len({line.get_linestyle() for line in speed.lines}) == 3   # equal wheels both show
    assert all(len(line.get_xdata()) == 31 for axes in (position, speed, bumper)
               for line in axes.lines)                              # the start and 30 slices
    assert bumper.get_xlabel() == "time (slice)"
    assert position.get_title() == "Sensors: cart_follow.pcbl on cart"


def test_run_unwritable_outputs_are_usage_errors(tmp_path, capsys):
    bad = str(tmp_path / "no" / "such" / "dir" / "x")
    assert cli.main(["run", FOLLOW, "--trace", bad + ".jsonl"]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_run_terrain_is_a_simulator_option(capsys):
    assert cli.main(["run", FOLLOW, "--terrain", "abrupt"]) == 2     # the cart has none
    assert "unknown cart option 'terrain'" in capsys.readouterr().err


def test_run_on_another_robot_warns(capsys):
    assert cli.main(["run", FOLLOW, "--sim", "none", "--slices", "2", "--json"]) == 0
    captured = capsys.readouterr()
    assert "written for robot 'cart' but runs on 'none'" in captured.err
    assert json.loads(captured.out)["sim"] == "none"


def test_python_dash_m_pcbl(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    done = subprocess.run([sys.executable, "-m", "pcbl", "--version"], capture_output=True,
                          text=True, env=env, timeout=60, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.startswith("pcbl ")


def test_installed_package_ships_the_grammar(tmp_path):
    """A plain `pip install .` must carry grammar/pcbl.lark inside the package."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    code = ("import importlib.resources, pcbl; "
            "print(pcbl.__file__); "
            "r = importlib.resources.files('pcbl') / 'pcbl.lark'; "
            "print(r.is_file())")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=60)
    if done.returncode != 0:
        pytest.skip("pcbl is not installed in this interpreter")
    location, shipped = done.stdout.split()
    if Path(location).resolve().is_relative_to(ROOT):
        pytest.skip("an editable install uses the checkout's grammar/pcbl.lark")
    assert shipped == "True"
    installed = Path(location).parent / "pcbl.lark"
    assert installed.read_text() == (ROOT / "grammar" / "pcbl.lark").read_text(), \
        "the installed grammar is stale: pip install . again"


def test_check_follows_includes(capsys, tmp_path):
    (tmp_path / "lib").mkdir()
    write(tmp_path / "lib", "common.pcbl", "const GAIN = 2\n")
    main = write(tmp_path, "main.pcbl", 'include "lib/common.pcbl"\n'
                 "behavior A {\n  register g: int = GAIN\n  every 5 { log g }\n}\n")
    assert cli.main(["check", main]) == 0
    broken = write(tmp_path, "broken.pcbl", 'include "lib/missing.pcbl"\n')
    assert cli.main(["check", broken]) == 1
    captured = capsys.readouterr()
    assert f"{broken}:1:" in captured.err and "missing.pcbl" in captured.err
    no_traceback(captured)


#: ``pcbl`` commands run in one process: ``python -c _COMMANDS FILE TRACE`` prints the
#: output of each, then its exit code.
_COMMANDS = """
import contextlib, io, sys
from pcbl.cli import commands as cli
path, trace = sys.argv[1:]
for argv in (["run", path, "--slices", "150", "--trace", trace],
             ["compile", path, "--emit", "afsm"], ["compile", path, "--emit", "python"]):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = cli.main(argv)
    print(out.getvalue(), "exit", code)
"""


@pytest.mark.slow
def test_outputs_do_not_depend_on_hash_seed(tmp_path):
    """Traces and dumps are the same bytes in processes with different string hashing."""
    bumper = str(ROOT / "controllers" / "examples" / "cart_bumper.pcbl")
    outputs = []
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
        trace = tmp_path / f"trace{seed}.jsonl"
        done = subprocess.run([sys.executable, "-c", _COMMANDS, bumper, str(trace)],
                              capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
        assert done.returncode == 0, done.stderr
        assert done.stdout.count(" exit 0\n") == 3, done.stdout[-2000:]
        outputs.append((done.stdout, trace.read_text()))
    assert outputs[0] == outputs[1]
    assert len(outputs[0][1].splitlines()) == 150


def test_run_upto_a_layer(capsys):
    bumper = str(ROOT / "controllers" / "examples" / "cart_bumper.pcbl")
    assert cli.main(["run", bumper, "--slices", "200", "--upto", "cruise", "--json"]) == 0
    captured = capsys.readouterr()
    assert "bump" not in captured.err                 # no avoid layer: it stays at the wall
    assert json.loads(captured.out)["bumps"] > 50
    assert cli.main(["run", bumper, "--slices", "200", "--upto", "avoid", "--json"]) == 0
    assert "Avoid: bump 1" in capsys.readouterr().err
    assert cli.main(["run", bumper, "--upto", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown layer `nope`" in err and "`cruise`, `avoid`" in err


@pytest.mark.parametrize("word, value", [("false", False), ("no", False), ("on", True)])
def test_experiment_bool_parameters_read_words(word, value, capsys, experiment_registry):
    import dataclasses

    @dataclasses.dataclass
    class Params:
        fast: bool = True
        """Whether to hurry."""

    experiment_registry.register(experiment_registry.Experiment(
        "tiny-bool", "a test experiment", Params,
        run=lambda p, progress=None: {"fast": p.fast}, format=str))
    assert cli.main(["experiment", "tiny-bool", "--fast", word, "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["fast"] is value
    assert cli.main(["experiment", "tiny-bool", "--fast", "maybe"]) == 2
    assert "--fast: must be true or false, got 'maybe'" in capsys.readouterr().err
