"""Many reward signals (section 6.5.2): one learner per signal, summed predictions."""
import numpy as np
import pytest

from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.partial_rule import PartialRuleConfig
from pcbl.learning.protocol import Learner
from pcbl.learning.rewards import MultiRewardLearner, reward_signals
from pcbl.learning.rules import PartialCommand, PartialRule, PartialView
from sim2d.landmarks import DETECTORS, MOTORS, LandmarkConfig, LandmarkNavigation


def test_combination_with_the_largest_sum_is_executed_and_each_system_learns_its_reward():
    fd = FeatureDetectors(("x",))
    space = ActionSpace.of({"m": ["0", "1", "2"]})

    def rules(values):
        return [PartialRule(PartialView(), PartialCommand.of(space, m=str(k)), q=v, e=0.0, i=10)
                for k, v in enumerate(values)]

    L = MultiRewardLearner(fd, space, ("food", "pain"), PartialRuleConfig(initial_rules="empty"),
                           rng=np.random.default_rng(0), rules=[rules([10, 6, 0]), rules([-10, 5, 0])])
    assert isinstance(L, Learner)
    obs = np.array([True])
    assert tuple(L.act(obs)) == (1,)            # 6 + 5 beats 10 - 10 and 0 + 0
    L.learn([1.0, 2.0], obs, terminated=True)
    food, pain = (sub.table for sub in L.learners)
    s = food.slot_of(PartialRule(PartialView(), PartialCommand.of(space, m="1")))
    assert food.q[s] == pytest.approx(6 * 0.9 + 1.0 * 0.1)   # MAM rate alpha (i = 10)
    assert pain.q[s] == pytest.approx(5 * 0.9 + 2.0 * 0.1)
    with pytest.raises(ValueError, match="expected 2 rewards"):
        L.act(obs)
        L.learn([1.0], obs, terminated=True)


@pytest.mark.slow
def test_two_signals_learn_the_landmark_task():
    """Food (100 at the goal) and bumps (-1 when a move hits the lake or the border)."""
    fd, space = FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS)
    signals = reward_signals(lambda r, a, moved: r,
                             lambda r, a, moved: -1.0 if not moved and tuple(a) != (1, 1) else 0.0)
    late = []
    for seed in range(4):                 # 4 runs: one alone may loop a while (docs/learning.md)
        L = MultiRewardLearner(fd, space, ("food", "bumps"), rng=np.random.default_rng(seed))
        env = LandmarkNavigation(LandmarkConfig(max_steps=200))
        obs, _ = env.reset(seed=50 + seed)
        steps = []
        for _ in range(50):
            obs, _ = env.reset()
            n = 0
            while True:
                a = L.act(obs)
                before = env.area
                obs, r, term, trunc, _ = env.step(a)
                L.learn(signals(r, a, env.area != before), obs, term, trunc)
                n += 1
                if term or trunc:
                    break
            steps.append(n)
        late.append(np.mean(steps[39:50]))
    assert np.mean(late) < 8
