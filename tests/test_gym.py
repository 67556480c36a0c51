"""The learning tasks as Gymnasium environments (pcbl.experiments.gym, the ``gym`` extra)."""
from __future__ import annotations

import importlib
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env

from pcbl.experiments.gym import TaskEnv, gait_env, landmarks_env, register
from pcbl.learning import ActionSpace, FeatureDetectors, PartialRuleLearner
from sim2d.landmarks import DETECTORS, MOTORS, run_trials

W, STAY, E, N = 0, 1, 2, 0


def _check(env) -> None:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*render modes.*")   # no spec: no render
        check_env(env)


@pytest.mark.parametrize("make", [landmarks_env, lambda: gait_env(actions="compatible"),
                                  lambda: gait_env(actions="incompatible", irrelevant=2)],
                         ids=["landmarks", "gait-compatible", "gait-incompatible"])
def test_passes_the_gymnasium_checker(make):
    _check(make())


def test_spaces():
    env = landmarks_env()
    assert env.observation_space == gymnasium.spaces.MultiBinary(10)
    assert env.action_space == gymnasium.spaces.MultiDiscrete([3, 3])
    gait = gait_env(actions="safe", irrelevant=6)
    assert gait.observation_space.n == 18 and list(gait.action_space.nvec) == [18]
    assert list(gait_env(actions="compatible").action_space.nvec) == [2] * 6


def test_optimal_path_and_seeding():
    env = landmarks_env()
    obs, info = env.reset(seed=4)
    assert obs.dtype == np.int8 and info == {"area": "A2"} and obs[DETECTORS.index("water")] == 1
    out = [env.step(np.array(a)) for a in ((W, N), (E, N), (E, STAY))]
    assert [(r, term) for _, r, term, _, _ in out] == [(0.0, False), (0.0, False), (100.0, True)]
    again = landmarks_env()
    assert np.array_equal(again.reset(seed=4)[0], obs)
    assert np.array_equal(again.step(np.array((W, N)))[0], out[0][0])


def test_max_episode_steps_truncates_and_bad_actions_are_refused():
    env = landmarks_env(max_episode_steps=2)
    env.reset(seed=0)
    assert env.step([STAY, STAY])[3] is False
    assert env.step([STAY, STAY])[3] is True
    with pytest.raises(ValueError, match="not in MultiDiscrete"):
        env.step([3, 0])
    with pytest.raises(ValueError):
        TaskEnv(env.task, max_episode_steps=0)
    gait = gait_env(max_episode_steps=3, actions="compatible")
    gait.reset(seed=1)
    assert [gait.step(np.zeros(6, dtype=np.int64))[3] for _ in range(3)] == [False, False, True]


def test_a_learner_drives_the_gymnasium_env():
    env = landmarks_env()
    learner = PartialRuleLearner(FeatureDetectors(DETECTORS), ActionSpace.of(MOTORS),
                                 rng=np.random.default_rng(0))
    steps = run_trials(env, learner, 3, seed=1000)
    assert len(steps) == 3 and min(steps) >= 3


def test_register_and_make(gym_registry):
    ids = {"pcbl/LandmarkNavigation-v0", "pcbl/GaitLearning-v0"}
    assert not ids & set(gym_registry)
    register()
    register()                                   # idempotent
    assert ids <= set(gym_registry)
    env = gymnasium.make("pcbl/LandmarkNavigation-v0")
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    gait = gymnasium.make("pcbl/GaitLearning-v0", actions="compatible", max_episode_steps=2)
    gait.reset(seed=0)
    assert gait.step(gait.action_space.sample())[3] is False


def test_missing_gymnasium_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    monkeypatch.delitem(sys.modules, "pcbl.experiments.gym")
    with pytest.raises(ImportError, match=r"pip install 'pcbl\[gym\]'"):
        importlib.import_module("pcbl.experiments.gym")
