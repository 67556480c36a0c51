"""The arbiter of a learner block at run time (docs/language.md section 11).

A learner's generated rule (:mod:`pcbl.lang.learner_lowering`) calls its :class:`Arbiter`
once per slice with the ``decide when`` condition, the slice's reward and the values
of the feature detectors.  The rewards are summed until the next decision; in a slice
where ``decide`` holds, the arbiter runs one slice of the partial rule algorithm of
:class:`~pcbl.learning.PartialRuleLearner` (``learn`` with the summed reward of the
last action, then ``act``: Action Evaluation, Statistics Update, Partial Rule
Management, Algorithms 6.1/6.5, 6.3, 6.4) and returns the chosen action of every motor;
the generated code then performs the sends of those elementary actions.  In other
slices it returns -1 for every motor (nothing is sent).

A frozen learner runs the same Action Evaluation -- for every combination its winner
rule, a guess drawn uniformly from the winner's interval I_w = [q_w - 2 eps_w,
q_w + 2 eps_w], the combination with the largest guess (section 6.2.1, Algorithm 6.2)
-- with the Statistics Update and the Partial Rule Management switched off: the
policy the learner was following, exploration included ("the system always keeps a
certain degree of exploration", section 6.2: beta < 1), not a greedy reading of it.
Given the same rules, statistics, e-bar and random stream it makes the learner's
decisions.  With ``greedy = true`` a frozen learner chooses by :func:`greedy`
instead, the noise-free reading of its rules (not the dissertation's; an option for a
controller that should only exploit).
"""
from __future__ import annotations

import math

import numpy as np

from pcbl.lang.learner_spec import LearnerSpec
from pcbl.learning import PartialRuleLearner, blocks
from pcbl.learning.evaluation import brute_force, rank


def greedy(learner: PartialRuleLearner, observation: np.ndarray) -> int:
    """The noise-free choice of a rule table: for every combination its winner (the most
    relevant active rule in accordance with it, section 6.2.1), then the combination
    whose winner has the largest q; ties go to the most relevant winner, then to the
    lowest combination index."""
    t, features = learner.table, learner.features
    ac = t.active(features.pack(observation), features.mask())
    order = ac[rank(ac, t.rho[ac])]
    q = t.q[order]
    return int(brute_force(t.accordance(order), q, q).candidates[0])


class Arbiter:
    """Feature values in, chosen elementary actions out (see the module docstring)."""

    def __init__(self, spec: LearnerSpec, rng: np.random.Generator):
        self.spec = spec
        self.learner = PartialRuleLearner(blocks.detectors(spec), blocks.action_space(spec),
                                          blocks.config(spec), rng=rng, rules=blocks.partial_rules(spec))
        e_bar = spec.e_bar()
        if e_bar is not None:
            self.learner.e_bar = e_bar
        self.frozen = spec.frozen
        self._greedy = spec.frozen and spec.greedy()
        self._idle = (-1,) * self.learner.space.n_motors
        self._reward = 0.0
        self._acted = False
        self.decided = 0
        """Decisions made so far."""
        self.decisions: list[tuple[np.ndarray, int]] | None = None
        """When set to a list, every decision is appended as (observation, combination)."""

    def __call__(self, decide: bool, reward: float, *features: bool) -> tuple[int, ...]:
        if not math.isfinite(reward):
            raise ValueError(f"the reward of learner {self.spec.name} is {reward}")
        self._reward += reward
        if not decide:
            return self._idle
        obs = np.array(features, dtype=bool)
        if self._acted and not self.frozen:
            self.learner.learn(self._reward, obs, False)
        if self._greedy:
            k = greedy(self.learner, obs)
        else:
            self.learner.act(obs)
            k = self.learner.last_action
        self._acted = True
        self._reward = 0.0
        self.decided += 1
        if self.decisions is not None:
            self.decisions.append((obs, k))
        return tuple(int(v) for v in self.learner.space.combinations[k])
