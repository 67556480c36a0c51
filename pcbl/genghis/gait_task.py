"""The gait-learning task on the simulated Genghis II (dissertation section 6.4).

Only the gait generation layer is learned: at every time slice the learner decides
which legs step (leave the ground and move to the AEP) and which stay on, or descend
to, the ground.  The environment is the :mod:`sim2d.genghis` simulator under the
lower-layer reflexes of the controller (see "Lower layers" below), as a
Gymnasium-style environment like :mod:`sim2d.landmarks`:
``reset(seed=...) -> (obs, info)``, ``step(action) -> (obs, reward, terminated,
truncated, info)``.  The task never terminates: a fall is followed by the recovery of
the simulator (the robot is set down again) and the run goes on.

This module is the one place that defines the task in Python (the experiments of
:mod:`pcbl.experiments.gait_learning`, the Gymnasium wrapper :mod:`pcbl.experiments.gym`;
``controllers/genghis/learned_gait.pcbl`` writes the same detectors and actions in
PCBL):

* :data:`FEATURES` -- the 12 feature detectors ``In_the_air(x)`` and ``Advanced(x)``
  (section 6.4.1), plus ``Random(k)`` irrelevant detectors (:func:`feature_names`);
* :data:`ACTION_SETS` and :func:`action_space` -- the three action sets: 64
  incompatible actions (``"incompatible"``, section 6.4.2), 12 elementary actions
  ``Step(x)`` / ``Descend(x)``, one motor per leg (``"compatible"``, 6.4.3), the 18
  actions of the first set that never lift two neighbouring legs together
  (``"safe"``, 6.4.4); :func:`stepping_legs` decodes a combination;
* :func:`safety_rules` -- the hand-made rules of section 6.4.4 (a lifted leg makes
  any action lifting one of its neighbours worth -50, with full confidence);
* :class:`TokenGait` -- the hand-coded references: the token-based gait of section
  3.6.1 with or without the CCN adjustment.

Detectors:

* ``In_the_air(x)``: leg x does not touch the ground;
* ``Advanced(x)``: leg x is further forward (its foot advance relative to its hip is
  larger) than its neighbour clockwise on the circuit 1 2 4 6 5 3.  The text says
  "closer to the reference position than its neighbouring leg" and that these
  detectors give "information equivalent to the tokens": the shared token goes to the
  leg more behind, so ``Advanced(x)`` is true exactly when the neighbour would hold
  the token, i.e. relation ``<`` of the gait state (:mod:`pcbl.genghis.gait`);
* ``Random(k)``: on with probability ``random_probability`` at every slice (the
  "feature detectors that become active randomly" of Figure 6.12).

Reward: -50 when the robot falls in the slice, else the distance the body advanced
(odometry along its heading).

Reward timing (option ``reward_timing``).  The text pays a tripod step "0 (when one
group of three legs are lifted and advanced) followed by 50 (when the legs in contact
with the ground move backward as a reaction to the advance of legs moved in the
previous time slice)" (section 6.4.1): the x balance answers a step one slice late, so
the advance a step causes is paid to the action of the next slice (``"next"``, the
default).  With ``"same"`` the x balance answers the step in the slice of the step --
the grounded legs move back while the stepping legs swing, balancing the six feet with
the stepping ones at their AEP -- so the advance is paid with the command that caused
it: the tripod earns 50, then 0.  Everything else (falls, descent, detectors) is the
same under both.

Falls.  The learning simulator "is able to detect when the robot is in an unstable
position" (section 6.4.1), and the text takes rule 3.1 as "a necessary and sufficient
condition for stability" for a six-legged robot with its lower layers active (section 3.6.1): two neighbouring legs stepping together make the robot fall "independent of
any sensor value" (section 5.3.5), a leg lifted next to one in the air is worth -50 "with
confidence 1" (the hand-made rules of section 6.4.4), and rules of order 2 and 3
predict those falls as highly relevant (section 6.4.3).  So with ``falls="rule"``
(the default) a slice that leaves two neighbours in the air -- a leg stepping next to
one in the air (still descending) or to another stepping leg -- is a fall at once:
reward -50, then the terrain layer's leg descent sets the lifted legs down before the
next action ("After a fall down we wait for the behaviors of the terrain adaptation
layer to recover the stability of the robot", section 6.4.1).  The simulator's own
test (the centre of gravity over the support polygon, ``falls="physics"``) holds 11 %
of the lifts of two neighbours from random postures and topples 8 % one slice late,
so the -50 went to the next action and gaits could use the lifts that stand.

Lower layers.  "Only this layer is replaced by a learning system, and the rest of
layers are implemented without modifications" (section 6.4).  The PCBL controller of
``controllers/genghis`` cannot be driven as it is: one message hop costs a slice, so
a step decided in slice t lifts in t+1 and descends from t+2, and its x balance
executes 16-unit gestures, so a tripod takes 7 slices and its advance is spread over
several of them (about 8 units per slice), whereas the dissertation's learning
simulation takes two slices per tripod -- "a reward of 0 (when one group of three
legs are lifted and advanced) followed by a reward of 50 (when the legs in contact
with the ground move backward as a reaction to the advance of legs moved in the
previous time slice)", optimum 25.  The three reflexes the learner relies on are
therefore written here in Python, with the controller's constants (``body.pcbl``):

* Step (terrain layer): a stepping leg lifts ``step_height`` above where its foot is
  and swings to the AEP (25, scaled per side by the heading command) in one slice;
  only legs on the ground step (option ``restep``);
* Leg descent (terrain layer, ground accommodation): a leg in the air that does not
  step descends to the ground expected from the grounded feet; the simulator runs
  with ``descent_speed`` 50, so a foot lands in the slice after its step (the
  dissertation's profile; the simulator's default of 8 would take 5 slices);
* the x balance (posture layer, section 3.4.1 "adapted for the case of Genghis"):
  the legs on the ground move backward so that the mean advance of all six feet
  returns to the reference (0) in one slice, the shift shared equally by the grounded
  legs and cut where one of them would leave the workspace (|x| <= 45, like
  GestureExecution); the body moves by the simulator's rigid fit on the feet.  Three
  grounded legs compensating the 150 units a tripod advanced move the body 50; four
  compensating two steps move it 25 (the effect described with Figure 6.16).  With
  a heading command (left, right) the yaw gesture of HeadingBalance (4 units per
  slice for opposite strokes) is added, opposite on the two sides.

With these reflexes a lift that keeps rule 3.1 (no two neighbouring legs in the air)
never falls in the simulator either, and the tripod gait earns 0, 50, 0, 50, ...: 25
per slice.

Free gait (section 6.4.4): with ``heading_every`` > 0 a new heading command (left,
right) -- stroke fractions drawn uniformly in [``heading_min``, 1] per side -- is
issued every that many slices; the AEP of a side is 25 times its stroke.  The text
says only that headings change at random every 10 slices; forward strokes only are
our choice (the detectors' "advanced" is forward).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pcbl.core.limits import MAX_IRRELEVANT_DETECTORS, MAX_SLICES
from pcbl.core.values import Vec
from pcbl.genghis import gait as gaits
from pcbl.learning import (
    ActionSpace,
    FeatureDetectors,
    Motor,
    PartialCommand,
    PartialRule,
    PartialView,
)
from pcbl.learning.actions import ElementaryAction
from pcbl.learning.features import Literal
from sim2d import genghis, options
from sim2d.legs import CIRCUIT, LEFT, LEGS, neighbours
from sim2d.options import Range
from sim2d.robot import signal_key
from sim2d.terrain import TERRAINS

IN_THE_AIR = tuple(f"In_the_air({leg})" for leg in LEGS)
ADVANCED = tuple(f"Advanced({leg})" for leg in LEGS)
FEATURES = IN_THE_AIR + ADVANCED
"""The 12 feature detectors of section 6.4.1, in this order (4096 situations)."""
NEXT = {a: b for a, b in zip(CIRCUIT, CIRCUIT[1:] + CIRCUIT[:1])}
"""The neighbour clockwise of each leg on the circuit 1 2 4 6 5 3 (Figure 3.4)."""

ACTION_SETS = ("incompatible", "compatible", "safe")
"""The three action sets of sections 6.4.2, 6.4.3 and 6.4.4."""
REWARD_TIMINGS = ("next", "same")
"""When a step's advance is paid: the slice after the step (the text) or the step's own."""
FALL_REWARD = -50.0
OPTIMUM = 25.0
"""The tripod gait's average reward (section 6.4.1)."""

