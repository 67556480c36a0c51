"""Tree-based vs brute-force action evaluation as void motors are added (section
6.5.1, Figure 6.18).

The landmark task of section 6.3 gets ``n`` void motors: two-valued motors whose
actions have no effect on the world, so the learner evaluates 9 x 2^n combinations.
For every ``n`` from 0 to ``void_motors``:

* **evaluator time per decision**: one learning run with brute force and Algorithm 6.1
  (whose decision is made right before the step, so the rule table seen after the step
  is still the one the decision used); at every decision both evaluators get the same
  input -- the learner's ranked active rules (``last_order``) with one guess per rule
  drawn here -- and each is timed alone, the fastest of ``repeat`` runs:
  :func:`~pcbl.learning.evaluation.brute_force` with the gather of the rules'
  accordance rows, :class:`~pcbl.learning.evaluation.Tree` with the gather of their
  command rows.  Their results (winners, value, best guess,
  candidate combinations) are compared: ``mismatches`` counts decisions where any
  differs;
* **learning time** (Figure 6.18 times "10 repetitions of 50 learning trials"): the
  same runs with ``evaluation="brute"`` and with ``"tree"``, wall time of the whole
  learning per learning step.  The runs are not step-for-step the same: brute force
  draws one random guess per combination (Algorithm 6.2), the tree one per active
  rule (Algorithm 6.6), so the choices agree only in distribution; the time per step
  is compared.  The learner's tree path still gathers the accordance rows to check
  that its prefix of ranked rules covers every combination, and Algorithm 6.1
  computes v by brute force, so this ratio stays below the evaluator's.

Run ``k`` uses learner seed ``seed + k`` and environment seed ``1000 + seed + k``.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import Experiment, Progress, register
from .landmarks import ALGORITHMS, make_learner


@dataclass
class TreeVsBruteParameters:
    """Parameters of ``pcbl experiment tree-vs-brute``."""

    void_motors: int = 9
    """Largest number of void motors; 9 gives 9 x 2^9 = 4608 combinations, the first count past 4096."""
    runs: int = 1
    """Learning runs per number of void motors (Figure 6.18: 10)."""
    trials: int = 10
    """Learning trials per run (Figure 6.18: 50)."""
    seed: int = 0
    """Run k uses learner seed seed+k and environment seed 1000+seed+k."""
    algorithm: str = "6.5"
    """6.5 (section 6.5.1 assumes it: one evaluation per slice) or 6.1 (a second,
    brute-force evaluation gives v)."""
    repeat: int = 3
    """Times each evaluator runs on each decision's input; the fastest counts (less noise
    from other processes)."""


def check(params: TreeVsBruteParameters) -> None:
    """ValueError for a negative or too large number of void motors, no run or trial."""
    if not 0 <= params.void_motors <= 12:
        raise ValueError("--void-motors must be in 0..12 (9 x 2^12 = 36864 combinations)")
    if params.runs < 1 or params.trials < 1 or params.repeat < 1:
        raise ValueError("tree-vs-brute needs at least 1 run, 1 trial and 1 repeat")
    if params.algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {params.algorithm!r}; algorithms: " + ", ".join(ALGORITHMS))


class VoidMotors:
    """The landmark environment driven by combinations with extra void motors: only
    the first two entries (``we``, ``ns``) reach the world."""

    def __init__(self, env):
        self.env = env

    def reset(self, **options):
        return self.env.reset(**options)

    def step(self, action):
        return self.env.step(action[:2])


def _same(a, b) -> bool:
    return (a.value == b.value and a.guess == b.guess and a.best == b.best
            and np.array_equal(a.candidates, b.candidates) and np.array_equal(a.winners, b.winners))


def compare_evaluators(space, params: TreeVsBruteParameters, seed: int) -> dict[str, Any]:
    """Evaluator-only timing and agreement over the decisions of one learning run."""
    from sim2d.landmarks import LandmarkNavigation, run_trials

    from ..learning import confidence as eq
    from ..learning.evaluation import Tree, brute_force

    learner = make_learner("brute", "6.1", seed, space)
    tree, rng = Tree(space), np.random.default_rng(seed + 7)
    tally = _tally()

    def decision(_trial, _info, _action, _reward) -> None:
        t, order = learner.table, learner.last_order
        q = t.q[order]
        ga = eq.guess(q, eq.epsilon(t.e[order], t.c[order], learner.e_bar), rng.uniform(-1.0, 1.0, len(order)))
        brute_s = tree_s = np.inf
        for _ in range(params.repeat):
            t0 = time.perf_counter()
            by_brute = brute_force(t.acc[order], q, ga)
            t1 = time.perf_counter()
            by_tree = tree.evaluate(t.cmd[order], q, ga)
            t2 = time.perf_counter()
            brute_s, tree_s = min(brute_s, t1 - t0), min(tree_s, t2 - t1)
        tally["brute_s"] += brute_s
        tally["tree_s"] += tree_s
        tally["decisions"] += 1
        tally["mismatches"] += not _same(by_brute, by_tree)
        tally["rules_used"] += tree.rules_used
        tally["leaves"] += len(tree.leaves)

    run_trials(VoidMotors(LandmarkNavigation()), learner, params.trials, seed=1000 + seed, on_step=decision)
    return tally


def _tally() -> dict[str, float]:
    """Zeroed counters of :func:`compare_evaluators` (one run, or summed over runs)."""
    return {"decisions": 0, "mismatches": 0, "brute_s": 0.0, "tree_s": 0.0, "rules_used": 0,
            "leaves": 0}


def learning_time(space, evaluation: str, params: TreeVsBruteParameters, seed: int) -> tuple[float, list[int]]:
    """Wall seconds and steps per trial of one learning run."""
    from sim2d.landmarks import LandmarkNavigation, run_trials

    learner = make_learner(evaluation, params.algorithm, seed, space)
    t0 = time.perf_counter()
    steps = run_trials(VoidMotors(LandmarkNavigation()), learner, params.trials, seed=1000 + seed)
    return time.perf_counter() - t0, steps


def run(params: TreeVsBruteParameters, progress: Progress | None = None) -> dict[str, Any]:
    """Run the experiment; a JSON-ready report (see the module docstring)."""
    from sim2d.landmarks import MOTORS

    from ..learning import ActionSpace

    check(params)
    rows = []
    for void in range(params.void_motors + 1):
        space = ActionSpace.of(dict(MOTORS) | {f"void{k}": ("0", "1") for k in range(void)})
        total = _tally()
        seconds = {"brute": 0.0, "tree": 0.0}
        steps: dict[str, list[int]] = {"brute": [], "tree": []}
        for k in range(params.runs):
            for key, value in compare_evaluators(space, params, params.seed + k).items():
                total[key] += value
            for evaluation in ("brute", "tree"):
                s, n = learning_time(space, evaluation, params, params.seed + k)
                seconds[evaluation] += s
                steps[evaluation] += n
        d = total["decisions"]
        rows.append({
            "void_motors": void, "combinations": space.n_combinations, "decisions": d,
            "mismatches": total["mismatches"],
            "brute_us_per_decision": round(1e6 * total["brute_s"] / d, 1),
            "tree_us_per_decision": round(1e6 * total["tree_s"] / d, 1),
            "speedup": round(total["brute_s"] / total["tree_s"], 2),
            "tree_rules_used": round(total["rules_used"] / d, 2),
            "tree_leaves": round(total["leaves"] / d, 2),
            "learning_brute_s": round(seconds["brute"], 3), "learning_tree_s": round(seconds["tree"], 3),
            "learning_brute_steps": sum(steps["brute"]), "learning_tree_steps": sum(steps["tree"]),
            "learning_speedup": round((seconds["brute"] / sum(steps["brute"]))
                                      / (seconds["tree"] / sum(steps["tree"])), 2)})
        if progress is not None:
            progress(f"tree-vs-brute: void motors {void + 1}/{params.void_motors + 1}")
    return {"experiment": "tree-vs-brute", "parameters": asdict(params), "rows": rows,
            "identical": all(r["mismatches"] == 0 for r in rows)}


def format_report(report: dict[str, Any]) -> str:
    p = report["parameters"]
    lines = [(f"tree-vs-brute: landmark task + void motors, {p['runs']} runs x {p['trials']} "
              f"trials, seed {p['seed']}, Algorithm {p['algorithm']}"),
             (f"  {'void':>4} {'combos':>6} {'decisions':>9} {'brute us':>9} {'tree us':>8} "
              f"{'speedup':>7} {'rules':>5} {'leaves':>6} {'learn brute s':>13} {'tree s':>7} "
              f"{'speedup':>7}  identical")]
    for r in report["rows"]:
        same = "yes" if r["mismatches"] == 0 else f"NO ({r['mismatches']} decisions)"
        lines.append(f"  {r['void_motors']:>4} {r['combinations']:>6} {r['decisions']:>9} "
                     f"{r['brute_us_per_decision']:>9.1f} {r['tree_us_per_decision']:>8.1f} "
                     f"{r['speedup']:>7.2f} {r['tree_rules_used']:>5.1f} {r['tree_leaves']:>6.1f} "
                     f"{r['learning_brute_s']:>13.2f} {r['learning_tree_s']:>7.2f} "
                     f"{r['learning_speedup']:>7.2f}  {same}")
    lines.append("  (us: evaluator alone per decision on identical inputs; rules, leaves: the "
                 "tree's means; learn: wall time of the whole learning runs, speedup per "
                 "learning step; identical: the evaluators' results on identical inputs)")
    return "\n".join(lines)


def plot(report: dict[str, Any], path: str) -> Path:
    """Figure 6.18: time per decision of both evaluators against the combinations."""
    from ..gaitplot import _figure, _save

    rows = report["rows"]
    figure = _figure(7.0, 4.0)
    axes = figure.add_subplot()
    combos = [r["combinations"] for r in rows]
    axes.plot(combos, [r["brute_us_per_decision"] for r in rows], "o-", color="black", label="brute force")
    axes.plot(combos, [r["tree_us_per_decision"] for r in rows], "s--", color="0.4", label="tree")
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel("combinations of elementary actions")
    axes.set_ylabel("evaluation time per decision (us)")
    axes.set_title("Tree-based vs brute-force action evaluation (void motors)")
    axes.legend()
    return _save(figure, path)


EXPERIMENT = register(Experiment(
    name="tree-vs-brute",
    summary="tree-based vs brute-force action evaluation time as void motors are added "
            "(Figure 6.18)",
    parameters=TreeVsBruteParameters, run=run, format=format_report, plot=plot, check=check))
