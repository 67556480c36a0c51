"""Q-learning (Algorithm 4.1) with epsilon-greedy exploration."""
import numpy as np
import pytest

from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors
from pcbl.learning.protocol import Learner
from pcbl.learning.qlearning import QLearner, QLearningConfig
from sim2d.landmarks import DETECTORS, MOTORS, LandmarkNavigation, run_trials

FD = FeatureDetectors(DETECTORS)
SPACE = ActionSpace.of(MOTORS)


def test_update_follows_algorithm_4_1():
    fd = FeatureDetectors(("a",))
    space = ActionSpace.of({"m": ["0", "1"]})
    L = QLearner(fd, space, QLearningConfig(alpha=0.5, gamma=0.9, epsilon=0.0), rng=np.random.default_rng(0))
    assert isinstance(L, Learner)
    s0, s1 = np.array([False]), np.array([True])
    L.q[L.state(s0)] = [1.0, 0.0]
    L.q[L.state(s1)] = [2.0, 4.0]
    a = L.act(s0)
    assert tuple(a) == (0,)                          # greedy
    L.learn(1.0, s1, terminated=False)
    assert L.values(s0)[0] == pytest.approx(0.5 * 1.0 + 0.5 * (1.0 + 0.9 * 4.0))
    L.act(s1)
    L.learn(10.0, s0, terminated=True)               # terminal: no bootstrap
    assert L.values(s1)[1] == pytest.approx(0.5 * 4.0 + 0.5 * 10.0)


def test_greedy_ties_are_broken_at_random():
    """A state seen for the first time (all Q equal) must not always repeat the first
    combination: the greedy choice among equal values is uniform."""
    L = QLearner(FD, SPACE, QLearningConfig(epsilon=0.0), rng=np.random.default_rng(2))
    obs = np.zeros(10, dtype=bool)
    L.q[L.state(obs), [2, 5]] = 1.0
    picks = np.array([SPACE.index_of(L.act(obs)) for _ in range(2000)])
    assert set(picks) == {2, 5}
    assert np.mean(picks == 2) == pytest.approx(0.5, abs=0.05)


def test_epsilon_greedy_explores_at_the_given_rate():
    L = QLearner(FD, SPACE, QLearningConfig(epsilon=0.3), rng=np.random.default_rng(1))
    obs = np.zeros(10, dtype=bool)
    L.q[L.state(obs), 4] = 1.0
    picks = [SPACE.index_of(L.act(obs)) for _ in range(5000)]
    greedy = np.mean(np.array(picks) == 4)
    assert greedy == pytest.approx(0.7 + 0.3 / 9, abs=0.03)


def test_same_seed_same_trajectory():
    runs = [run_trials(LandmarkNavigation(), QLearner(FD, SPACE, rng=np.random.default_rng(3)), 20, seed=4)
            for _ in range(2)]
    assert runs[0] == runs[1]


def test_qlearning_learns_the_landmark_task():
    """Q-learning learns, but slowly: its states include the four random detectors (112
    states x 9 combinations), the curse the partial rules avoid.  After 1000 trials the
    greedy policy takes about 8 steps (optimum 3)."""
    late, early, greedy = [], [], []
    for seed in range(3):
        L = QLearner(FD, SPACE, rng=np.random.default_rng(seed))
        env = LandmarkNavigation()
        steps = run_trials(env, L, 1000, seed=100 + seed)
        early.append(np.mean(steps[:10]))
        late.append(np.mean(steps[-20:]))
        L.config.epsilon = 0.0                       # then act greedily
        greedy.append(np.mean(run_trials(env, L, 10, seed=200 + seed)))
    assert np.mean(late) < np.mean(early) / 5
    assert np.mean(greedy) <= 10