AEP = 25.0                     # body.pcbl: the intended AEP relative to the reference
X_LIMIT = 45.0                 # body.pcbl: workspace restriction
Z_TOP = -5.0                   # body.pcbl
Z_REF = -80.0                  # body.pcbl: a foot on the ground at the reference posture
STEP_HEIGHT = 40.0             # terrain.pcbl: Step lifts this far above the foot
TURN = 4.0                     # heading.pcbl: yaw gesture per slice for opposite strokes
RECOVERY_SLICES = 10           # most slices of leg descent after a fall (flat ground: 1)
SIMULATOR = {"descent_speed": 50.0}
"""Genghis options giving the dissertation's two-slice step (see the module docstring)."""


def feature_names(irrelevant: int = 0) -> tuple[str, ...]:
    """The 12 detectors followed by ``irrelevant`` random ones ``Random(1..k)``."""
    return FEATURES + tuple(f"Random({k})" for k in range(1, irrelevant + 1))


def lift_sets(actions: str) -> tuple[frozenset[int], ...]:
    """The sets of legs each action of an incompatible action set steps: all 64 subsets
    (``incompatible``, by bit mask: bit i-1 is leg i), or the 18 that hold no two
    neighbours (``safe``)."""
    subsets = tuple(frozenset(leg for leg in LEGS if mask >> (leg - 1) & 1) for mask in range(64))
    if actions == "incompatible":
        return subsets
    if actions == "safe":
        return tuple(s for s in subsets if gaits.rule_3_1_holds(s))
    raise ValueError(f"{actions!r} has no lift sets; use incompatible or safe")


