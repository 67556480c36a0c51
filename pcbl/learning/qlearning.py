"""Q-learning (Algorithm 4.1) with epsilon-greedy exploration, over the same features and
combinations of elementary actions as the partial rule learner.

The state is the whole observation (every combination of detector values is a state,
section 5.1.1) and the action is a whole combination (section 5.1.2), so the Q-table has
one row per observed state (rows are added when a state is first seen, initialised to
``q0``) and one column per valid combination.  One slice::

    a = learner.act(s)                      # Action Selection (epsilon-greedy)
    s', r, terminated, truncated = env.step(a)
    learner.learn(r, s', terminated, truncated)
    # Q(s, a) <- (1 - alpha) Q(s, a) + alpha (r + gamma max_a' Q(s', a'))   (0 if terminal)

Speed: states are looked up by the bytes of the observation in a dict, and the
exploration coin and random actions are drawn from the generator in blocks; with numba
(:mod:`pcbl.learning.kernels`) the greedy choice and the update are compiled loops
with the same arithmetic, and ``learn`` makes the next slice's choice in the same
call, for the observation it was given (``act`` then only checks that it is that one;
the next exploration draw is taken then rather than in ``act``, which does not change
the sequence of draws: one per ``act``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pcbl.learning import kernels
from pcbl.learning.actions import ActionSpace
from pcbl.learning.features import FeatureDetectors

_BLOCK = 4096


@dataclass
class QLearningConfig:
    """Parameters of Q-learning (Algorithm 4.1)."""

    alpha: float = 0.1
    """Learning rate α of the Widrow-Hoff update (Algorithm 4.1); the same 0.1 as the
    partial rule learner's MAM floor in section 6.3."""
    gamma: float = 0.9
    """Discount factor γ (Algorithm 4.1); 0.9 as in section 6.3."""
    epsilon: float = 0.1
    """Probability of a uniformly random combination instead of the greedy one ("with a
    fixed probability, execute one action at random", section 4.1)."""
    q0: float = 0.0
    """Initial Q value ("Initialize Q(s, a) arbitrarily (e.g., 0)", Algorithm 4.1)."""


class QLearner(kernels.UsesKernels):
    """Tabular Q-learning over (observation, combination) pairs."""

    def __init__(self, features: FeatureDetectors, space: ActionSpace,
                 config: QLearningConfig | None = None, *, rng: np.random.Generator):
        self.features, self.space = features, space
        self.config = config or QLearningConfig()
        self.rng = rng
        self.n_actions = space.n_combinations
        self.q = np.full((64, self.n_actions), self.config.q0)
        self.states: dict[bytes, int] = {}
        self._coins: list[float] = []            # a block of draws, as Python numbers (faster to index)
        self._picks: list[int] = []
        self._k = 0
        self._s: int | None = None
        self._a: int | None = None
        self._next: tuple[bytes, int, int, float, int] | None = None   # (observation, state, choice, draw)
        self.steps = 0
        self._bind_kernels(kernels.compiled() is not None)

    def state(self, observation: np.ndarray) -> int:
        """Row of ``observation`` in the Q-table (added on first sight)."""
        return self._row(_key(observation))

    def _row(self, key: bytes) -> int:
        row = self.states.get(key)
        if row is None:
            row = len(self.states)
            if row == len(self.q):
                self.q = np.concatenate([self.q, np.full_like(self.q, self.config.q0)])
            self.states[key] = row
        return row

    def undrawn(self) -> tuple[np.ndarray, np.ndarray]:
        """The exploration draws of the block not yet used by an ``act`` (a draw taken
        by ``learn`` for the next ``act`` counts as not used: a saved learner makes that
        choice again when loaded)."""
        k = self._k - (self._next is not None)
        return np.array(self._coins[k:], dtype=np.float64), np.array(self._picks[k:], dtype=np.int64)

    def _draw(self) -> tuple[float, int]:
        if self._k == len(self._coins):
            self._coins = self.rng.random(_BLOCK).tolist()
            self._picks = self.rng.integers(self.n_actions, size=_BLOCK).tolist()
            self._k = 0
        k = self._k
        self._k += 1
        return self._coins[k], self._picks[k]

    def act(self, observation: np.ndarray) -> np.ndarray:
        if self._next is not None:               # chosen by learn(), with this act's draw
            key, s, a, coin, pick = self._next
            self._next = None
            if _key(observation) == key:
                self._s, self._a = s, a
                return self.space.combinations[a]
            s = self.state(observation)
        else:
            s = self.state(observation)
            coin, pick = self._draw()
        eps = self.config.epsilon
        if coin < eps:
            a = int(pick)
        elif (compiled := self._kernels) is not None:
            a = compiled.q_greedy(self.q, s, (coin - eps) / (1.0 - eps))
        else:
            a = self._greedy(self.q[s], (coin - eps) / (1.0 - eps))
        self._s, self._a = s, a
        return self.space.combinations[a]

    @staticmethod
    def _greedy(row: np.ndarray, u: float) -> int:
        """The combination of largest Q, ties broken uniformly at random (Algorithm 4.1
        leaves ties open; taking the first would make a new state always repeat the
        first combination).  ``u`` is uniform on [0, 1): the exploration coin rescaled,
        so no extra draw is needed and saved learners replay exactly."""
        ties = np.flatnonzero(row == row.max())
        return int(ties[int(u * len(ties))])

    def learn(self, reward: float, next_observation: np.ndarray,
              terminated: bool, truncated: bool = False) -> None:
        if self._s is None:
            raise RuntimeError("learn() before act()")
        cfg = self.config
        compiled = self._kernels
        if compiled is not None:
            if terminated:
                compiled.q_update(self.q, self._s, self._a, -1, float(reward), cfg.alpha, cfg.gamma)
            else:
                key = _key(next_observation)
                s2 = self.states.get(key)
                if s2 is None:
                    s2 = self._row(key)
                k = self._k                       # self._draw(), inline: this is the hot path
                if k == len(self._coins):
                    self._draw()
                else:
                    self._k = k + 1
                coin, pick = self._coins[self._k - 1], self._picks[self._k - 1]
                a2 = compiled.q_update_and_choose(self.q, self._s, self._a, s2, float(reward), cfg.alpha,
                                                  cfg.gamma, coin, pick, cfg.epsilon)
                self._next = (key, s2, a2, coin, pick)
            self._s = None
            self.steps += 1
            return
        if terminated:
            target = reward
        else:
            s2 = self.state(next_observation)      # may grow the table: index after
            target = reward + cfg.gamma * self.q[s2].max()
        row = self.q[self._s]
        row[self._a] = (1.0 - cfg.alpha) * row[self._a] + cfg.alpha * target
        self._s = None
        self.steps += 1

    def values(self, observation: np.ndarray) -> np.ndarray:
        """Q(s, ·) for every valid combination (a copy)."""
        row = self.states.get(_key(observation))
        return np.full(self.n_actions, self.config.q0) if row is None else self.q[row].copy()


_BOOL = np.dtype(bool)


def _key(observation: np.ndarray) -> bytes:
    """The bytes of an observation as booleans: a state's key."""
    if type(observation) is np.ndarray and observation.dtype is _BOOL:
        return observation.tobytes()
    return np.asarray(observation, dtype=bool).tobytes()
