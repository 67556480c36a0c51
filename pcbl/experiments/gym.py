"""The learning tasks as Gymnasium environments (the optional ``gym`` extra).

The landmark navigation task (:mod:`sim2d.landmarks`, section 6.3) and the gait-learning
task (:mod:`pcbl.genghis.gait_task`, section 6.4) already follow Gymnasium's calling
convention; :class:`TaskEnv` makes any such task a real ``gymnasium.Env``:

* observations: ``MultiBinary(n)`` over the task's feature detectors (int8 0/1);
* actions: ``MultiDiscrete(nvec)``, one value index per motor (the combinations of
  :class:`~pcbl.learning.actions.ActionSpace`);
* ``reset(seed=...)`` seeds both Gymnasium's ``np_random`` and the task;
* ``max_episode_steps`` truncates an episode (the gait task never terminates).

::

    from pcbl.experiments.gym import landmarks_env
    env = landmarks_env()
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

:func:`register` adds ``pcbl/LandmarkNavigation-v0`` and ``pcbl/GaitLearning-v0`` to
Gymnasium's registry for ``gymnasium.make``.  gymnasium is imported only here.
"""
from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError:  # pragma: no cover - depends on the environment
    raise ImportError("pcbl.experiments.gym needs gymnasium: pip install 'pcbl[gym]'") from None


class TaskEnv(gymnasium.Env):
    """A task with ``detectors``, ``action_nvec``, ``reset(seed=, options=)`` and
    ``step(action)`` (the convention of :mod:`sim2d.landmarks`) as a ``gymnasium.Env``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, task, max_episode_steps: int | None = None):
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be at least 1, got {max_episode_steps}")
        self.task = task
        self.max_episode_steps = max_episode_steps
        self.detectors = tuple(task.detectors)
        self.observation_space = spaces.MultiBinary(len(self.detectors))
        self.action_space = spaces.MultiDiscrete(np.array(task.action_nvec, dtype=np.int64))
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self.task.reset(seed=seed, options=options)
        self._t = 0
        return self._obs(obs), info

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(np.asarray(action, dtype=np.int64)):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        obs, reward, terminated, truncated, info = self.task.step(tuple(int(a) for a in action))
        self._t += 1
        if self.max_episode_steps is not None and self._t >= self.max_episode_steps:
            truncated = truncated or not terminated
        return self._obs(obs), float(reward), bool(terminated), bool(truncated), info

    @staticmethod
    def _obs(obs) -> np.ndarray:
        return np.asarray(obs, dtype=np.int8)


def landmarks_env(max_episode_steps: int | None = None, **config) -> TaskEnv:
    """The landmark navigation task; ``config``: :class:`sim2d.landmarks.LandmarkConfig`
    fields (``max_steps`` truncates a trial: 1000 by default)."""
    from sim2d.landmarks import LandmarkConfig, LandmarkNavigation

    return TaskEnv(LandmarkNavigation(LandmarkConfig(**config)), max_episode_steps)


def gait_env(max_episode_steps: int | None = 1000, **config) -> TaskEnv:
    """The gait-learning task on the simulated Genghis II; ``config``:
    :class:`pcbl.genghis.gait_task.GaitLearningConfig` fields (``actions``, ``irrelevant``,
    ...).  The task never ends, so episodes are truncated after ``max_episode_steps``."""
    from pcbl.genghis.gait_task import GaitLearning, GaitLearningConfig

    return TaskEnv(GaitLearning(GaitLearningConfig(**config)), max_episode_steps)


def register() -> None:
    """Register ``pcbl/LandmarkNavigation-v0`` and ``pcbl/GaitLearning-v0`` (idempotent)."""
    for env_id, factory in (("pcbl/LandmarkNavigation-v0", landmarks_env), ("pcbl/GaitLearning-v0", gait_env)):
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=factory)


__all__ = ["TaskEnv", "gait_env", "landmarks_env", "register"]