def lift_name(legs: frozenset[int]) -> str:
    """``Step(1,4,5)``; ``Step()`` steps no leg."""
    return "Step(" + ",".join(str(leg) for leg in sorted(legs)) + ")"


def lifted_by(name: str) -> frozenset[int]:
    """The legs of a :func:`lift_name`: ``Step(1,4,5)`` -> {1, 4, 5}."""
    return frozenset(int(t) for t in name[5:-1].split(",") if t)


def action_space(actions: str) -> ActionSpace:
    """The action set ``actions`` (one of :data:`ACTION_SETS`) as an ActionSpace.

    ``incompatible`` / ``safe``: one motor ``gait`` whose values are the lift sets
    (``Step(1,4,5)``): actions of one motor are mutually incompatible.  ``compatible``:
    one motor ``leg(x)`` per leg with values ``Descend(x)`` and ``Step(x)``."""
    if actions == "compatible":
        return ActionSpace(tuple(Motor(f"leg({leg})", (f"Descend({leg})", f"Step({leg})")) for leg in LEGS))
    return ActionSpace((Motor("gait", tuple(lift_name(s) for s in lift_sets(actions))),))


def stepping_legs(actions: str, space: ActionSpace, combination) -> frozenset[int]:
    """The legs a combination of ``space`` (built by :func:`action_space`) steps."""
    if actions == "compatible":
        return frozenset(leg for leg, v in zip(LEGS, combination) if int(v) == 1)
    return lifted_by(space.motors[0].values[int(combination[0])])


