"""Tree-based vs brute-force action evaluation as void motors are added (section 6.5.1,
Figure 6.18).

Figure 6.18 shows "the time taken in the execution of 10 repetitions of 50 learning
trials in the toy example described in section 6.3" with "some void motors or motors
whose actions have no effect in the environment" (section 6.5.1): the whole learning,
not the evaluation alone.  Here the landmark task of section 6.3 gets ``n`` void
motors (two values each, never reaching the world), so the learner evaluates 9 x 2^n
combinations, under Algorithm 6.5 (section 6.5.1 assumes it: one action
evaluation per slice).  For every ``n`` from 0 to ``void_motors`` and every run:

* **learning time, same decisions**: the learning run with the tree (Algorithms
  6.6-6.7, one random guess per active rule) and the same run with brute force given
  the same guesses (:class:`SameDraws`: the winner of every combination by
  :func:`~pcbl.learning.evaluation.first_accordant`).  Both evaluators give the same
  winners, v, best rule and candidate combinations, so with the same seeds the two
  runs make the same decisions and end with the same statistics (``identical_runs``
  checks the steps of every trial and the rules' q, e, i); their CPU times are the
  whole learning (act + learn + the environment), so their ratio is Figure 6.18's;
* **learning time, Algorithm 6.2**: the learner's own brute force, one guess per
  *combination* as Algorithm 6.2 draws them (section 6.2); its runs make other
  choices, so it is compared per learning step;
* **evaluator time on identical inputs**: a further run of :class:`SameDraws` that, at
  every evaluation, gives both evaluators the same ranked active rules and guesses,
  times each alone (the fastest of ``repeat`` calls: the brute force with the gather
  of the rules' accordance rows, the tree with the gather of their command rows; the
  tree's per-combination winners are unpacked only afterwards, for the comparison, as
  the learner never reads them) and counts the evaluations whose value, best guess,
  best rule, candidates or winners differ (``mismatches``).

Times are CPU seconds of this process (``time.process_time``; the machine may be
shared), the fastest of ``repeat`` repetitions of each learning run (interleaved);
evaluator calls are timed with ``time.perf_counter``, the fastest of ``repeat``.  Run ``k`` uses
learner seed ``seed + k`` and environment seed ``1000 + seed + k``.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from pcbl.core.limits import MAX_REPEAT, MAX_RUNS
from pcbl.experiments import Experiment, Progress, register
from pcbl.experiments.landmarks import ALGORITHMS, make_learner
from pcbl.learning import PartialRuleLearner
from pcbl.learning.evaluation import Evaluation, Tree, brute_force, from_winners
from sim2d import options
from sim2d.options import SEED, Range


@dataclass
class TreeVsBruteParameters:
    """Parameters of ``pcbl experiment tree-vs-brute``."""

    void_motors: int = 9
    """Largest number of void motors; 9 gives 9 x 2^9 = 4608 combinations, the first count past 4096."""
    runs: int = 1
    """Learning runs per number of void motors (Figure 6.18: 10, ``--runs 10``)."""
    trials: int = 10
    """Learning trials per run (Figure 6.18: 50, ``--trials 50``)."""
    seed: int = 0
    """Run k uses learner seed seed+k and environment seed 1000+seed+k."""
    algorithm: str = "6.5"
    """6.5 (section 6.5.1 assumes it: one evaluation per slice) or 6.1 (a second,
    brute-force evaluation gives v, for the tree too)."""
    repeat: int = 3
    """Times each learning run is repeated and each evaluator runs on each evaluation's
    input; the fastest counts (less noise from other processes, and the first runs of
    a process pay the memory allocator's page faults)."""

    RANGES: ClassVar[dict[str, Range]] = {
        "void_motors": Range(int, 0, 12),         # 9 x 2^12 = 36864 combinations
        "runs": Range(int, 1, MAX_RUNS), "trials": Range(int, 1, MAX_RUNS), "seed": SEED,
        "algorithm": Range(str, choices=tuple(ALGORITHMS)), "repeat": Range(int, 1, MAX_REPEAT)}
    """The valid values of each parameter (:mod:`sim2d.options`)."""


def check(params: TreeVsBruteParameters) -> None:
    """OptionError for a parameter out of its range."""
    options.check(params, "parameter")


class VoidMotors:
    """The landmark environment driven by combinations with extra void motors: only
    the first two entries (``we``, ``ns``) reach the world."""

    def __init__(self, env):
        self.env = env

    def reset(self, **options):
        return self.env.reset(**options)

    def step(self, action):
        return self.env.step(action[:2])


class SameDraws(PartialRuleLearner):
    """The learner with the tree's random guesses (Algorithm 6.6: one uniform number per
    active rule, the j-th ranked rule getting the j-th, drawn before the ranking as the
    tree path of :meth:`PartialRuleLearner._evaluate` draws them) and brute force finding
    the winners (the learner's ranked prefix, widened until every combination has a
    rule in accordance).  With the same seed it makes the tree learner's decisions.

    ``compare``: at every evaluation also build the tree on the same ranked rules and
    guesses, time both evaluators alone and tally the differences in :attr:`tally`."""

    def __init__(self, *args, compare: bool = False, repeat: int = 1, **kwargs):
        super().__init__(*args, **kwargs)
        self.compare, self.repeat = compare, repeat
        self.tally = _tally()
        self._timed_tree = Tree(self.space)

    def _evaluate(self, ac: np.ndarray) -> Evaluation:
        u = self.rng.uniform(-1.0, 1.0, len(ac))
        order, winners = self._ranked(ac)
        qo, ga = self._guesses(order, u[: len(order)])
        ev = from_winners(winners, qo, ga)
        if self.compare:
            self._compare(order, qo, ga)
        self.last_evaluation, self.last_order = ev, order
        return ev

    def _compare(self, order: np.ndarray, q: np.ndarray, ga: np.ndarray) -> None:
        t, tree, tally = self.table, self._timed_tree, self.tally
        brute_s = tree_s = np.inf
        for _ in range(self.repeat):              # each evaluator's calls in a row: neither
            t0 = time.perf_counter()              # runs in the caches the other left
            by_brute = brute_force(t.accordance(order), q, ga)
            brute_s = min(brute_s, time.perf_counter() - t0)
        for _ in range(self.repeat):
            t0 = time.perf_counter()
            by_tree = tree.evaluate(t.cmd, q, ga, rows=order)
            tree_s = min(tree_s, time.perf_counter() - t0)
        tally["brute_s"] += brute_s
        tally["tree_s"] += tree_s
        tally["decisions"] += 1
        tally["mismatches"] += not _same(by_brute, by_tree)
        tally["rules_used"] += tree.rules_used
        tally["leaves"] += tree.leaf_count


def _same(a: Evaluation, b: Evaluation) -> bool:
    return (a.value == b.value and a.guess == b.guess and a.best == b.best
            and np.array_equal(a.candidates, b.candidates) and np.array_equal(a.winners, b.winners))


def _tally() -> dict[str, float]:
    """Zeroed counters of the evaluator comparison (one run, or summed over runs)."""
    return {"decisions": 0, "mismatches": 0, "brute_s": 0.0, "tree_s": 0.0, "rules_used": 0,
            "leaves": 0}


def _learner(kind: str, params: TreeVsBruteParameters, seed: int, space) -> PartialRuleLearner:
    """"tree", "brute" (Algorithm 6.2) or "same-draws" (:class:`SameDraws`; "compare":
    timing both evaluators), with the landmark task's parameters."""
    if kind in ("tree", "brute"):
        return make_learner(kind, params.algorithm, seed, space)
    return make_learner("tree", params.algorithm, seed, space, learner=SameDraws,
                        compare=kind == "compare", repeat=params.repeat)


def learning_run(kind: str, params: TreeVsBruteParameters, seed: int, space):
    """One learning run: (CPU seconds, steps per trial, learner)."""
    from sim2d.landmarks import LandmarkNavigation, run_trials

    learner = _learner(kind, params, seed, space)
    t0 = time.process_time()
    steps = run_trials(VoidMotors(LandmarkNavigation()), learner, params.trials, seed=1000 + seed)
    return time.process_time() - t0, steps, learner


def _same_run(a: PartialRuleLearner, b: PartialRuleLearner) -> bool:
    """The two learners ended with the same rules and statistics."""
    ta, tb = a.table, b.table
    return (a.steps == b.steps and np.array_equal(ta.live_slots(), tb.live_slots())
            and all(np.array_equal(getattr(ta, k), getattr(tb, k)) for k in ("q", "e", "i", "cmd")))


def _warm_allocator() -> None:
    """Free one 16 MiB block.  glibc's malloc gives blocks above its mmap threshold (128
    KiB at start) back to the system when freed and raises the threshold only once a
    block that large is freed: until then brute force's temporaries (rules x
    combinations, about 1 MiB at 4608 combinations) page-fault on every evaluation,
    which made it several times slower depending on what the process had run before."""
    np.ones(16 << 20, dtype=np.uint8)


def run(params: TreeVsBruteParameters, progress: Progress | None = None) -> dict[str, Any]:
    """Run the experiment; a JSON-ready report (see the module docstring)."""
    from pcbl.learning import ActionSpace
    from sim2d.landmarks import MOTORS

    check(params)
    _warm_allocator()
    rows = []
    for void in range(params.void_motors + 1):
        space = ActionSpace.of(dict(MOTORS) | {f"void{k}": ("0", "1") for k in range(void)})
        total = _tally()
        seconds = dict.fromkeys(("tree", "same-draws", "brute"), 0.0)
        steps = dict.fromkeys(seconds, 0)
        identical_runs = True
        for k in range(params.runs):
            seed = params.seed + k
            best, learners, trial_steps = dict.fromkeys(seconds, np.inf), {}, {}
            for _ in range(params.repeat):        # interleaved, so that load drifts hit all alike
                for kind in seconds:
                    s, trial_steps[kind], learners[kind] = learning_run(kind, params, seed, space)
                    best[kind] = min(best[kind], s)
            for kind in seconds:
                seconds[kind] += best[kind]
                steps[kind] += sum(trial_steps[kind])
            identical_runs &= (trial_steps["same-draws"] == trial_steps["tree"]
                               and _same_run(learners["tree"], learners["same-draws"]))
            _, _, compared = learning_run("compare", params, seed, space)
            for key, value in compared.tally.items():
                total[key] += value
        d = total["decisions"]
        rows.append({
            "void_motors": void, "combinations": space.n_combinations, "decisions": d,
            "mismatches": total["mismatches"],
            "brute_us_per_decision": round(1e6 * total["brute_s"] / d, 1),
            "tree_us_per_decision": round(1e6 * total["tree_s"] / d, 1),
            "speedup": round(total["brute_s"] / total["tree_s"], 2),
            "tree_rules_used": round(total["rules_used"] / d, 2),
            "tree_leaves": round(total["leaves"] / d, 2),
            "learning_tree_s": round(seconds["tree"], 3),
            "learning_brute_s": round(seconds["same-draws"], 3),
            "learning_tree_steps": steps["tree"], "learning_brute_steps": steps["same-draws"],
            "identical_runs": identical_runs,
            "learning_speedup": round(seconds["same-draws"] / seconds["tree"], 2),
            "learning_brute62_s": round(seconds["brute"], 3), "learning_brute62_steps": steps["brute"],
            "learning_speedup62": round((seconds["brute"] / steps["brute"])
                                        / (seconds["tree"] / steps["tree"]), 2)})
        if progress is not None:
            progress(f"tree-vs-brute: void motors {void + 1}/{params.void_motors + 1}")
    return {"experiment": "tree-vs-brute", "parameters": asdict(params), "rows": rows,
            "identical": all(r["mismatches"] == 0 and r["identical_runs"] for r in rows)}


def format_report(report: dict[str, Any]) -> str:
    p = report["parameters"]
    lines = [(f"tree-vs-brute: landmark task + void motors, {p['runs']} runs x {p['trials']} "
              f"trials, seed {p['seed']}, Algorithm {p['algorithm']}"),
             (f"  {'void':>4} {'combos':>6} {'decisions':>9} {'brute us':>9} {'tree us':>8} "
              f"{'speedup':>7} {'rules':>5} {'leaves':>6} {'steps':>6} {'brute s':>8} {'tree s':>7} "
              f"{'speedup':>7} {'6.2 s/step':>10}  identical")]
    for r in report["rows"]:
        same = "yes" if r["mismatches"] == 0 and r["identical_runs"] else (
            f"NO ({r['mismatches']} evaluations, runs {'same' if r['identical_runs'] else 'differ'})")
        lines.append(f"  {r['void_motors']:>4} {r['combinations']:>6} {r['decisions']:>9} "
                     f"{r['brute_us_per_decision']:>9.1f} {r['tree_us_per_decision']:>8.1f} "
                     f"{r['speedup']:>7.2f} {r['tree_rules_used']:>5.1f} {r['tree_leaves']:>6.1f} "
                     f"{r['learning_tree_steps']:>6} {r['learning_brute_s']:>8.2f} "
                     f"{r['learning_tree_s']:>7.2f} {r['learning_speedup']:>7.2f} "
                     f"{r['learning_speedup62']:>10.2f}  {same}")
    lines.append("  (us: evaluator alone per evaluation on identical inputs; rules, leaves: the "
                 "tree's means; steps, brute s, tree s: the whole learning runs (CPU seconds), "
                 "brute force given the tree's guesses, so both make the same decisions; 6.2 "
                 "s/step: the speedup per step over brute force with Algorithm 6.2's guesses; "
                 "identical: the evaluators on identical inputs and the paired runs)")
    return "\n".join(lines)


def plot(report: dict[str, Any], path: str) -> Path:
    """Figure 6.18: CPU time of the whole learning with each evaluator against the combinations."""
    from pcbl.core.figures import new_figure, save_figure

    rows = report["rows"]
    figure = new_figure(7.0, 4.0)
    axes = figure.add_subplot()
    combos = [r["combinations"] for r in rows]
    axes.plot(combos, [r["learning_brute_s"] for r in rows], "o-", color="black", label="brute force")
    axes.plot(combos, [r["learning_tree_s"] for r in rows], "s--", color="0.4", label="tree")
    axes.set_xscale("log")
    axes.set_xlabel("combinations of elementary actions (log scale)")
    axes.set_ylabel("learning time (CPU s)")
    p = report["parameters"]
    axes.set_title(f"Brute force vs tree-based evaluation (Figure 6.18): {p['runs']} runs x "
                   f"{p['trials']} trials", fontsize=10)
    axes.legend(loc="upper left", frameon=False)
    return save_figure(figure, path)


EXPERIMENT = register(Experiment(
    name="tree-vs-brute",
    summary="time of the whole learning with tree-based and brute-force action evaluation "
            "as void motors are added (Figure 6.18)",
    parameters=TreeVsBruteParameters, run=run, format=format_report, plot=plot, check=check))
