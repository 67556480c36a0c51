"""Speed measurements (learning steps per second); no test asserts on them.  The
landmark task's learning curve and the tree-vs-brute-force timing of Figure 6.18 are
experiments: ``pcbl experiment landmarks`` and ``pcbl experiment tree-vs-brute``.

The reference task of the issue: 12 binary features, 6 motors of 2 actions each (64
combinations), up to mu = 10,000 rules.  :class:`SyntheticTask` is a small categorizable
task of that shape: detectors are random bits; the reward is the number of motors
1..3 whose value equals detector 1..3 (reward depends on few features and actions).
Observations and rewards are precomputed so that only the learner is timed.

    PYTHONPATH=. python -m pcbl.experiments.learning_bench
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from pcbl.learning.actions import ActionSpace, ElementaryAction
from pcbl.learning.features import FeatureDetectors, Literal
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.qlearning import QLearner, QLearningConfig
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView


def reference_task(n_features: int = 12, n_motors: int = 6, values: int = 2):
    features = FeatureDetectors(tuple(f"f{k}" for k in range(n_features)))
    space = ActionSpace.of({f"m{k}": [f"v{v}" for v in range(values)] for k in range(n_motors)})
    return features, space


def _observations(features: FeatureDetectors, steps: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).random((steps + 1, len(features))) < 0.5


def _reward(obs: np.ndarray, action: np.ndarray) -> float:
    return float(sum(int(action[k]) == int(obs[k]) for k in range(3)))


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


def partial_rule_steps_per_second(steps: int = 2000, mu: int = 10_000, evaluation: str = "brute",
                                  seed: int = 0, full: bool = True, restructured: bool = True) -> dict:
    """Learning steps/s of the partial rule learner on the reference task.

    ``full``: prefill the controller to mu - tau rules first, so every step works on a
    controller of (about) mu rules."""
    features, space = reference_task()
    config = replace(PartialRuleConfig(), mu=mu, evaluation=evaluation, restructured=restructured)
    L = PartialRuleLearner(features, space, config, rng=np.random.default_rng(seed))
    if full:
        prefill(L, np.random.default_rng(seed + 1), mu - config.tau)
    obs = _observations(features, steps, seed + 2)
    rewards = []
    a = L.act(obs[0])
    chunk, chunks, active = 250, [], []
    t0 = t1 = time.perf_counter()
    for k in range(steps):
        r = _reward(obs[k], a)
        L.learn(r, obs[k + 1], False)
        a = L.act(obs[k + 1])
        rewards.append(r)
        active.append(len(L._ac))
        if (k + 1) % chunk == 0:
            t2 = time.perf_counter()
            chunks.append(chunk / (t2 - t1))
            t1 = t2
    dt = time.perf_counter() - t0
    return {"learner": "partial_rule", "evaluation": evaluation, "restructured": restructured,
            "steps": steps, "seconds": dt, "steps_per_second": steps / dt,
            "best_chunk_steps_per_second": max(chunks, default=steps / dt),
            "rules": L.table.size, "mean_active_rules": float(np.mean(active)),
            "rules_created": L.rules_created, "rules_removed": L.rules_removed,
            "mean_reward": float(np.mean(rewards))}


def qlearning_steps_per_second(steps: int = 200_000, seed: int = 0) -> dict:
    """Learning steps/s of Q-learning (act + learn) on the reference task."""
    features, space = reference_task()
    L = QLearner(features, space, QLearningConfig(), rng=np.random.default_rng(seed))
    obs = _observations(features, steps, seed + 2)
    rng = np.random.default_rng(seed + 3)
    rewards = rng.random(steps)
    L.act(obs[0])
    chunk, chunks = 20_000, []
    t0 = t1 = time.perf_counter()
    for k in range(steps):
        L.learn(rewards[k], obs[k + 1], False)
        L.act(obs[k + 1])
        if (k + 1) % chunk == 0:
            t2 = time.perf_counter()
            chunks.append(chunk / (t2 - t1))
            t1 = t2
    dt = time.perf_counter() - t0
    return {"learner": "qlearning", "steps": steps, "seconds": dt, "steps_per_second": steps / dt,
            "best_chunk_steps_per_second": max(chunks, default=steps / dt), "states": len(L.states)}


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
    for ev in ("brute", "tree"):
        for restructured in (True, False):
            print(partial_rule_steps_per_second(evaluation=ev, restructured=restructured))
    print(partial_rule_steps_per_second(full=False))
    print(qlearning_steps_per_second())
    for ev in ("brute", "tree"):
        print(landmarks_steps_per_second(evaluation=ev))


if __name__ == "__main__":
    main()