def safety_rules(features: FeatureDetectors, space: ActionSpace, eta: int) -> list[PartialRule]:
    """Section 6.4.4: "if leg i is lifted then execution of action a results in reward
    -50 with confidence 1", for every action a that lifts a neighbour of i.

    Confidence 1 is the top of the confidence function: i_w = eta (c_w = beta), e_w = 0.
    For an incompatible action set (``safe`` or ``incompatible``)."""
    if space.n_motors != 1:
        raise ValueError("safety rules are written for an incompatible action set (one motor)")
    rules = []
    for leg in LEGS:
        air = Literal(features.index(f"In_the_air({leg})"), True)
        for value, name in enumerate(space.motors[0].values):
            if lifted_by(name) & set(neighbours(leg)):
                rules.append(PartialRule(PartialView(frozenset([air])),
                                         PartialCommand(frozenset([ElementaryAction(0, value)])),
                                         q=FALL_REWARD, e=0.0, i=eta))
    return rules


@dataclass
class GaitLearningConfig:
    """Options of the gait-learning task."""

    actions: str = "incompatible"
    """Action set: incompatible (64), compatible (12 elementary), safe (18)."""
    irrelevant: int = 0
    """Number of irrelevant detectors Random(k) after the 12 (Figure 6.12: 6)."""
    random_probability: float = 0.5
    """Probability that an irrelevant detector is on at a slice."""
    heading_every: int = 0
    """Slices between random heading commands (section 6.4.4: 10); 0 walks straight."""
    heading_min: float = 0.5
    """Smallest stroke fraction of a side in a random heading command."""
    terrain: str = "flat"
    """Ground of the simulator (the dissertation's experiments: flat)."""
    falls: str = "rule"
    """rule: two neighbouring legs in the air is a fall at once (rule 3.1, see the module
    docstring); physics: only the simulator's centre-of-gravity test."""
    restep: bool = False
    """False: only legs on the ground step -- a step "leaves the ground and moves to an
    advanced position" (section 6.4.1), and the gait layer triggers only grounded legs
    -- so a step command to a leg in the air is ignored and the leg goes on descending.
    True: it lifts the leg again (what the Step behavior does for Retract and foothold
    search), so a learner can keep legs hovering."""
    reward_timing: str = "next"
    """next: the x balance answers a step in the next slice, so the tripod earns 0 then 50
    (section 6.4.1, the text); same: in the slice of the step, so the advance is paid
    with the command that caused it (50 then 0; see the module docstring)."""

    RANGES: ClassVar[dict[str, Range]] = {
        "actions": Range(str, choices=tuple(ACTION_SETS)),
        "irrelevant": Range(int, 0, MAX_IRRELEVANT_DETECTORS),
        "random_probability": Range(float, 0.0, 1.0), "heading_every": Range(int, 0, MAX_SLICES),
        "heading_min": Range(float, 0.0, 1.0), "terrain": Range(str, choices=TERRAINS),
        "falls": Range(str, choices=("rule", "physics")),
        "reward_timing": Range(str, choices=REWARD_TIMINGS)}
    """The valid values of each option (:mod:`sim2d.options`)."""


