"""The landmark (Figure 6.7, Table 6.1) and tree-vs-brute (Figure 6.18) experiments on
tiny sizes: report fields, determinism, the trace, agreement of the evaluators, the
command line (with the default windows of gait-incompatible too).  No timing assertions."""
from __future__ import annotations

import dataclasses
import json

import pytest
from conftest import tick_labels, untimed

from pcbl import experiments
from pcbl.cli import commands as cli
from pcbl.experiments import landmarks, tree_vs_brute

TINY = landmarks.LandmarksParameters(runs=2, trials=8, late_first=5, seed=3)


@pytest.fixture(scope="module")
def report():
    return landmarks.run(TINY)


def test_registered():
    known = experiments.experiments()
    assert known["landmarks"].plot is landmarks.plot
    assert known["tree-vs-brute"].plot is tree_vs_brute.plot
    for cls in (landmarks.LandmarksParameters, tree_vs_brute.TreeVsBruteParameters):
        assert set(experiments.field_docs(cls)) == {f.name for f in dataclasses.fields(cls)}


def test_report_fields_and_curve(report):
    assert report["optimum"] == 3 and len(report["steps"]) == 2
    assert all(len(run) == 8 and min(run) >= 3 for run in report["steps"])
    curve = [sum(run[t] for run in report["steps"]) / 2 for t in range(8)]
    assert report["curve"] == pytest.approx(curve)
    late = [sum(run[4:]) / 4 for run in report["steps"]]
    assert report["late_per_run"] == pytest.approx(late, abs=1e-3)
    assert report["late_mean"] == pytest.approx(sum(late) / 2, abs=1e-3)


def test_runs_use_the_seeds_of_the_tests(report):
    """Run k: learner seed seed+k, environment seed 1000+seed+k (tests/test_landmarks.py)."""
    import numpy as np

    from pcbl.learning import ActionSpace, FeatureDetectors, PartialRuleConfig, PartialRuleLearner
    from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation, run_trials

    learner = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                                 PartialRuleConfig(), rng=np.random.default_rng(4))
    assert run_trials(LandmarkNavigation(), learner, 8, seed=1004) == report["steps"][1]


def test_same_seed_same_report(report):
    assert untimed(landmarks.run(TINY)) == untimed(report)


def test_trace_is_one_trial_to_the_goal(report):
    trace = report["trace"]
    assert trace[0]["position"] == "A2" and trace[-1]["reward"] == 100.0
    assert all(row["reward"] == 0.0 for row in trace[:-1])
    for row in trace:
        guesses = [ev["guess"] for ev in row["evaluations"]]
        assert len(guesses) == TINY.trace_rows and guesses == sorted(guesses, reverse=True)
        executed = [ev for ev in row["evaluations"] if ev["combination"] == row["action"]]
        assert executed and executed[0]["guess"] == guesses[0]   # the largest guess runs
        assert row["V"] >= max(ev["q"] for ev in row["evaluations"]) - 1e-9


def test_format_and_progress(report):
    text = landmarks.format_report(report)
    assert "trials 5-8" in text and "Table 6.1" in text and "*" in text
    lines = []
    landmarks.run(dataclasses.replace(TINY, trials=2, late_first=1), progress=lines.append)
    assert lines == ["landmarks: run 1/2", "landmarks: run 2/2"]


@pytest.mark.parametrize("module,change", [
    (landmarks, {"runs": 0}), (landmarks, {"late_first": 9}), (landmarks, {"evaluation": "x"}),
    (landmarks, {"algorithm": "6.2"}), (tree_vs_brute, {"void_motors": -1}),
    (tree_vs_brute, {"trials": 0}), (tree_vs_brute, {"algorithm": "x"})])
def test_bad_parameters(module, change):
    params = TINY if module is landmarks else tree_vs_brute.TreeVsBruteParameters()
    with pytest.raises(ValueError):
        module.check(dataclasses.replace(params, **change))


@pytest.mark.slow
def test_tree_and_brute_force_agree_as_void_motors_are_added():
    params = tree_vs_brute.TreeVsBruteParameters(void_motors=3, trials=2, seed=1)
    out = tree_vs_brute.run(params)
    assert [r["combinations"] for r in out["rows"]] == [9, 18, 36, 72]
    assert out["identical"] and all(r["mismatches"] == 0 for r in out["rows"])
    assert all(r["learning_brute_steps"] > 0 and r["learning_tree_steps"] > 0 for r in out["rows"])
    assert all(r["decisions"] > 0 and r["tree_rules_used"] >= 1 for r in out["rows"])
    assert "identical" in tree_vs_brute.format_report(out)


def test_landmarks_plot_draws_the_curve_and_the_optimum(report, tmp_path, saved_figures):
    (axes,) = saved_figures[landmarks.plot(report, str(tmp_path / "c.png"))].axes
    curve, optimum = axes.lines
    assert list(curve.get_xdata()) == list(range(1, 9))
    assert list(curve.get_ydata()) == pytest.approx(report["curve"])
    assert list(optimum.get_ydata()) == [3, 3] and optimum.get_linestyle() == ":"
    assert axes.get_yscale() == "log"
    assert axes.get_title() == "Landmark navigation, learning curve (Figure 6.7): 2 runs x 8 trials"
    (band,) = axes.collections                                  # fewest to most steps
    low, high = band.get_paths()[0].vertices[:, 1].min(), band.get_paths()[0].vertices[:, 1].max()
    steps = [step for run in report["steps"] for step in run]
    assert (low, high) == (min(steps), max(steps))
    assert tick_labels(axes.get_legend().get_texts()) == [
        "band: fewest to most steps of the 2 runs", "partial rules, mean of 2 runs",
        "optimum (3 steps)"]


def test_tree_vs_brute_plot_draws_both_evaluators(tmp_path, saved_figures):
    out = tree_vs_brute.run(tree_vs_brute.TreeVsBruteParameters(void_motors=1, trials=1))
    (axes,) = saved_figures[tree_vs_brute.plot(out, str(tmp_path / "t.png"))].axes
    brute, tree = axes.lines
    assert [line.get_label() for line in axes.lines] == ["brute force", "tree"]
    assert list(brute.get_xdata()) == list(tree.get_xdata()) == [9, 18]
    assert list(brute.get_ydata()) == [r["learning_brute_s"] for r in out["rows"]]
    assert list(tree.get_ydata()) == [r["learning_tree_s"] for r in out["rows"]]
    assert axes.get_xscale() == "log" and "1 runs x 1 trials" in axes.get_title()


def test_command_line_json(capsys):
    assert cli.main(["experiment", "landmarks", "--runs", "1", "--trials", "3",
                     "--late-first", "2", "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["experiment"] == "landmarks" and len(out["curve"]) == 3


def test_default_windows_follow_the_run_length(capsys):
    """With no --final / --late-first the windows scale with --slices / --trials (the
    dissertation's 3000-4000 of 4000 slices, trials 40-50 of 50), so a short run needs
    no matching option."""
    assert cli.main(["experiment", "gait-incompatible", "--runs", "1", "--slices", "40",
                     "--algorithms", "qlearning", "--json", "--quiet"]) == 0
    p = json.loads(capsys.readouterr().out)["parameters"]
    assert (p["final"], p["falls_after"]) == (10, 20)
    assert cli.main(["experiment", "landmarks", "--runs", "1", "--trials", "5",
                     "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["parameters"]["late_first"] == 4
    assert cli.main(["experiment", "gait-incompatible", "--slices", "40", "--final", "41"]) == 2
    assert "final must be in 1..slices (40)" in capsys.readouterr().err
