"""The landmark-based navigation experiment of section 6.3 (Figure 6.7, Table 6.1).

The partial rule learner, with the section 6.3 parameters (:class:`PartialRuleConfig`
defaults), learns to walk from the den to the food of :mod:`sim2d.landmarks`.  Each
run is ``trials`` learning trials from the den; the report gives the steps of every
trial, their mean over the runs (the learning curve of Figure 6.7, "average over 10
runs"), the mean over trials ``late_first``..``trials`` (optimum 3), and a Table
6.1-style trace of one more learning trial of the first run: at each time slice the
position, the goodness V of the situation, the combinations with the highest
guesses, the winner rule of each (q_w, e_w, guess), the action executed and the
reward.  (With Algorithm 6.5 the decision is made before the previous slice's
update, so the rule text and e_w, read from the table when the step is traced, are
the updated ones; q_w, V and the guesses are the evaluation's own.)

Run ``k`` (0-based) uses learner seed ``seed + k`` and environment seed
``1000 + seed + k`` (the seeds of tests/test_landmarks.py), so ``--seed 0 --runs 20``
is "seeds 0-19".
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from pcbl.core.limits import MAX_RUNS
from pcbl.experiments import Experiment, Progress, register
from sim2d import options
from sim2d.options import SEED, OptionError, Range

ALGORITHMS = {"6.1": False, "6.5": True}
"""Algorithm name -> ``PartialRuleConfig.restructured``."""


@dataclass
class LandmarksParameters:
    """Parameters of ``pcbl experiment landmarks``."""

    runs: int = 10
    """Learning runs averaged (Figure 6.7: 10)."""
    trials: int = 50
    """Learning trials per run (Figure 6.7, Table 6.1: 50)."""
    seed: int = 0
    """Run k uses learner seed seed+k and environment seed 1000+seed+k."""
    late_first: int = 0
    """First trial (1-based) of the window whose mean steps are reported; 0 = the last
    fifth of the trials, from trial 4/5 of them on (40: trials 40-50 of 50)."""
    evaluation: str = "brute"
    """Action evaluation: brute (Algorithm 6.2, one guess per combination) or tree (6.6, one per rule)."""
    algorithm: str = "6.1"
    """6.1 (the algorithm of section 6.3) or 6.5 (re-structured, section 6.5.1)."""
    trace_rows: int = 3
    """Combinations shown per time slice in the trace (highest guesses first)."""

    RANGES: ClassVar[dict[str, Range]] = {
        "runs": Range(int, 1, MAX_RUNS), "trials": Range(int, 1, MAX_RUNS), "seed": SEED,
        "late_first": Range(int, 0, MAX_RUNS),
        "evaluation": Range(str, choices=("brute", "tree")),
        "algorithm": Range(str, choices=tuple(ALGORITHMS)), "trace_rows": Range(int, 1, 1000)}
    """The valid values of each parameter (:mod:`sim2d.options`)."""


def _with_window(params: LandmarksParameters) -> LandmarksParameters:
    """``params`` with ``late_first = 0`` made trial 4/5 of the trials (40 of 50)."""
    if params.late_first == 0:
        params = replace(params, late_first=max(1, params.trials * 4 // 5))
    return params


def check(params: LandmarksParameters) -> None:
    """OptionError for a parameter out of its range or a window outside the trials."""
    options.check(params, "parameter")
    params = _with_window(params)
    if not 1 <= params.late_first <= params.trials:
        raise OptionError(f"--late-first must be in 1..{params.trials} (the trials)")


def make_learner(evaluation: str, algorithm: str, seed: int, space=None, learner=None, **options):
    """A fresh partial rule learner for the landmark task (section 6.3 parameters);
    ``space``: the task's two motors unless given (tree-vs-brute adds void motors);
    ``learner``: a subclass of PartialRuleLearner taking keyword ``options``."""
    from pcbl.learning import ActionSpace, FeatureDetectors, PartialRuleConfig, PartialRuleLearner
    from sim2d.landmarks import DETECTORS, MOTORS

    config = PartialRuleConfig(evaluation=evaluation, restructured=ALGORITHMS[algorithm])
    return (learner or PartialRuleLearner)(FeatureDetectors(DETECTORS), space or ActionSpace.of(MOTORS),
                                           config, rng=np.random.default_rng(seed), **options)


def trace_row(learner, area: str, action, reward: float, rows: int) -> dict[str, Any]:
    """One time slice of Table 6.1 from the evaluation that chose ``action``."""
    ev, order, table = learner.last_evaluation, learner.last_order, learner.table
    describe = learner.space.describe
    top = np.argsort(-ev.guesses, kind="stable")[:rows]  # ties: lower combination first
    shown = []
    for k in top:
        slot = int(order[ev.winners[k]])
        shown.append({"combination": describe(learner.space.combinations[k]),
                      "rule": table.rule(slot).describe(learner.features, learner.space),
                      "q": round(float(ev.values[k]), 2), "e": round(float(table.e[slot]), 2),
                      "guess": round(float(ev.guesses[k]), 2)})
    return {"position": area, "V": round(float(ev.value), 2), "action": describe(action),
            "reward": reward, "evaluations": shown}


def run(params: LandmarksParameters, progress: Progress | None = None,
        runner=None) -> dict[str, Any]:
    """Run the experiment, one job per run mapped by ``runner`` (default: inline); a
    JSON-ready report (see the module docstring)."""
    from pcbl.experiments.parallel import INLINE
    from sim2d.landmarks import shortest_steps

    check(params)
    params = _with_window(params)
    began = time.perf_counter()
    done = (runner or INLINE).map(run_job, [(params, k) for k in range(params.runs)], progress,
                                  label="landmarks: run ")
    runs, rules, trace = [d["steps"] for d in done], [d["rules"] for d in done], done[0]["trace"]
    steps = np.array(runs)
    late = steps[:, params.late_first - 1:].mean(axis=1)
    wall = time.perf_counter() - began
    return {"experiment": "landmarks", "parameters": asdict(params), "optimum": shortest_steps(),
            "curve": steps.mean(axis=0).round(2).tolist(), "steps": runs,
            "late_per_run": late.round(3).tolist(), "late_mean": round(float(late.mean()), 3),
            "late_median": round(float(np.median(late)), 3), "rules_per_run": rules,
            "trace": trace, "wall_s": round(wall, 3),
            "steps_per_s": round(float(steps.sum()) / wall, 1) if wall > 0 else None}


def run_job(job: tuple) -> dict[str, Any]:
    """Run ``k`` of the experiment, ``job = (params, k)``: a job of
    :mod:`pcbl.experiments.parallel`, seeded by ``params.seed + k`` alone.  Run 0
    also traces one more learning trial (Table 6.1)."""
    from sim2d.landmarks import LandmarkNavigation, run_trials

    params, k = job
    learner = make_learner(params.evaluation, params.algorithm, params.seed + k)
    env = LandmarkNavigation()
    steps = run_trials(env, learner, params.trials, seed=1000 + params.seed + k)
    rules, trace = learner.table.size, []
    if k == 0:
        def record(_trial, info, action, reward):
            trace.append(trace_row(learner, info["area"], action, reward, params.trace_rows))

        run_trials(env, learner, 1, seed=2000 + params.seed, on_step=record)
    return {"steps": steps, "rules": rules, "trace": trace}


def headline(report: dict[str, Any]) -> dict[str, float]:
    """What a sweep tabulates: the mean steps per trial over the late window."""
    return {"late steps": report["late_mean"]}


def format_report(report: dict[str, Any]) -> str:
    p = report["parameters"]
    window = f"trials {p['late_first']}-{p['trials']}"
    lines = [(f"landmarks: {p['runs']} runs x {p['trials']} trials, seed {p['seed']}, "
              f"Algorithm {p['algorithm']}, {p['evaluation']} evaluation ({report['wall_s']:.1f} s)"),
             (f"  mean steps per trial over {window}: {report['late_mean']:.2f} "
              f"(median of runs {report['late_median']:.2f}; optimum {report['optimum']})"),
             "  learning curve (mean steps per trial): "
             + " ".join(f"{v:g}" for v in report["curve"]),
             "  trace of one more trial of run 0 (Table 6.1):",
             (f"    {'t':>2} {'pos':<4} {'V':>6}  {'action':<7} {'winner rule':<48} {'q_w':>6} "
              f"{'e_w':>5} {'guess':>6}  reward")]
    for t, row in enumerate(report["trace"], 1):
        for j, ev in enumerate(row["evaluations"]):
            head = f"{t:>2} {row['position']:<4} {row['V']:6.2f}" if j == 0 else " " * 14
            tail = f"  {row['reward']:g}" if j == 0 else ""
            mark = "*" if ev["combination"] == row["action"] else " "
            lines.append(f"    {head} {mark}{ev['combination']:<7} {ev['rule']:<48} {ev['q']:6.2f} "
                         f"{ev['e']:5.2f} {ev['guess']:6.2f}{tail}")
    lines.append("    (* = executed)")
    return "\n".join(lines)


def plot(report: dict[str, Any], path: str) -> Path:
    """Figure 6.7: mean steps per trial over the runs, shaded from the fewest to the
    most steps a run took in that trial, with the optimum dotted."""
    from pcbl.core.figures import new_figure, save_figure

    p = report["parameters"]
    figure = new_figure(8.0, 4.6)
    axes = figure.add_subplot()
    trials = np.arange(1, len(report["curve"]) + 1)
    steps = np.array(report["steps"])
    axes.fill_between(trials, steps.min(axis=0), steps.max(axis=0), color="0.6", alpha=0.3,
                      linewidth=0, label=f"band: fewest to most steps of the {p['runs']} runs")
    axes.plot(trials, report["curve"], color="black", label=f"partial rules, mean of {p['runs']} runs")
    axes.axhline(report["optimum"], color="black", linestyle=":",
                 label=f"optimum ({report['optimum']:g} steps)")
    axes.set_yscale("log")
    axes.set_xlabel("trial")
    axes.xaxis.get_major_locator().set_params(integer=True)
    axes.set_ylabel("steps to the goal (log scale)")
    axes.set_title(f"Landmark navigation, learning curve (Figure 6.7): {p['runs']} runs x "
                   f"{p['trials']} trials")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize="small",
                frameon=False)
    return save_figure(figure, path)


EXPERIMENT = register(Experiment(
    name="landmarks",
    summary="partial rule learning of the landmark navigation task: learning curve and "
            "trace (Figure 6.7, Table 6.1)",
    parameters=LandmarksParameters, run=run, format=format_report, plot=plot, check=check,
    parallel=True, headline=headline))