class GaitLearning:
    """The gait-learning environment (see the module docstring).

    Observations are boolean vectors over :func:`feature_names` (MultiBinary);
    actions are combinations of :func:`action_space` (MultiDiscrete).
    """

    def __init__(self, config: GaitLearningConfig | None = None):
        self.config = config = config or GaitLearningConfig()
        options.check(config, "gait task option")
        self.detectors = feature_names(config.irrelevant)
        self.space = action_space(config.actions)
        self.observation_shape = (len(self.detectors),)
        self.action_nvec = tuple(len(m.values) for m in self.space.motors)
        self._legs = [stepping_legs(config.actions, self.space, c) for c in self.space.combinations]
        self.robot = genghis.create(terrain=config.terrain, **SIMULATOR)
        self._keys = {f: [signal_key("leg", leg, f) for leg in LEGS] for f in ("x", "z", "contact")}
        self._targets = [signal_key("leg", leg, "target") for leg in LEGS]
        self.reset(seed=0)

    # -- Gymnasium-style interface ----------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """A random initial posture: all feet on the ground at random advance positions
        (section 6.4.1).  ``seed`` fixes the posture, the irrelevant detectors and the
        headings; without one the next posture is drawn from the task's generator."""
        if seed is not None:
            sim_seed, own = np.random.SeedSequence(seed).spawn(2)
            self._sim_seed = int(sim_seed.generate_state(1)[0])
            self.rng = np.random.default_rng(own)
        else:
            self._sim_seed = int(self.rng.integers(2 ** 32))
        self.sensors = self.robot.reset(self._sim_seed)
        self.t = 0
        self.falls = 0
        self.fallen = False
        self.heading = (1.0, 1.0)
        self.heading_changed = False
        self._next_heading()
        return self._observe(), self._info()

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One slice with the combination ``action`` (value indices, one per motor)."""
        return self.step_legs(self._legs[self.space.index_of(action)])

    def step_legs(self, legs: frozenset[int]) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One slice in which ``legs`` step (the hand-coded gaits call this directly)."""
        down = [bool(self.sensors[k]) for k in self._keys["contact"]]
        if not self.config.restep:
            legs = frozenset(leg for leg, d in zip(LEGS, down) if leg in legs and d)
        raised = legs | {leg for leg, d in zip(LEGS, down) if not d}
        before = self.robot.odometry
        self.sensors = self.robot.step(self._commands(legs))
        self.t += 1
        fallen = bool(self.sensors["fallen"])
        # rule 3.1 as the test of stability (section 3.6.1; "Falls" in the module docstring)
        if not fallen and self.config.falls == "rule" and not gaits.rule_3_1_holds(raised):
            fallen = True
            self._recover()
        self.fallen = fallen
        self.falls += fallen
        reward = FALL_REWARD if fallen else self.robot.odometry - before
        self._next_heading()
        return self._observe(), reward, False, False, self._info()

    def _recover(self) -> None:
        """After a fall by rule 3.1: the legs in the air descend (no step, no balance)
        until every foot is down or the simulator sets the robot down itself."""
        for _ in range(RECOVERY_SLICES):
            down = [self.sensors[k] for k in self._keys["contact"]]
            if all(down) or self.sensors["fallen"]:
                return
            self.sensors = self.robot.step(self._descend())

    def _descend(self) -> dict[str, Vec]:
        """Leg descent alone: feet in the air to the ground expected from the grounded
        ones, grounded feet held where they are."""
        xs, zs, down = self._feet()
        ground = _expected_ground(zs, down)
        return {target: Vec(xs[i], zs[i] if down[i] else ground) for i, target in enumerate(self._targets)}

    def _next_heading(self) -> None:
        """Every ``heading_every`` slices (from slice 0) a random heading command for
        the slices that follow (``info["heading_changed"]`` says so)."""
        every = self.config.heading_every
        self.heading_changed = bool(every) and self.t % every == 0
        if self.heading_changed:
            lo = self.config.heading_min
            self.heading = (float(self.rng.uniform(lo, 1.0)), float(self.rng.uniform(lo, 1.0)))

    # -- the lower-layer reflexes ---------------------------------------------------------
    def _feet(self) -> tuple[list[float], list[float], list[bool]]:
        """Advance, height and contact of each foot, in the order of LEGS."""
        s = self.sensors
        return ([s[k] for k in self._keys["x"]], [s[k] for k in self._keys["z"]],
                [s[k] for k in self._keys["contact"]])

    def _commands(self, legs: frozenset[int]) -> dict[str, Vec]:
        xs, zs, down = self._feet()
        left, right = self.heading
        aep = [AEP * (left if leg in LEFT else right) for leg in LEGS]
        commands = {}
        support = [i for i in range(6) if down[i] and LEGS[i] not in legs]
        dx = dy = 0.0
        ground = _expected_ground(zs, down)
        if support:
            lo = min(xs[i] for i in support)
            hi = max(xs[i] for i in support)
            if self.config.reward_timing == "same":      # the stepping feet counted at their AEP
                xs_balanced = [aep[i] if leg in legs else xs[i] for i, leg in enumerate(LEGS)]
            else:
                xs_balanced = xs
            wanted = -sum(xs_balanced) / len(support)      # mean of all six back to 0
            dx = min(max(wanted, min(0.0, -X_LIMIT - lo)), max(0.0, X_LIMIT - hi))
            dy = -TURN * (left - right) / 2.0
        for i, leg in enumerate(LEGS):
            if leg in legs:                               # Step: lift and swing to the AEP
                target = (aep[i], min(zs[i] + STEP_HEIGHT, Z_TOP))
            elif not down[i]:                             # leg descent: to the expected ground
                target = (xs[i], ground)
            else:                                         # x balance (and heading yaw)
                yaw = dy if leg in LEFT else -dy
                target = (min(max(xs[i] + dx + yaw, -X_LIMIT), X_LIMIT), zs[i])
            commands[self._targets[i]] = Vec(*target)
        return commands

    def _observe(self) -> np.ndarray:
        s = self.sensors
        x = {leg: s[k] for leg, k in zip(LEGS, self._keys["x"])}
        obs = np.zeros(len(self.detectors), dtype=bool)
        for i, leg in enumerate(LEGS):
            obs[i] = not s[self._keys["contact"][i]]
            obs[6 + i] = x[leg] > x[NEXT[leg]]
        k = self.config.irrelevant
        if k:
            obs[12:] = self.rng.random(k) < self.config.random_probability
        return obs

    def _info(self) -> dict[str, Any]:
        s = self.sensors
        return {"x": {leg: s[k] for leg, k in zip(LEGS, self._keys["x"])},
                "down": {leg: bool(s[k]) for leg, k in zip(LEGS, self._keys["contact"])},
                "fallen": self.fallen, "heading": self.heading,
                "heading_changed": self.heading_changed, "distance": self.robot.odometry}


