"""Step-by-step snapshots of the partial rule learner and Q-learning on the reference
task of :mod:`pcbl.experiments.learning_bench`, for ``tests/test_learning_golden.py``.

``tests/golden/learning_steps.json`` was written by this module from the learner as it
was before its speed-up (issue 13); the test asserts that the learner still makes the
same choices and ends every step with the same rules, statistics and eliminations.

    PYTHONPATH=. python tests/golden_learning.py    # rewrite the golden file (only on purpose)
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from pcbl.experiments.learning_bench import prefill, reference_task
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.qlearning import QLearner, QLearningConfig

GOLDEN = Path(__file__).parent / "golden" / "learning_steps.json"

CASES = {
    # name: (config changes, seed, steps, prefilled)
    "brute-6.1-mu400": (dict(mu=400, tau=50, gamma=0.2, alpha=0.2, evaluation="brute"), 0, 1500, False),
    "tree-6.5-mu400": (dict(mu=400, tau=50, gamma=0.2, alpha=0.2, evaluation="tree", restructured=True),
                       1, 1500, False),
    "brute-6.5-mu10000": (dict(mu=10_000, evaluation="brute", restructured=True), 2, 250, True),
    "tree-6.1-mu10000": (dict(mu=10_000, evaluation="tree"), 3, 250, True),
}


def _reward(obs: np.ndarray, action: np.ndarray) -> float:
    return float(sum(int(action[k]) == int(obs[k]) for k in range(3)))


def _table_digest(learner: PartialRuleLearner) -> str:
    t = learner.table
    live = t.live_slots()
    h = hashlib.sha256()
    for arr in (live, t.ids[live], t.q[live], t.e[live], t.i[live], t.pos[live], t.neg[live], t.cmd[live],
                t.parent1[live], t.parent2[live], t.creation_error[live]):
        h.update(np.ascontiguousarray(arr).tobytes())
    h.update(np.array([learner.e_bar, learner.q_min, learner.q_max]).tobytes())
    return h.hexdigest()[:16]


def partial_rule_case(name: str) -> dict:
    changes, seed, steps, full = CASES[name]
    features, space = reference_task()
    config = replace(PartialRuleConfig(), **changes)
    learner = PartialRuleLearner(features, space, config, rng=np.random.default_rng(seed))
    if full:
        prefill(learner, np.random.default_rng(seed + 1), config.mu - config.tau)
    obs = np.random.default_rng(seed + 2).random((steps + 1, len(features))) < 0.5
    actions, digests = [], []
    a = learner.act(obs[0])
    for k in range(steps):
        actions.append(space.index_of(a))
        learner.learn(_reward(obs[k], a), obs[k + 1], k % 97 == 96)
        digests.append(_table_digest(learner))
        a = learner.act(obs[k + 1])
    out = {"actions": actions, "digests": digests,
           "counts": [learner.rules_created, learner.rules_removed, learner.removed_redundant,
                      learner.removed_creation_error]}
    if not full:                                  # the final rules in words (the full tables: digests only)
        t = learner.table
        live = t.live_slots()
        out.update(rules=[t.rule(int(s)).describe(features, space) for s in live],
                   q=[float(x).hex() for x in t.q[live]], e=[float(x).hex() for x in t.e[live]],
                   i=[int(x) for x in t.i[live]])
    return out


def qlearning_case(steps: int = 20_000, seed: int = 5) -> dict:
    features, space = reference_task()
    learner = QLearner(features, space, QLearningConfig(), rng=np.random.default_rng(seed))
    obs = np.random.default_rng(seed + 2).random((steps + 1, len(features))) < 0.5
    a = learner.act(obs[0])
    actions = []
    for k in range(steps):
        actions.append(space.index_of(a))
        learner.learn(_reward(obs[k], a), obs[k + 1], False)
        a = learner.act(obs[k + 1])
    q = learner.q[:len(learner.states)]
    return {"actions_digest": hashlib.sha256(np.array(actions).tobytes()).hexdigest()[:16],
            "q_digest": hashlib.sha256(q.tobytes()).hexdigest()[:16], "states": len(learner.states)}


def snapshot() -> dict:
    return {"partial_rule": {name: partial_rule_case(name) for name in CASES}, "qlearning": qlearning_case()}


if __name__ == "__main__":
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(snapshot(), indent=None, separators=(",", ":")) + "\n")
