"""Learning speed, ``pcbl bench learning``: steps per second of the learners on the
reference task; no test asserts on them.  The landmark task's learning curve and the
tree-vs-brute-force timing of the whole learning (Figure 6.18) are experiments:
``pcbl experiment landmarks`` and ``pcbl experiment tree-vs-brute``.

The reference task: 12 binary detectors, 6 motors of 2 actions each (64 combinations),
up to mu = 10,000 rules.  Detectors are random bits; the reward is the number of
motors 1..3 whose value equals detector 1..3 (it depends on few features and
actions, a categorizable task).  Observations are drawn before the clock starts, so
only the learner (``act`` + ``learn``) and the reward are timed.  Measured:

* the partial rule learner (Algorithms 6.5 and 6.1, brute-force and tree evaluation)
  on a controller filled to mu - tau random rules first, so every step works at about
  mu = 10,000 rules, after a warm-up (the compiled kernels load on first use);
* Q-learning (Algorithm 4.1) on the same task;
* the ``xcs`` package's XCS (when installed) on the same 12 bits and 64 actions;
* the two action evaluators of :mod:`pcbl.learning.evaluation` alone on identical
  inputs at 4,096 combinations (12 motors of 2 values), as Figure 6.18 compares them.

Steps per second are of wall time (``perf_counter``) and of this process's CPU time
(``process_time``: less sensitive to other jobs on the machine), the best of
``repeat`` runs; the machine's load average is reported with them.
"""
from __future__ import annotations

import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

from pcbl.learning import kernels
from pcbl.learning.actions import ActionSpace, ElementaryAction
from pcbl.learning.evaluation import Tree, brute_force, rank
from pcbl.learning.features import FeatureDetectors, Literal
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.qlearning import QLearner, QLearningConfig
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView


MU = 10_000
"""The rule-table size limit of the reference task."""
GOAL_PARTIAL_RULE = 10_000
GOAL_QLEARNING = 300_000
GOAL_TREE_RATIO = 10.0
"""The goals (issue 13): steps/s of the partial rule learner at mu = 10,000 and of
Q-learning; how many times faster than brute force the tree evaluates 4,096 combinations."""
WARMUP = 200
"""Steps run before the clock starts."""


def reference_task(n_features: int = 12, n_motors: int = 6, values: int = 2):
    features = FeatureDetectors(tuple(f"f{k}" for k in range(n_features)))
    space = ActionSpace.of({f"m{k}": [f"v{v}" for v in range(values)] for k in range(n_motors)})
    return features, space