def _expected_ground(zs: list[float], down: list[bool]) -> float:
    """Leg descent's target: the mean height of the grounded feet (Z_REF when none is)."""
    grounded = [z for z, d in zip(zs, down) if d]
    return sum(grounded) / len(grounded) if grounded else Z_REF


class TokenGait:
    """The hand-coded gait of section 3.6.1 as a policy over :class:`GaitLearning`.

    Rules 3.1 and 3.2 by token passing: a leg steps when it holds both tokens it
    shares with its neighbours and both neighbours are on the ground.  Initial tokens
    go to the leg more behind (legs in the air hold both; ties to legs 1, 4, 5); with
    ``adjust`` the CCN adjustment brings the CCN to 3.  A new heading command gives a
    new assignment (the heading layer's ``reassign``), comparing the feet by advance
    times their side's stroke, as TokenAssignment does (gait.pcbl)."""

    def __init__(self, adjust: bool = True):
        self.adjust = adjust
        self.state: str | None = None

    def legs(self, info: dict[str, Any]) -> frozenset[int]:
        """The legs to step in the slice starting with ``info`` (from reset or step)."""
        down, x = info["down"], info["x"]
        left, right = info["heading"]
        if self.state is None or info["heading_changed"]:
            advance = {leg: x[leg] * (left if leg in LEFT else right) if down[leg] else -1e9
                       for leg in LEGS}
            self.state = gaits.initial_state(advance, adjust=self.adjust)
        ready = frozenset(leg for leg in gaits.protractable_legs(self.state)
                          if down[leg] and all(down[n] for n in neighbours(leg)))
        if ready:
            self.state = gaits.protract(self.state, ready)
        return ready


__all__ = ["ACTION_SETS", "ADVANCED", "FALL_REWARD", "FEATURES", "IN_THE_AIR", "NEXT", "OPTIMUM", "REWARD_TIMINGS",
           "GaitLearning", "GaitLearningConfig", "TokenGait", "action_space", "feature_names", "lift_name",
           "lift_sets", "lifted_by", "safety_rules", "stepping_legs"]
