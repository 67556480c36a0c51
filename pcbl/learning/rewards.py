"""Many reward signals (section 6.5.2).

"We propose to set up as many learning systems as reward signals, and evaluate each
combination of elementary actions using the sum of the reward predictions made by each
system" (section 6.5.2).  :class:`MultiRewardLearner` holds one
:class:`PartialRuleLearner` per signal, all over the same detectors and actions, each with
its own rules and its own generator stream.  Each slice:

* every sub-learner evaluates the situation (its winner rule and guess per combination);
* the combination executed is the one with the largest *sum of guesses* (ties: lowest
  index); the goodness used by sub-learner i is its own value of the combination with
  the largest *sum of values* (the a* of the Q-learning derivation, section 6.5.2);
* every sub-learner updates its statistics and rules with its own reward r_i.

This is the re-structured slice of Algorithm 6.5 whatever the sub-learners'
``restructured`` setting (the joint decision needs every system's evaluation of the
new situation at once).  The reward passed to :meth:`learn` is a sequence with one
value per signal.
:func:`reward_signals` helps build such vectors from named signal functions.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.rules import PartialRule


class MultiRewardLearner:
    """One partial rule learner per reward signal, arbitrated by summed predictions."""

    def __init__(self, features: FeatureDetectors, space: ActionSpace, signals: Sequence[str],
                 config: PartialRuleConfig | None = None, *, rng: np.random.Generator,
                 rules: Sequence[Sequence[PartialRule]] = ()):
        if not signals:
            raise ValueError("at least one reward signal")
        self.signals = tuple(signals)
        self.space = space
        seeds = rng.spawn(len(self.signals))
        rules = list(rules) or [()] * len(self.signals)
        if len(rules) != len(self.signals):
            raise ValueError("one list of hand-written rules per reward signal")
        self.learners = [PartialRuleLearner(features, space, config, rng=g, rules=r)
                         for g, r in zip(seeds, rules)]
        self._pending: tuple[np.ndarray, int] | None = None
        self.last_action: int | None = None

    def act(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=bool)
        if self._pending is not None and np.array_equal(self._pending[0], obs):
            k = self._pending[1]
        else:
            evs = []
            for L in self.learners:
                L._set_active(obs)
                evs.append(L._evaluate(L._ac))
            k = int(np.argmax(sum(ev.guesses for ev in evs)))
        self._pending = None
        self._set_action(k)
        return self.space.combinations[k]

    def learn(self, rewards: Sequence[float], next_observation: np.ndarray,
              terminated: bool, truncated: bool = False) -> None:
        rewards = np.asarray(rewards, dtype=np.float64).reshape(-1)
        if len(rewards) != len(self.learners):
            raise ValueError(f"expected {len(self.learners)} rewards ({', '.join(self.signals)}), got {len(rewards)}")
        obs = np.asarray(next_observation, dtype=bool)
        steps = [L.observe(obs, evaluate=not terminated) for L in self.learners]
        if terminated:
            vs = [0.0] * len(self.learners)
        else:
            evs = [ev for _, ev in steps]
            a_star = int(np.argmax(sum(ev.values for ev in evs)))
            vs = [float(ev.values[a_star]) for ev in evs]
            self._pending = (obs.copy(), int(np.argmax(sum(ev.guesses for ev in evs))))
        for L, (ant, _), r, v in zip(self.learners, steps, rewards, vs):
            L.update(ant, float(r), v)
        if terminated or truncated:
            self._pending = None
        self.last_action = None

    def _set_action(self, k: int) -> None:
        self.last_action = k
        for L in self.learners:
            L.last_action = k


def reward_signals(*signals: Callable[..., float]) -> Callable[..., np.ndarray]:
    """Combine reward functions into one function returning the vector of their values."""
    def vector(*args, **kwargs) -> np.ndarray:
        return np.array([float(f(*args, **kwargs)) for f in signals])
    return vector