def _observations(features: FeatureDetectors, steps: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random((steps + 1, len(features))) < 0.5


class _Rewards:
    """The reference task's reward for the k-th observation and an action: how many of
    motors 1..3 equal detectors 1..3.  The observations' first three detectors are read
    before the clock starts (indexing numpy scalars took about as long as a Q-learning
    step)."""

    def __init__(self, obs: np.ndarray):
        self.first = [tuple(row) for row in obs[:, :3].astype(int).tolist()]

    def __call__(self, k: int, action: np.ndarray) -> float:
        o, a = self.first[k], action.tolist()
        return float((a[0] == o[0]) + (a[1] == o[1]) + (a[2] == o[2]))


def prefill(learner: PartialRuleLearner, rng: np.random.Generator, size: int) -> None:
    """Insert random rules (views of 1-3 literals, commands of 1-3 actions) up to ``size``."""
    nf, nm = len(learner.features), learner.space.n_motors
    t = learner.table
    while t.size < size:
        lits = rng.choice(nf, size=rng.integers(1, 4), replace=False)
        view = PartialView(frozenset(Literal(int(k), bool(rng.integers(2))) for k in lits))
        motors = rng.choice(nm, size=rng.integers(1, 4), replace=False)
        cmd = PartialCommand(frozenset(ElementaryAction(int(m), int(rng.integers(len(learner.space.motors[m].values))))
                                       for m in motors))
        rule = PartialRule(view, cmd)
        if t.slot_of(rule) is None:
            t.insert(rule, creation_error=float(rng.random()))


def _timed(step, steps: int) -> tuple[float, float]:
    """(wall seconds, CPU seconds) of ``step(k)`` for k in range(steps)."""
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        step(k)
    return time.perf_counter() - w0, time.process_time() - c0


def _rates(steps: int, runs: list[tuple[float, float]]) -> dict[str, float]:
    return {"steps": steps, "steps_per_second": steps / min(w for w, _ in runs),
            "cpu_steps_per_second": steps / min(c for _, c in runs)}


def partial_rule_steps_per_second(steps: int = 3000, mu: int = MU, evaluation: str = "brute",
                                  seed: int = 0, restructured: bool = True, repeat: int = 1) -> dict:
    """Learning steps/s of the partial rule learner on the reference task, the
    controller first filled to mu - tau rules (each run starts from the same one)."""
    features, space = reference_task()
    config = replace(PartialRuleConfig(), mu=mu, evaluation=evaluation, restructured=restructured)
    obs = _observations(features, WARMUP + steps, seed + 2)
    reward = _Rewards(obs)
    runs, L = [], None
    for _ in range(repeat):
        L = PartialRuleLearner(features, space, config, rng=np.random.default_rng(seed))
        prefill(L, np.random.default_rng(seed + 1), mu - config.tau)
        state = {"a": L.act(obs[0])}

        def step(k: int, L=L, state=state) -> None:
            L.learn(reward(k, state["a"]), obs[k + 1], False)
            state["a"] = L.act(obs[k + 1])

        for k in range(WARMUP):
            step(k)
        runs.append(_timed(lambda k: step(WARMUP + k), steps))
    return {"learner": "partial_rule", "evaluation": evaluation,
            "algorithm": "6.5" if restructured else "6.1", "mu": mu, **_rates(steps, runs),
            "rules": L.table.size, "rules_created": L.rules_created, "rules_removed": L.rules_removed}


def qlearning_steps_per_second(steps: int = 200_000, seed: int = 0, repeat: int = 1) -> dict:
    """Learning steps/s of Q-learning (act + learn) on the reference task."""
    features, space = reference_task()
    obs = _observations(features, steps, seed + 2)
    reward = _Rewards(obs)
    runs, L = [], None
    for _ in range(repeat):
        L = QLearner(features, space, QLearningConfig(), rng=np.random.default_rng(seed))
        state = {"a": L.act(obs[0])}

        def step(k: int, L=L, state=state) -> None:
            L.learn(reward(k, state["a"]), obs[k + 1], False)
            state["a"] = L.act(obs[k + 1])

        runs.append(_timed(step, steps))
    return {"learner": "qlearning", **_rates(steps, runs), "states": len(L.states)}


def xcs_steps_per_second(steps: int = 3000, seed: int = 0, repeat: int = 1) -> dict | None:
    """Steps/s of the ``xcs`` package's XCS (default parameters: at most 200 rules) on
    the reference task's 12 bits and 64 actions and reward; None when it is not
    installed.  It draws from Python's ``random``, seeded here."""
    try:
        import xcs
        from xcs.bitstrings import BitString
        from xcs.scenarios import Scenario
    except ImportError:
        return None
    import random

    features, space = reference_task()
    obs = _observations(features, steps, seed + 2)
    reward = _Rewards(obs)
    situations = [BitString(tuple(bool(b) for b in row)) for row in obs]
    combos = space.combinations

    class ReferenceTask(Scenario):
        def __init__(self):
            self.k = 0

        @property
        def is_dynamic(self):
            return False

        def get_possible_actions(self):
            return range(len(combos))

        def reset(self):
            self.k = 0

        def sense(self):
            return situations[self.k]

        def execute(self, action):
            r = reward(self.k, combos[action])
            self.k += 1
            return r

        def more(self):
            return self.k < steps

    runs, model = [], None
    for _ in range(repeat):
        random.seed(seed)
        scenario = ReferenceTask()
        model = xcs.XCSAlgorithm().new_model(scenario)
        w0, c0 = time.perf_counter(), time.process_time()
        model.run(scenario, learn=True)
        runs.append((time.perf_counter() - w0, time.process_time() - c0))
    return {"learner": "xcs", "version": getattr(xcs, "__version__", "?"), **_rates(steps, runs),
            "rules": len(model)}


def evaluation_speed(evaluations: int = 100, seed: int = 0, motors: int = 12, repeat: int = 3) -> dict:
    """The two evaluators of :mod:`pcbl.learning.evaluation` alone, on identical inputs:
    brute force (the first rule in accordance with each combination, over the ranked
    active rules) and the tree (Algorithms 6.6-6.7), at 2^motors combinations, on a
    controller of mu - tau random rules with random statistics; the fastest of
    ``repeat`` calls each (each evaluator's calls in a row), summed over the
    evaluations.  The tree is the compiled one when numba is there, and the Python
    one (the reference it is checked against) is timed as well; also the learner's
    own tree evaluation on the same states (AC ranked on a prefix, then the tree)."""
    features, space = reference_task(n_motors=motors)
    config = replace(PartialRuleConfig(), mu=MU, evaluation="tree")
    L = PartialRuleLearner(features, space, config, rng=np.random.default_rng(seed))
    rng = np.random.default_rng(seed + 1)
    prefill(L, rng, MU - config.tau)
    t = L.table
    live = t.live_slots()
    t.i[live] = rng.integers(0, 7, len(live))
    t.e[live] = rng.random(len(live))
    t.q[live] = rng.random(len(live)) * 3.0
    L.refresh(live)
    L.e_bar = 0.5
    tree, python_tree = Tree(space), Tree(space, compiled=False)
    brute_s = tree_s = python_s = learner_s = 0.0
    mismatches = 0
    for obs in _observations(features, evaluations - 1, seed + 2):
        ac = t.active(features.pack(obs), L._full)
        order = ac[rank(ac, t.rho[ac])]
        q, ga = L._guesses(order, rng.uniform(-1.0, 1.0, len(order)))
        best = [np.inf, np.inf, np.inf]
        for _ in range(repeat):                   # each evaluator's calls in a row: neither
            t0 = time.perf_counter()              # runs in the caches the other left (as
            by_brute = brute_force(t.accordance(order), q, ga)   # tree-vs-brute times them)
            best[0] = min(best[0], time.perf_counter() - t0)
        for k, evaluator in ((1, tree), (2, python_tree)):
            for _ in range(repeat):
                t0 = time.perf_counter()
                by_tree = evaluator.evaluate(t.cmd, q, ga, rows=order)
                best[k] = min(best[k], time.perf_counter() - t0)
            mismatches += not (by_brute.value == by_tree.value and by_brute.best == by_tree.best
                               and np.array_equal(by_brute.candidates, by_tree.candidates))
        brute_s, tree_s, python_s = brute_s + best[0], tree_s + best[1], python_s + best[2]
        state, own = L.rng.bit_generator.state, np.inf
        for _ in range(repeat):
            L.rng.bit_generator.state = state
            t0 = time.perf_counter()
            L._evaluate(ac)
            own = min(own, time.perf_counter() - t0)
        learner_s += own
    n = evaluations
    return {"combinations": space.n_combinations, "evaluations": n, "rules": t.size,
            "brute_us": brute_s / n * 1e6, "tree_us": tree_s / n * 1e6, "tree_compiled": tree._kernels is not None,
            "python_tree_us": python_s / n * 1e6, "learner_us": learner_s / n * 1e6,
            "tree_speedup": brute_s / tree_s, "python_tree_speedup": brute_s / python_s, "mismatches": mismatches}


def learning_speed(steps: int = 3000, repeat: int = 1) -> dict[str, Any]:
    """Everything ``pcbl bench learning`` reports (see the module docstring)."""
    partial = [partial_rule_steps_per_second(steps, evaluation=ev, restructured=rs, repeat=repeat)
               for rs in (True, False) for ev in ("brute", "tree")]
    return {"partial_rule": partial,
            "qlearning": qlearning_steps_per_second(min(50 * steps, 1_000_000), repeat=repeat),
            "xcs": xcs_steps_per_second(steps, repeat=repeat),
            "evaluation": evaluation_speed(repeat=3),
            "compiled": kernels.compiled() is not None, "numba_installed": kernels.available(),
            "repeat": repeat, "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
            "cores": os.cpu_count(),
            "goals": {"partial_rule_steps_per_second": GOAL_PARTIAL_RULE,
                      "qlearning_steps_per_second": GOAL_QLEARNING, "tree_speedup": GOAL_TREE_RATIO}}


def format_report(report: dict[str, Any]) -> str:
    def verdict(value: float, goal: float) -> str:
        return f"goal >= {goal:,.0f}: {'met' if value >= goal else 'NOT met'}"

    runs = report["repeat"]
    path = "compiled (numba)" if report["compiled"] else \
        "numpy (numba " + ("switched off" if report["numba_installed"] else "not installed") + ")"
    lines = [f"learning speed on the reference task (12 detectors, 64 combinations), the best of {runs} "
             f"run{'s' * (runs != 1)}; partial rule learner: {path}",
             f"  {'learner':<34} {'steps/s':>9} {'CPU steps/s':>12} {'rules':>7}"]
    for r in report["partial_rule"]:
        label = f"partial rule, mu={r['mu']:,}, {r['algorithm']}, {r['evaluation']}"
        lines.append(f"  {label:<34} {r['steps_per_second']:9,.0f} {r['cpu_steps_per_second']:12,.0f} "
                     f"{r['rules']:7,}   ({verdict(r['steps_per_second'], GOAL_PARTIAL_RULE)})")
    q = report["qlearning"]
    lines.append(f"  {'Q-learning':<34} {q['steps_per_second']:9,.0f} {q['cpu_steps_per_second']:12,.0f} "
                 f"{q['states']:7,}   (states; {verdict(q['steps_per_second'], GOAL_QLEARNING)})")
    x = report["xcs"]
    if x is None:
        lines.append("  XCS: the xcs package is not installed")
    else:
        lines.append(f"  {'XCS (xcs ' + x['version'] + ')':<34} {x['steps_per_second']:9,.0f} "
                     f"{x['cpu_steps_per_second']:12,.0f} {x['rules']:7,}")
    e = report["evaluation"]
    speedup = e["tree_speedup"]
    kind = "compiled tree" if e["tree_compiled"] else "tree"
    lines.append(f"  evaluation alone at {e['combinations']:,} combinations ({e['rules']:,} rules, "
                 f"{e['evaluations']} evaluations): brute force {e['brute_us']:,.0f} us, {kind} "
                 f"{e['tree_us']:,.0f} us: {speedup:.1f}x faster (goal >= {GOAL_TREE_RATIO:.0f}x: "
                 f"{'met' if speedup >= GOAL_TREE_RATIO else 'NOT met'})"
                 + (f"; the Python tree {e['python_tree_us']:,.0f} us ({e['python_tree_speedup']:.1f}x)"
                    if e["tree_compiled"] else "")
                 + f"; the learner's own (ranked prefix, tree) {e['learner_us']:,.0f} us")
    if e["mismatches"]:
        lines.append(f"  the evaluators disagreed on {e['mismatches']} evaluations")
    if report["load_average"] is not None:
        lines.append(f"  machine load average {report['load_average']:.2f} on {report['cores']} cores "
                     "(the bench itself counts about 1)")
    return "\n".join(lines)


def landmarks_steps_per_second(trials: int = 50, seed: int = 0, evaluation: str = "tree") -> dict:
    """Learning steps/s on the landmark task (environment included), section 6.3 parameters."""
    from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation, run_trials
    L = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                           PartialRuleConfig(evaluation=evaluation), rng=np.random.default_rng(seed))
    t0 = time.perf_counter()
    steps = run_trials(LandmarkNavigation(), L, trials, seed=seed)
    dt = time.perf_counter() - t0
    return {"learner": "partial_rule/landmarks", "evaluation": evaluation, "steps": sum(steps),
            "seconds": dt, "steps_per_second": sum(steps) / dt}


def main() -> None:
    print(format_report(learning_speed()))
    for ev in ("brute", "tree"):
        print(landmarks_steps_per_second(evaluation=ev))


if __name__ == "__main__":
    main()
