"""Learning for behavior-based controllers: the partial rule learner (Categorization
System, dissertation chapters 5-6) and Q-learning (Algorithm 4.1).

One concept per module:

* :mod:`~pcbl.learning.features` -- binary feature detectors and their negations;
* :mod:`~pcbl.learning.actions` -- elementary actions grouped by (virtual) motor,
  the ``incompatible(a)`` predicate, the valid combinations;
* :mod:`~pcbl.learning.rules` -- partial views, partial commands, partial rules, their
  composition, and the controller's rule table with the statistics q, e, i;
* :mod:`~pcbl.learning.confidence` -- confidence function, MAM learning rate,
  epsilon_w, relevance, the guess;
* :mod:`~pcbl.learning.evaluation` -- winner-takes-all action evaluation: brute force and
  the tree of Algorithms 6.6-6.7;
* :mod:`~pcbl.learning.partial_rule` -- the learner (Algorithms 6.1/6.5, 6.3, 6.4);
* :mod:`~pcbl.learning.kernels` -- whether the learners' hot loops run compiled
  (numba, optional extra ``fast``; :mod:`~pcbl.learning.numba_kernels`) or as numpy code,
  with the same results;
* :mod:`~pcbl.learning.qlearning` -- Q-learning with epsilon-greedy exploration;
* :mod:`~pcbl.learning.rewards` -- several reward signals (section 6.5.2);
* :mod:`~pcbl.learning.persistence` -- JSON save/load with an exact round trip;
* :mod:`~pcbl.learning.protocol` -- the ``Learner`` protocol both learners follow;
* :mod:`~pcbl.learning.blocks` -- a PCBL learner block as these objects, rules as PCBL text;
* :mod:`~pcbl.learning.export` -- a learned controller written back as PCBL.

Measurements (:mod:`pcbl.experiments.learning_bench`) and the Gymnasium wrappers
(:mod:`pcbl.experiments.gym`, optional extra ``gym``) live with the experiments.

The tasks are environments in :mod:`sim2d.landmarks` and :mod:`pcbl.genghis.gait_task`;
the experiments of chapter 6 are in :mod:`pcbl.experiments`.

May use: numpy, numba (optional), :mod:`pcbl.core`, and :mod:`pcbl.lang` for learner blocks
(:mod:`~pcbl.learning.blocks`) and for writing learned rules back as PCBL
(:mod:`~pcbl.learning.export`); never the compiler, the runtime or anything above.

Example (the landmark task of section 6.3, :mod:`sim2d.landmarks`)::

    import numpy as np
    from pcbl.learning import ActionSpace, FeatureDetectors, PartialRuleConfig, PartialRuleLearner
    from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation, run_trials

    learner = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                                 PartialRuleConfig(), rng=np.random.default_rng(0))
    steps = run_trials(LandmarkNavigation(), learner, 50, seed=1000)
"""
from __future__ import annotations

from pcbl.learning.actions import ActionSpace, ElementaryAction, Motor
from pcbl.learning.features import FeatureDetectors, Literal
from pcbl.learning.partial_rule import PartialRuleConfig, PartialRuleLearner
from pcbl.learning.protocol import Learner
from pcbl.learning.qlearning import QLearner, QLearningConfig
from pcbl.learning.rewards import MultiRewardLearner
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView

__all__ = [
    "ActionSpace", "ElementaryAction", "Motor", "FeatureDetectors", "Literal",
    "PartialRuleConfig", "PartialRuleLearner", "Learner", "QLearner", "QLearningConfig",
    "MultiRewardLearner", "PartialCommand", "PartialRule", "PartialView",
]
