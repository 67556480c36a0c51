"""``pcbl bench scheduler`` runs and reports its figures (no timing assertions); ``pcbl
bench sim`` replays the controller's recorded walk exactly."""
from __future__ import annotations

import json

import pytest

from pcbl.cli import commands as cli
from pcbl.cli.usage import USAGE
from pcbl.experiments import benchmarks as bench


def test_bench_program_has_51_instances():
    import pcbl

    program = pcbl.loads(bench.program_text(), path="<bench>")
    assert len(program.instances) == 51


def test_bench_json(capsys):
    assert cli.main(["bench", "scheduler", "--slices", "30", "--repeat", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("instances", "slices", "pcbl_us_per_slice", "pcbl_traced_us_per_slice",
                "py_trees_us_per_tick", "py_trees_bare_us_per_tick", "ratio", "same_work"):
        assert key in report
    assert report["instances"] == 51 and report["slices"] == 30
    assert report["pcbl_us_per_slice"] > 0 and report["pcbl_traced_us_per_slice"] > 0
    if report["py_trees_us_per_tick"] is not None:
        assert report["same_work"] is True          # both did the same work
        assert report["ratio"] == pytest.approx(
            report["pcbl_us_per_slice"] / report["py_trees_us_per_tick"], abs=1e-3)


def test_bench_text(capsys):
    assert cli.main(["bench", "scheduler", "--slices", "10", "--repeat", "1"]) == 0
    out = capsys.readouterr().out
    assert "us/slice" in out and "51 behavior instances" in out


def test_bench_without_py_trees(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_py_trees(name, *args, **kwargs):
        if name == "py_trees" or name.startswith("py_trees."):
            raise ImportError("no py_trees here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_py_trees)
    report = bench.scheduler(slices=5, repeat=1)
    assert report["py_trees_us_per_tick"] is None
    assert "not installed" in report["py_trees"]
    assert "not installed" in bench.format_report(report)


def test_the_simulator_benchmark_replays_the_controllers_walk_exactly():
    """``pcbl bench sim``: the controller's recorded commands, replayed on the
    simulator alone, reproduce the sensors the controller saw."""
    from sim2d import genghis

    recorded, summary = bench.record(120, "abrupt", seed=3)
    assert len(recorded.commands) == len(recorded.sensors) == 120
    assert summary["distance"] > 0
    assert any(recorded.commands)                      # it did command the legs
    _, replayed = genghis.replay(recorded.commands, terrain="abrupt", seed=3)
    assert replayed == recorded.sensors
    report = bench.simulator(slices=60, repeat=2, terrain="abrupt", seed=3)
    assert report["same_run"] is True and report["slices"] == 60


@pytest.mark.slow
def test_bench_compile_reports_its_figures(capsys):
    """``pcbl bench compile`` with a small learner: the figures are there (their
    values are not checked: no timed assertions)."""
    assert cli.main(["bench", "compile", "--repeat", "1", "--rules", "40", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["rules"] == 40 and report["repeat"] == 1
    assert report["controller"] == "genghis.pcbl" and report["learner_bytes"] > 0
    for key in ("check_fresh_process_s", "check_in_process_s", "learner_check_fresh_process_s",
                "learner_compile_fresh_process_s", "learner_check_in_process_s",
                "learner_check_and_compile_in_process_s"):
        assert report[key] > 0
    assert cli.main(["bench", "compile", "--repeat", "1", "--rules", "40"]) == 0
    text = capsys.readouterr().out
    assert "pcbl check genghis.pcbl, fresh process" in text and "a learner of 40 rules" in text


def test_the_generated_learner_checks():
    import pcbl
    from pcbl.experiments.compile_bench import learner_program

    program = pcbl.loads(learner_program(200), path="<learner>")
    (spec,) = program.linked.learners
    assert len(spec.rules) == 200 and spec.frozen


def test_bench_argos_reports_the_controller_on_the_argos_simulator(capsys):
    """``pcbl bench argos``: the Argos controller walks the Argos simulator (no timed
    assertion: the figure is reported, and the goal line says whether it is met)."""
    report = bench.argos(slices=40, repeat=2)
    assert report["bench"] == "argos" and report["controller"] == "argos.pcbl"
    assert report["slices"] == 40 and report["repeat"] == 2 and report["robot"] == "argos"
    assert report["instances"] > 6 and report["faults"] == 0
    assert report["slices_per_s"] > 0 and report["goal_slices_per_s"] == 2000
    assert 0.0 < report["simulator_share"] < 1.0
    assert report["us_per_slice"] == pytest.approx(1e6 / report["slices_per_s"], rel=1e-3)
    assert cli.main(["bench", "argos", "--slices", "20", "--repeat", "1", "--terrain", "slope"]) == 0
    text = capsys.readouterr().out
    assert "on the Argos simulator" in text and "slope terrain" in text
    assert "goal >= 2000: " in text and "simulator's share" in text
    assert cli.main(["bench", "argos", "--terrain", "nowhere"]) == USAGE   # no such terrain
