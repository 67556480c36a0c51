"""The simulated landmark-based navigation task (dissertation section 6.3, Figures 6.4-6.6).

A mouse walks from its den to the food through a forest with a lake.  Positions are
clustered in seven areas A1..A7 (Figure 6.5); each step the agent executes one
combination of two elementary actions, one per motor:

* ``we`` (West-East): ``W``, ``-`` (stay), ``E``;
* ``ns`` (North-South): ``N``, ``-`` (stay), ``S``;

and "does not stop until the nearest area of the terrain in the direction of the
movement is reached"; moving into the lake or out of the terrain leaves it where it
was.  The reward is 100 on reaching the goal (which ends the trial) and 0 otherwise.
There are ten binary landmark detectors: five relevant ones (rock, boat, flower, tree,
bush) that depend on the area, ``water`` which is always active, and four (bird, cow,
sun, cloud) that "become active at random" (section 6.3).

Reconstruction (the figures did not survive in the text; everything below is inferred
and is an assumption where the text is silent):

* Layout (Figure 6.5's labels read "A5 A6 A7 / A1 A2 A3 / A4", section 6.3): a 3x3 grid,
  north row A5 A6 A7, middle row A4 and the lake (two cells), south row A1 A2 A3::

        A5  A6  A7      <- goal (food, "top right corner", section 6.3) in A7
        A4  ~~  ~~      <- lake
        A1  A2  A3      <- den in A2

  This is the one grid placement consistent with Table 6.1 (section 6.3): from A2 the
  optimal (W,N) leads to A4, from A4 (E,N) to A6, from A6 (E,-) to the goal, "only three
  actions are required" (section 6.3), and (-,N) from A4 has value 81 (section 6.3), i.e.
  it leads to A5, two steps from the goal.  Diagonal moves go one cell diagonally.
* The den is in A2 (trial start, Table 6.1 t = 1); the goal is reaching A7.
* Visible landmarks per area (Figure 6.6 is lost).  Constraints from Table 6.1: A2 sees
  rock and not boat; A4 sees boat and tree but not rock, and the bush; A6 does not
  see the bush; areas are defined by distinct sets of visible relevant landmarks
  (section 6.3).  The bush in A4: at t = 3 w6 = (v(¬Bush), c(E,-)) has e_w = 0.0 at the
  top confidence β (section 6.3), relevance 0.99, so had A4 no bush, w6
  would win (E,-) there; at t = 2 w5 (e_w = 4.58, relevance at most 0.99/5.58) wins it
  (section 6.3).  The rest is our choice: A1 {rock, tree}, A2 {rock}, A3 {rock, flower},
  A4 {boat, tree, bush}, A5 {tree, bush}, A6 {boat, flower}, A7 {flower, bush}.
* Random detectors are on with probability 1/2 each, independently at every step,
  drawn from the environment's seeded generator.
* A trial that has not reached the goal after ``max_steps`` steps is truncated
  (the dissertation runs each trial "until the goal is reached", section 6.3).

Checked against section 6.3: ten detectors in the text's order, water
always on, four random; seven areas with distinct relevant landmarks; two motors of
three actions, nine combinations; blocked moves (lake, border) stay; reward 100 only
on reaching the goal, which ends the trial; every trial starts in the den; the
optimal path of Table 6.1 takes three steps and (-, N) from A4 is worth 81.  The
learner's parameters are :class:`~pcbl.learning.PartialRuleConfig`'s defaults.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sim2d import options
from sim2d.options import Range

DETECTORS = ("rock", "boat", "flower", "tree", "bush", "water", "bird", "cow", "sun", "cloud")
"""The ten landmark detectors in the order of section 6.3."""
RANDOM = ("bird", "cow", "sun", "cloud")
MOTORS = {"we": ("W", "-", "E"), "ns": ("N", "-", "S")}
"""Two motors of three elementary actions each: 9 combinations (section 6.3)."""

#: (column west->east, row south->north) of each area; the lake fills (1, 1) and
#: (2, 1), which are not areas.
CELLS = {"A1": (0, 0), "A2": (1, 0), "A3": (2, 0), "A4": (0, 1),
         "A5": (0, 2), "A6": (1, 2), "A7": (2, 2)}
VISIBLE = {
    "A1": {"rock", "tree"},
    "A2": {"rock"},
    "A3": {"rock", "flower"},
    "A4": {"boat", "tree", "bush"},     # bush: Table 6.1, t = 2 and 3 (see above)
    "A5": {"tree", "bush"},
    "A6": {"boat", "flower"},
    "A7": {"flower", "bush"},
}
DEN, GOAL = "A2", "A7"
GOAL_REWARD = 100.0
_AT = {cell: area for area, cell in CELLS.items()}
_DX = {0: -1, 1: 0, 2: 1}      # we: W, -, E
_DY = {0: 1, 1: 0, 2: -1}      # ns: N, -, S


def transition(area: str, action) -> str:
    """The area reached from ``area`` executing combination ``(we, ns)`` (value indices)."""
    x, y = CELLS[area]
    target = (x + _DX[int(action[0])], y + _DY[int(action[1])])
    return _AT.get(target, area)       # lake or outside the terrain: stay


def shortest_steps(start: str = DEN) -> int:
    """Length of the optimal path to the goal (3 from the den)."""
    frontier, seen, steps = {start}, {start}, 0
    while GOAL not in frontier:
        frontier = {transition(a, (w, n)) for a in frontier for w in range(3) for n in range(3)} - seen
        seen |= frontier
        steps += 1
    return steps


@dataclass
class LandmarkConfig:
    """Options of the landmark navigation task."""

    max_steps: int = 1000
    """Truncate a trial after this many steps (not in the dissertation: a safety net)."""
    random_probability: float = 0.5
    """Probability that each random detector (bird, cow, sun, cloud) is on at a step."""

    RANGES: ClassVar[dict[str, Range]] = {"max_steps": Range(int, 1, 1_000_000),
                                          "random_probability": Range(float, 0.0, 1.0)}
    """The valid values of each option (:mod:`sim2d.options`)."""


class LandmarkNavigation:
    """Gymnasium-style environment: ``reset(seed=...) -> (obs, info)``,
    ``step(action) -> (obs, reward, terminated, truncated, info)``.

    Observations are boolean vectors over :data:`DETECTORS` (MultiBinary(10)); actions
    are ``(we, ns)`` value indices (MultiDiscrete([3, 3])).
    """

    detectors = DETECTORS
    motors = MOTORS
    observation_shape = (len(DETECTORS),)
    action_nvec = (3, 3)

    def __init__(self, config: LandmarkConfig | None = None):
        self.config = config or LandmarkConfig()
        options.check(self.config, "landmark task option")
        self.rng = np.random.default_rng(0)
        self.area = DEN
        self.t = 0
        self._idx = {n: k for k, n in enumerate(DETECTORS)}

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.area = (options or {}).get("area", DEN)
        self.t = 0
        return self._observe(), {"area": self.area}

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if len(action) != 2 or not all(0 <= int(a) < 3 for a in action):
            raise ValueError(f"action must be (we, ns) with values in 0..2, got {action!r}")
        self.area = transition(self.area, action)
        self.t += 1
        terminated = self.area == GOAL
        reward = GOAL_REWARD if terminated else 0.0
        truncated = not terminated and self.t >= self.config.max_steps
        return self._observe(), reward, terminated, truncated, {"area": self.area}

    def _observe(self) -> np.ndarray:
        obs = np.zeros(len(DETECTORS), dtype=bool)
        for name in VISIBLE[self.area]:
            obs[self._idx[name]] = True
        obs[self._idx["water"]] = True
        rnd = self.rng.random(len(RANDOM)) < self.config.random_probability
        for name, on in zip(RANDOM, rnd):
            obs[self._idx[name]] = on
        return obs


def run_trials(env: LandmarkNavigation, learner, trials: int, *, seed: int,
               on_step: Callable[[int, dict[str, Any], np.ndarray, float], None] | None = None) -> list[int]:
    """Run ``trials`` learning trials from the den; return the steps each one took.

    ``on_step(trial, info, action, reward)``, if given, sees every step after the
    environment moved and before the learner learns from it (``info`` is the state the
    action was chosen in), so the learner still holds the evaluation that chose it."""
    steps = []
    env.reset(seed=seed)
    for trial in range(trials):
        obs, info = env.reset()
        n = 0
        while True:
            a = learner.act(obs)
            obs, r, term, trunc, after = env.step(a)
            if on_step is not None:
                on_step(trial, info, a, r)
            learner.learn(r, obs, term, trunc)
            info = after
            n += 1
            if term or trunc:
                break
        steps.append(n)
    return steps
