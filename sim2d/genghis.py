"""Genghis II, a six-legged robot with 2-DOF legs, walking on a ground profile.

This is the dissertation's "simple 2D simulation of the Genghis robot" (section
3.7.2, Figure 3.27) made physically explicit.  The body is rigid: a pose in the
horizontal plane (x, y, heading) plus the height of its underside and its pitch and
roll.  Six legs (numbered as in Figure 3.4, see :mod:`sim2d.legs`) each move a foot
along the body's axis (``x``) and up and down (``z``) toward a target, under speed
limits.  The body moves only through what touches the ground:

* Vertically, each leg is a stiff spring (``compliance``: how far one leg would
  give under the whole weight).  The body settles where the springs of the feet
  pressed into the ground carry its weight and balance its moments
  (:func:`sim2d.stability.equilibrium`); that fixes body height, pitch and roll,
  which feet touch (``contact``) and the share of the weight on each (``load``).
  A leg raised more than ``settle`` above the ground leaves it (a step); the body
  settles onto the feet less than that above the ground (pressed in, raised a
  little, or in the air just above it), sinking and tilting.  Tilting by more than
  ``tip_limit`` in one slice onto feet (or the underside) that did not carry before
  is tipping over, a fall, and so is no support at all; the weight shifting among
  feet that all stay down tilts the body too, as their springs give, but is no
  fall.  So lifting the three legs of one side at once is a fall; lowering that
  side slowly rolls the body.  The underside's corners are springs too when they
  reach the ground: the body can rest on its belly (``belly``).
* Horizontally, grounded feet do not slip: after the legs move, the body takes the
  rigid planar motion (translation and rotation) that best keeps the grounded feet
  where they are in the world (a least-squares, Kabsch fit).  Moving the grounded
  legs backward therefore moves the body forward; different strokes on the two
  sides turn it.  What the fit cannot absorb (the 2-DOF legs cannot move sideways)
  is the feet's slip, summed in ``summary()["slip"]``; a foot never slips across
  an edge of the ground.

A slice runs: commands -> targets; grounded legs move (stance speed); the spring
equilibrium over them says which lift off; the body moves with the legs still down
(its front or rear edge stops at a step face it runs into, ``belly``, and the feet
slip instead); the legs in the air move up, then forward or back (a swinging foot
that meets a step edge or an obstacle stops there and reports ``collision``; one
the body carries into an obstacle gives way back to the end of its workspace and
then holds the body back; each foot moves from where it really is, so one held
back at a step face stays on its side of it), then down; the spring equilibrium
over all feet gives the new contacts, loads, height, pitch and roll.  A fall sets
``fallen`` for that slice and counts in ``summary()["falls"]``; the robot recovers
at once: the body is set level at its nominal ``height`` over the ground under the
feet that can reach it (not a hole's), every leg that can reach is put on the
ground at its current x (where those cannot hold it, the body rests on its
underside), and the targets are reset to that posture (a controller sees
``fallen`` and commands afresh).

Units are about a millimetre (Genghis II: body 400 x 150, legs about 100 long,
clearance 80).  Timing profile (defaults): a raised leg lifts and advances a full
stroke in one slice (``lift_speed`` and ``swing_speed`` 100 per slice); it descends
at ``descent_speed`` 8 per slice, so from the default step lift of 40 (z = -40) it
needs 5 slices to reach flat ground; grounded legs stroke at ``stance_speed`` 100
per slice, so the balanced posture is reached in one slice.  A tripod gait stepping
from x = -25 to +25 therefore moves the body 50 per tripod, about 8 per slice.
As on the real robot (section 3.5.2), a leg descent that stops one step after
contact presses the body up a little each time; a controller needs a height
balance on rough ground (or the ``touchdown_stop`` servo reflex).
"""
from __future__ import annotations

import gc
import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from sim2d import terrain as terrains
from sim2d.legs import LEGS, TRIPODS, approach, clamp, hip_layout, parse_target, travel
from sim2d.options import SEED, OptionError, Range, parse
from sim2d.robot import signal_key
from sim2d.specs import GENGHIS as SPEC
from sim2d.stability import NO_SUPPORT_MARGIN, equilibrium, stability_margin

_TARGET_KEYS = [signal_key("leg", i, "target") for i in LEGS]
_SENSOR_KEYS = [signal_key("leg", i, f) for i in LEGS
                for f in ("x", "z", "contact", "load", "collision")]
_SENSOR_KEYS += ["pitch", "roll", "whisker[1]", "whisker[2]", "odometry", "heading",
                 "belly", "fallen", "stability_margin"]
_BACKOFF = 0.5
"""How far short of an obstacle a colliding foot stops (units)."""
_POSTURE_DRAWS = 100
"""Most draws of a random initial posture until every foot stands on the ground
(:meth:`Genghis.reset`)."""
_REACH = 10_000.0
"""Bound of the sizes, speeds and positions among the options (units): 25 body
lengths, far past any meaningful robot, and no overflow in the geometry."""


@dataclass
class GenghisOptions:
    """Parameters of the Genghis simulator (``--option key=value``)."""

    terrain: str = "flat"
    """Ground: flat, abrupt, step, hole or obstacle (see :mod:`sim2d.terrain`)."""
    seed: int = 0
    """Seed used when :meth:`Genghis.reset` gets none (terrain and posture)."""
    posture: str = "random"
    """Initial posture: random advance positions of the feet (every foot on the ground:
    drawn again where one is over a hole), neutral (all x = 0), or released (x = 0,
    put down as if the ground were flat: see ``_set_down``)."""
    x_min: float = -50.0
    """Rearmost foot advance relative to the hip."""
    x_max: float = 50.0
    """Foremost foot advance relative to the hip."""
    z_min: float = -120.0
    """Lowest foot position relative to the body's underside."""
    z_max: float = 0.0
    """Highest foot position (the foot at the underside)."""
    height: float = 80.0
    """Nominal clearance of the body's underside (reset and recovery)."""
    swing_speed: float = 100.0
    """Horizontal speed of a foot in the air (units per slice)."""
    stance_speed: float = 100.0
    """Horizontal speed of a foot on the ground (units per slice)."""
    lift_speed: float = 100.0
    """Upward speed of a foot (units per slice)."""
    descent_speed: float = 8.0
    """Downward speed of a foot (units per slice): 5 slices from z = -40 to the ground."""
    hip_spacing: float = 150.0
    """Longitudinal distance between the front, middle and rear hips."""
    foot_offset: float = 130.0
    """Lateral distance of the feet from the body axis."""
    body_length: float = 400.0
    """Length of the body (its front and rear edges can bump into steps)."""
    body_width: float = 150.0
    """Width of the body."""
    compliance: float = 12.0
    """How far one leg would give carrying the whole weight (units): 2 each on six
    legs, 4 on a tripod.  Stiffer legs make the support more indeterminate (feet
    unload whenever another presses); keep it under 3 * ``descent_speed`` so a foot
    still needs the full 5 slices to reach flat ground."""
    touchdown_stop: bool = False
    """A contact reflex in the leg servos: a descending foot stops where it meets the
    ground (pressing in by half the ``compliance``) instead of going on to its
    target in that slice.  Off by default, as on Genghis II, where the controller's
    leg descent stops a leg one small step after contact, and each such overshoot
    pushes the body up: without a height balance the body drifts upward on rough
    ground (section 3.5.2, ground accommodation)."""
    settle: float = 20.0
    """The body settles onto the feet less than this above the ground under it (a
    foot raised a little, or one in the air just above the ground, carries again
    if the body sinks or tilts onto it); feet raised further have lifted off."""
    contact_miss: float = 0.0
    """Probability that a foot on the ground reads ``contact`` false in a slice (its
    ``load`` reads 0 too), as Genghis II's force sensing occasionally missed ground
    contact (Figure 3.24, mark C).  Drawn from a generator seeded by ``reset``."""
    tip_limit: float = 0.05
    """Largest change of the body's slope (pitch and roll, about radians) in one
    slice onto feet that did not carry before that is a settling of the body onto
    its feet rather than a fall."""
    whisker_reach: float = 260.0
    """How far ahead of the body centre the whisker tips are."""
    whisker_offset: float = 60.0
    """Lateral distance of the whisker tips from the body axis."""
    whisker_drop: float = 20.0
    """How far below the underside the whisker tips hang."""
    feature_at: float = 600.0
    """World x where the step, hole or obstacle begins (the robot starts at 0)."""
    feature_side: str = "left"
    """Side of the hole or obstacle: left (legs 1, 3, 5) or right (legs 2, 4, 6)."""
    step_height: float = 80.0
    """Height of the step (terrain=step)."""
    step_length: float = 400.0
    """Length of the top of the step before it goes down again."""
    hole_depth: float = 150.0
    """Depth of the hole (terrain=hole) and of the holes of abrupt terrain: out of the
    legs' reach (a foot reaches 40 below the ground under a body at its nominal
    height, about 100 with the body lowered as far as the controller lowers it),
    deeper than the 12 cm holes Genghis II accommodated to (section 3.7.2), so a foot
    that meets one must search for a foothold nearby."""
    hole_length: float = 60.0
    """Length of the hole along x."""
    obstacle_height: float = 70.0
    """Height of the block at the left (terrain=obstacle)."""
    obstacle_length: float = 300.0
    """Length of the block along x."""
    roughness: float = 20.0
    """Heights of abrupt terrain are uniform in [-roughness, +roughness]."""
    cell: float = 30.0
    """Length of a cell of abrupt terrain."""
    hole_fraction: float = 0.05
    """Fraction of abrupt cells that are holes ``hole_depth`` deep.  Abrupt terrain
    has "random heights and holes so that each foot needs a variable time to find
    ground" (issue 3; section 3.7.2: "each leg takes a variable time to find a
    foothold"); the dissertation gives no fraction.  With 5 % a foot meets a hole
    about once in 20 steps: most steps find ground at once, as Genghis II on general
    terrain got stuck "only on some rare occasions", and the foothold searches make
    the time to find ground vary from leg to leg far more than the heights alone
    (docs/results.md).  0 gives heights only."""

    RANGES: ClassVar[dict[str, Range]] = {
        "terrain": Range(str, choices=terrains.TERRAINS), "seed": SEED,
        "posture": Range(str, choices=("random", "neutral", "released")),
        "feature_side": Range(str, choices=("left", "right")),
        **dict.fromkeys(("x_min", "x_max", "z_min", "z_max"), Range(float, -_REACH, _REACH)),
        **dict.fromkeys(("height", "swing_speed", "stance_speed", "lift_speed", "descent_speed",
                         "hip_spacing", "foot_offset", "body_length", "body_width",
                         "step_length", "hole_length", "obstacle_length"),
                        Range(float, above=0.0, hi=_REACH)),
        **dict.fromkeys(("settle", "whisker_reach", "whisker_offset", "whisker_drop",
                         "step_height", "hole_depth", "obstacle_height", "roughness"),
                        Range(float, 0.0, _REACH)),
        "compliance": Range(float, above=0.0, hi=100.0),
        "contact_miss": Range(float, 0.0, 1.0), "hole_fraction": Range(float, 0.0, 1.0),
        "tip_limit": Range(float, above=0.0, hi=math.pi / 2),
        "feature_at": Range(float, -1e6, 1e6),
        # abrupt terrain has period / cell cells in each of its bands
        "cell": Range(float, 1.0, 6000.0)}
    """The valid values of each option (:mod:`sim2d.options`)."""


def make_terrain(o: GenghisOptions, rng: np.random.Generator) -> terrains.Terrain:
    """The ground the options ask for."""
    if o.terrain == "flat":
        return terrains.flat()
    if o.terrain == "abrupt":
        return terrains.abrupt(rng, o.roughness, o.cell, hole_fraction=o.hole_fraction,
                               hole_depth=o.hole_depth)
    if o.terrain == "step":
        return terrains.step(o.feature_at, o.step_length, o.step_height)
    left = o.feature_side == "left"
    if o.terrain == "hole":
        return terrains.hole(o.feature_at, o.hole_length, o.hole_depth, left=left)
    if o.terrain == "obstacle":
        return terrains.obstacle(o.feature_at, o.obstacle_length, o.obstacle_height,
                                 left=left)
    raise ValueError(f"unknown terrain {o.terrain!r}; terrains are: "
                     + ", ".join(terrains.TERRAINS))


class Genghis:
    """The Genghis II simulator; see the module docstring."""

    spec = SPEC

    def __init__(self, options: GenghisOptions) -> None:
        if not (options.x_min < options.x_max and options.z_min < options.z_max):
            raise OptionError("genghis workspace needs x_min < x_max and z_min < z_max")
        self.options = options
        layout = hip_layout(options.hip_spacing, options.foot_offset)
        self.hip_u = [u for u, _ in layout]
        self.hip_v = [v for _, v in layout]
        self.half_length = options.body_length / 2
        self.half_width = options.body_width / 2
        self.belly_uv = [(u, v) for u in (self.half_length, 0.0, -self.half_length)
                         for v in (self.half_width, -self.half_width)]
        self._terrain_seed: int | None = None
        self._margin_feet: list | None = None
        self._margin_value = NO_SUPPORT_MARGIN
        self.reset(options.seed)

    # -- set-up ------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> dict[str, Any]:
        o = self.options
        seed = o.seed if seed is None else int(seed)
        terrain_seq, posture_seq = np.random.SeedSequence(seed).spawn(2)
        if self._terrain_seed != seed:
            self.terrain = make_terrain(o, np.random.default_rng(terrain_seq))
            self._terrain_seed = seed
        rng = np.random.default_rng(posture_seq)
        self.rng = rng
        if o.posture == "random":
            self.x = [float(v) for v in rng.uniform(o.x_min, o.x_max, size=6)]
        else:
            self.x = [clamp(0.0, o.x_min, o.x_max)] * 6
        self.pose = (0.0, 0.0, 0.0)
        self.z = [0.0] * 6
        self.contact = [False] * 6
        self.anchor = [(0.0, 0.0)] * 6
        self.ground = [0.0] * 6
        self.load = [0.0] * 6
        self.collision = [False] * 6
        self.plane = (o.height, 0.0, 0.0)
        self.odometry = 0.0
        self.slices = 0
        self.falls = 0
        self.fallen = False
        self.belly = False
        self.steps = [0] * 6
        self.collisions = 0
        self.slip = 0.0
        self._set_down(o.posture == "released")
        # "initialized with all legs in contact with the ground but in a random advance
        # position" (section 3.7.2): a foot over a hole of abrupt terrain draws the
        # posture anew (a robot set down with a foot in the air may tip over at once)
        for _ in range(_POSTURE_DRAWS if o.posture == "random" else 0):
            if all(self.contact):
                break
            self.x = [float(v) for v in rng.uniform(o.x_min, o.x_max, size=6)]
            self._set_down()
        self.tx = self.x[:]
        self.tz = self.z[:]
        self._last = [None] * 6
        self.margin = self._margin(self.contact)
        self.min_margin = self.margin
        return self._sensors()

    def _foot_world(self, i: int, x: float, pose) -> tuple[float, float]:
        X, Y, th = pose
        u = self.hip_u[i] + x
        v = self.hip_v[i]
        c, s = math.cos(th), math.sin(th)
        return X + c * u - s * v, Y + s * u + c * v

    def _set_down(self, released: bool = False) -> None:
        """Body level at its nominal height over the ground under it, and every leg
        that can reach put on the ground at its current x (reset and recovery).
        ``released`` (posture=released): the body level at its nominal height over
        the ground under its centre, as if the ground were flat, each foot ``height``
        below it or on higher ground; a foot over lower ground hangs in the air
        (section 3.7.2: the robot released on an uneven surface)."""
        o = self.options
        feet = [self._foot_world(i, self.x[i], self.pose) for i in range(6)]
        ground = [self.terrain.height(fx, fy) for fx, fy in feet]
        if released:
            h = self.terrain.height(self.pose[0], self.pose[1]) + o.height
            self.z = [clamp(max(g - h, -o.height), o.z_min, o.z_max) for g in ground]
        else:
            h = self._rest_height(ground)
            self.z = [clamp(g - h, o.z_min, o.z_max) for g in ground]
        reach = [i for i in range(6) if ground[i] - self.z[i] >= h - 1e-9]
        us = [self.hip_u[i] + self.x[i] for i in range(6)]
        rs = [ground[i] - self.z[i] for i in range(6)]
        # the same equilibrium a slice finds (underside included), so the robot is
        # set down at rest and does not tip over again at once
        found = self._solve(reach, reach, us, list(self.hip_v), rs, self.pose)
        if found is None and not released:  # the feet cannot hold it: it rests on its underside
            found, reach, rs = self._set_on_belly(ground, us)
        if found is None:          # resting on what reaches: level, equal shares
            plane, active = (h, 0.0, 0.0), reach
            share = 1.0 / len(reach) if reach else 0.0
            self.load = [share if i in reach else 0.0 for i in range(6)]
        else:
            plane, active = found
            self._set_loads(plane, active, us, rs)
        self.plane = plane
        self.contact = [i in active for i in range(6)]
        self.anchor = feet
        self.ground = ground

    def _set_on_belly(self, ground, us):
        """The body lowered onto the highest ground under its underside, the legs
        that reach on the ground: (equilibrium or None, legs that reach, rs)."""
        o = self.options
        X, Y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        h = max(self.terrain.height(X + c * u - s * v, Y + s * u + c * v)
                for u, v in self.belly_uv)
        self.z = [clamp(g - h, o.z_min, o.z_max) for g in ground]
        reach = [i for i in range(6) if ground[i] - self.z[i] >= h - 1e-9]
        rs = [ground[i] - self.z[i] for i in range(6)]
        us, vs = list(us), list(self.hip_v)
        belly = self._belly_points(self.pose, us, vs, rs, (h, 0.0, 0.0))
        found = equilibrium(reach + belly, reach + belly, us, vs, rs, o.compliance)
        return found, reach, rs

    def _rest_height(self, ground) -> float:
        """The body's height at rest: nominal over the mean ground under the feet,
        within reach of all of them; where that is impossible (a foot over a hole),
        over the ground of the others, leaving out the lowest feet (three remain)."""
        o = self.options
        standing = sorted(ground, reverse=True)
        while True:
            h = sum(standing) / len(standing) + o.height
            lo, hi = standing[0] - o.z_max, standing[-1] - o.z_min
            if lo <= hi:
                return clamp(h, lo, hi)
            if len(standing) == 3:
                return h
            standing.pop()

    def _set_loads(self, plane, active, us, rs) -> None:
        h, p, q = plane
        c = self.options.compliance
        vs = self.hip_v
        self.load = [(rs[i] - h - p * us[i] - q * vs[i]) / c if i in active else 0.0
                     for i in range(6)]

    def _margin(self, contact) -> float:
        feet = [(self.hip_u[i] + self.x[i], self.hip_v[i]) for i in range(6) if contact[i]]
        if feet != self._margin_feet:      # often unchanged while legs descend
            self._margin_feet = feet
            self._margin_value = stability_margin(feet) if feet else NO_SUPPORT_MARGIN
        return self._margin_value

    # -- one slice ---------------------------------------------------------------

    def step(self, commands: dict[str, Any]) -> dict[str, Any]:
        self._read(commands)
        was = self.contact
        old_x, old_pose = self.x, self.pose
        self.collision = [False] * 6
        self.fallen = self.belly = False
        x, z = self._move_grounded(was)

        # The spring equilibrium over the grounded feet says which stay down.
        us = [self.hip_u[i] + x[i] for i in range(6)]
        vs = list(self.hip_v)
        rs = [self.ground[i] - z[i] for i in range(6)]
        grounded = [i for i in range(6) if was[i]]
        found, pressed = self._lift_off(grounded, us, vs, rs, old_pose)
        if found is None:
            return self._fall(x, z, [i for i in pressed if i < 6], us, old_pose)
        plane, carrying = found
        support = [i for i in carrying if i < 6]
        for i in range(6):
            if was[i] and i not in support:   # lifted off: it swings from where it was
                x[i] = old_x[i]

        # The body follows the supporting feet; the legs in the air swing.
        self.pose = self._fit(support, x, old_x)
        bumped = self._bump(support, x, plane, old_pose)
        stopped = self._swing(x, z, support, plane, old_x, was)

        # All feet: contacts, loads, height, pitch and roll.
        us = [self.hip_u[i] + x[i] for i in range(6)]
        vs = list(self.hip_v)
        feet, ground = self._feet(support, us, vs, stopped)
        rs = [ground[i] - z[i] for i in range(6)]
        h, p, q = plane
        active = [i for i in range(6)
                  if i in support or rs[i] - h - p * us[i] - q * vs[i] > 0.0]
        found = self._solve(list(range(6)), active, us, vs, rs, self.pose, plane)
        if found is None or self._tipped(found, plane, carrying):
            return self._fall(x, z, active, us, old_pose)
        plane, active = found
        self.belly = bumped or active[-1] >= 6
        self.x, self.z, self.plane = x, z, plane
        self._set_loads(plane, active, us, rs)
        contact = [i in active for i in range(6)]
        for i in range(6):
            if was[i] and not contact[i]:
                self.steps[i] += 1
        self.contact, self.anchor, self.ground = contact, feet, ground
        self.margin = self._margin(contact)
        return self._finish(old_pose)

    def _read(self, commands: dict[str, Any]) -> None:
        """New targets from the commands; a motor with no (valid) command keeps its
        target."""
        o, tx, tz, last = self.options, self.tx, self.tz, self._last
        for i in range(6):
            command = commands.get(_TARGET_KEYS[i])
            if command is None or command is last[i] and isinstance(command, tuple):
                continue                   # none, or the same immutable command: same target
            last[i] = command
            target = parse_target(command)
            if target is None:
                continue
            x, z = target
            tx[i] = clamp(x, o.x_min, o.x_max)
            tz[i] = clamp(z, o.z_min, o.z_max)

    def _move_grounded(self, was) -> tuple[list[float], list[float]]:
        """Grounded legs move toward their targets (stance speed, up or down); legs
        in the air only move up for now."""
        o, tx, tz = self.options, self.tx, self.tz
        x, z = self.x[:], self.z[:]
        up, down, stance = o.lift_speed, o.descent_speed, o.stance_speed
        for i in range(6):
            if was[i]:
                x[i] = approach(x[i], tx[i], stance, stance)
                z[i] = approach(z[i], tz[i], up, down)
            elif tz[i] > z[i]:
                z[i] = min(tz[i], z[i] + up)
        return x, z

    def _lift_off(self, grounded, us, vs, rs, pose):
        """The support after the grounded legs moved: the spring equilibrium over the
        feet less than ``settle`` above the ground where the body is (a leg raised
        further has lifted off; one raised less, or one in the air just above the
        ground, carries if the body settles onto it).  Tipping over onto feet that
        did not carry (:meth:`_tipped`) is a fall (None).  Returns (found, the
        grounded feet still pressed in where the body is)."""
        h, p, q = self.plane
        belly = self._belly_points(pose, us, vs, rs, self.plane)
        pressed = [i for i in grounded + belly if rs[i] - h - p * us[i] - q * vs[i] > 0.0]
        settle = self.options.settle
        near = [i for i in [*range(6), *belly] if h + p * us[i] + q * vs[i] - rs[i] <= settle]
        found = self._solve(near, near, us, vs, rs, pose)
        carrying = grounded + (belly if self.belly else [])
        if found is not None and self._tipped(found, self.plane, carrying):
            found = None
        return found, pressed

    def _tipped(self, found, before, carrying) -> bool:
        """Whether the equilibrium ``found`` (plane, support) tips the body over from
        the plane ``before``: it tilts it by more than ``tip_limit`` onto support that
        did not carry (``carrying``: the feet and underside points that did).  The
        weight shifting among feet that stay down is no fall."""
        plane, support = found
        if set(support) <= set(carrying):
            return False
        return math.hypot(plane[1] - before[1], plane[2] - before[2]) > self.options.tip_limit

    def _solve(self, candidates, active, us, vs, rs, pose, before=None):
        """The spring equilibrium, with the body's underside as extra candidates
        when the result (or, if the feet alone cannot hold the body, the plane
        ``before`` it) puts it near the ground."""
        c = self.options.compliance
        found = equilibrium(candidates, active, us, vs, rs, c)
        near = found[0] if found is not None else before
        if near is not None and len(us) == 6 and self._low(near):
            belly = self._belly_points(pose, us, vs, rs, near)
            if belly:
                guess = found[1] if found is not None else active + belly
                found = equilibrium(candidates + belly, guess, us, vs, rs, c)
        return found

    def _low(self, plane) -> bool:
        """Whether the underside, tilted by ``plane``, may touch some ground."""
        h, p, q = plane
        return h - abs(p) * self.half_length - abs(q) * self.half_width <= self.terrain.highest

    def _feet(self, support, us, vs, stopped):
        """World positions of the feet and the ground heights under them: the
        supporting feet where they stand, the feet ``stopped`` against ground in
        their way where they stopped, the others under the moved body."""
        X, Y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        feet, ground = list(self.anchor), list(self.ground)
        height = self.terrain.height
        for i in range(6):
            if i not in support:
                u, v = us[i], vs[i]
                feet[i] = fx, fy = stopped.get(i) or (X + c * u - s * v, Y + s * u + c * v)
                ground[i] = height(fx, fy)
        return feet, ground

    def _belly_points(self, pose, us, vs, rs, plane) -> list[int]:
        """When the underside (at ``plane``) may be low enough to touch the ground,
        add its contact points (front, middle and rear corners; z = 0) to the spring
        candidates after the six feet, and return their indices."""
        if len(us) > 6 or not self._low(plane):
            return []
        X, Y, th = pose
        c, s = math.cos(th), math.sin(th)
        height = self.terrain.height
        out = []
        for u, v in self.belly_uv:
            out.append(len(us))
            us.append(u)
            vs.append(v)
            rs.append(height(X + c * u - s * v, Y + s * u + c * v))
        return out

    def _bump(self, support, x, plane, old_pose) -> bool:
        """The body's leading edge (front corners going forward, rear going back)
        cannot enter a step face or obstacle: the body's motion is cut where it
        touches, and the supporting feet slip back instead."""
        h, p, q = plane
        if not self._low(plane):
            return False
        X0, Y0, th0 = old_pose
        X1, Y1, th1 = self.pose
        c0, s0, c1, s1 = math.cos(th0), math.sin(th0), math.cos(th1), math.sin(th1)
        ahead = (X1 - X0) * c0 + (Y1 - Y0) * s0
        if ahead == 0.0:
            return False
        u = self.half_length if ahead > 0 else -self.half_length
        first = None
        for v in (self.half_width, -self.half_width):
            alpha = self.terrain.sweep(X0 + c0 * u - s0 * v, Y0 + s0 * u + c0 * v,
                                       X1 + c1 * u - s1 * v, Y1 + s1 * u + c1 * v,
                                       h + p * u + q * v)
            if alpha is not None and (first is None or alpha < first):
                first = alpha
        if first is None:
            return False
        a = max(0.0, first - _BACKOFF / abs(ahead))
        self.pose = (X0 + a * (X1 - X0), Y0 + a * (Y1 - Y0), th0 + a * (th1 - th0))
        anchors = list(self.anchor)
        for i in support:
            anchors[i] = self._foot_world(i, x[i], self.pose)
            self.slip += math.hypot(anchors[i][0] - self.anchor[i][0],
                                    anchors[i][1] - self.anchor[i][1])
        self.anchor = anchors
        return True

    def _hold_back(self, support, x, distance: float) -> tuple[float, float]:
        """Move the body ``distance`` back along its heading (a leg pressed against an
        obstacle at the end of its workspace stops it); the supporting feet slip."""
        X, Y, th = self.pose
        X, Y = X - distance * math.cos(th), Y - distance * math.sin(th)
        self.pose = (X, Y, th)
        anchors = list(self.anchor)
        for i in support:
            anchors[i] = self._foot_world(i, x[i], self.pose)
        self.slip += abs(distance) * len(support)
        self.anchor = anchors
        return X, Y

    def _fit(self, support, x, old_x):
        """Kabsch fit: the planar body pose that best keeps the supporting feet at
        their anchors, given the legs' new positions."""
        pose = self.pose
        if not support or all(x[i] == old_x[i] for i in support):
            return pose
        hip_u, vs, anchor = self.hip_u, self.hip_v, self.anchor
        n = len(support)
        bu = [hip_u[i] + x[i] for i in support]
        bv = [vs[i] for i in support]
        fx = [anchor[i][0] for i in support]
        fy = [anchor[i][1] for i in support]
        mbu, mbv, mfx, mfy = sum(bu) / n, sum(bv) / n, sum(fx) / n, sum(fy) / n
        if n == 1:
            th = pose[2]
        else:
            dot = cross = 0.0
            for k in range(n):
                au, av = bu[k] - mbu, bv[k] - mbv
                wx, wy = fx[k] - mfx, fy[k] - mfy
                dot += au * wx + av * wy
                cross += au * wy - av * wx
            th = pose[2] + math.remainder(math.atan2(cross, dot) - pose[2], math.tau)
        c, s = math.cos(th), math.sin(th)
        pose = (mfx - c * mbu + s * mbv, mfy - s * mbu - c * mbv, th)
        X, Y = pose[0], pose[1]
        anchors = list(anchor)
        height = self.terrain.height
        for k, i in enumerate(support):
            wx, wy = X + c * bu[k] - s * bv[k], Y + s * bu[k] + c * bv[k]
            slip = math.hypot(wx - fx[k], wy - fy[k])
            if slip > 1e-9 and height(wx, wy) != self.ground[i]:
                continue             # a foot does not slip across an edge of the ground
            self.slip += slip
            anchors[i] = (wx, wy)
        self.anchor = anchors
        return pose

    def _swing(self, x, z, support, plane, old_x, was) -> dict[int, tuple[float, float]]:
        """Legs in the air: horizontally at their raised height (stopping at an
        obstacle), then down.  Each foot moves from where it is in the world (its
        anchor: where it stood, if it has just left the ground, or where the last
        slice left it) to where its leg and the moved body put it, so a foot held
        back at a step face, or one that unloads against it, is not put inside the
        ground beyond.  Returns the world positions of the feet that stopped."""
        o = self.options
        h, p, q = plane
        speed = o.swing_speed
        X, Y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        hip_u, hip_v, highest = self.hip_u, self.hip_v, self.terrain.highest
        stopped = {}
        for i in range(6):
            if i in support:
                continue
            x[i] = approach(old_x[i], self.tx[i], speed, speed)
            u, v = hip_u[i] + x[i], hip_v[i]
            fx, fy = X + c * u - s * v, Y + s * u + c * v
            height = h + p * u + q * v + z[i]
            alpha = None
            if height < highest:
                x0, y0 = self.anchor[i]
                alpha = self.terrain.sweep(x0, y0, fx, fy, height)
            if alpha is not None:
                self.collision[i] = True
                self.collisions += 1
                length = math.hypot(fx - x0, fy - y0)
                back = min(alpha, _BACKOFF / length) if length > 0 else 0.0
                fx = x0 + (alpha - back) * (fx - x0)
                fy = y0 + (alpha - back) * (fy - y0)
                stopped[i] = fx, fy
                wanted = c * (fx - X) + s * (fy - Y) - hip_u[i]
                x[i] = clamp(wanted, o.x_min, o.x_max)
                if x[i] != wanted:    # the leg cannot give way: it holds the body back
                    X, Y = self._hold_back(support, x, x[i] - wanted)
            if self.tz[i] < z[i] and not was[i]:   # a lifted-off leg has moved already
                z[i] = max(self.tz[i], z[i] - o.descent_speed)
                if o.touchdown_stop:
                    lowest = self.terrain.height(fx, fy) - 0.5 * o.compliance \
                        - (h + p * (hip_u[i] + x[i]) + q * v)
                    z[i] = max(z[i], min(lowest, z[i] + o.descent_speed))
        return stopped

    def _fall(self, x, z, support, us, old_pose) -> dict[str, Any]:
        """No support holds the body: count the fall, then set the robot down."""
        feet = [(us[i], self.hip_v[i]) for i in support]
        self.margin = stability_margin(feet) if feet else NO_SUPPORT_MARGIN
        if len(feet) >= 3 and self.margin >= 0:   # held on a line or singular: unstable
            self.margin = -0.0
        self.falls += 1
        for i in range(6):
            if self.contact[i] and i not in support:
                self.steps[i] += 1
        self.x, self.z = x, z
        self._set_down()
        self.tx, self.tz = self.x[:], self.z[:]
        self._last = [None] * 6
        self.fallen = True
        return self._finish(old_pose)

    def _finish(self, old_pose) -> dict[str, Any]:
        self.odometry += travel(old_pose, self.pose)
        self.slices += 1
        self.min_margin = min(self.min_margin, self.margin)
        return self._sensors()

    # -- sensors -----------------------------------------------------------------

    def _whiskers(self) -> tuple[bool, bool]:
        o = self.options
        h, p, q = self.plane
        if h - abs(p) * o.whisker_reach - abs(q) * o.whisker_offset - o.whisker_drop \
                > self.terrain.highest:
            return False, False
        out = []
        for v in (o.whisker_offset, -o.whisker_offset):
            tip = h + p * o.whisker_reach + q * v - o.whisker_drop
            wx, wy = self._tip_world(o.whisker_reach, v)
            out.append(self.terrain.height(wx, wy) > tip)
        return out[0], out[1]

    def _tip_world(self, u: float, v: float) -> tuple[float, float]:
        X, Y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        return X + c * u - s * v, Y + s * u + c * v

    def _sensors(self) -> dict[str, Any]:
        values: list[Any] = []
        x, z, contact, load, collision = self.x, self.z, self.contact, self.load, self.collision
        if self.options.contact_miss > 0:
            missed = self.rng.random(6) < self.options.contact_miss
            contact = [c and not m for c, m in zip(contact, missed)]
            load = [f if c else 0.0 for f, c in zip(load, contact)]
        for i in range(6):
            values += (x[i], z[i], contact[i], load[i], collision[i])
        _, p, q = self.plane
        left, right = self._whiskers()
        values += (math.atan(p), math.atan(q), left, right, self.odometry, self.pose[2],
                   self.belly, self.fallen, self.margin)
        return dict(zip(_SENSOR_KEYS, values))

    def summary(self) -> dict[str, Any]:
        X, Y, th = self.pose
        return {
            "distance": self.odometry,
            "falls": self.falls,
            "steps_per_leg": {leg: self.steps[k] for k, leg in enumerate(LEGS)},
            "min_stability_margin": self.min_margin,
            "slices": self.slices,
            "x": X,
            "y": Y,
            "heading": th,
            "height": self.plane[0],
            "collisions": self.collisions,
            "slip": self.slip,
            "terrain": self.terrain.name,
        }


def create(**options: Any) -> Genghis:
    """A new Genghis simulator; ``options`` are the fields of :class:`GenghisOptions`
    (text from the command line is converted to the field's kind); OptionError for an
    unknown option or a value out of its range."""
    return Genghis(parse(GenghisOptions, options, "genghis option"))


# -- a scripted gait, and replaying recorded commands (the benchmark) --------------

def tripod_script(stroke: float = 25.0, lift: float = -40.0, ground: float = -80.0,
                  descent_slices: int = 5) -> list[dict[str, tuple[float, float]]]:
    """One cycle of the dissertation's tripod controller as motor commands: tripod
    (1, 4, 5) lifts to +stroke while (2, 3, 6) strokes back to -stroke, then
    descends; then the other tripod.  ``1 + descent_slices`` slices per tripod."""
    cycle = []
    for swing, stance in (TRIPODS, TRIPODS[::-1]):
        lifted = {signal_key("leg", i, "target"): (float(stroke), float(lift)) for i in swing}
        lifted.update({signal_key("leg", i, "target"): (-float(stroke), float(ground)) for i in stance})
        cycle.append(lifted)
        lowered = dict(lifted)
        lowered.update({signal_key("leg", i, "target"): (float(stroke), float(ground)) for i in swing})
        cycle.extend([lowered] * descent_slices)
    return cycle


def replay(commands: list[dict[str, Any]], **options: Any) -> tuple[float, list[dict[str, Any]]]:
    """The simulator alone stepping through recorded motor commands (a list of one
    dict per slice, as ``step`` takes them), from a reset to the ``seed`` option:
    (simulated slices per second, the sensors of each slice).  The simulator is
    deterministic, so commands recorded from a controller on the same options and
    seed reproduce its run exactly (``pcbl bench sim``).  The garbage collector is off
    while it runs, as in :mod:`timeit`: the sensors kept would otherwise make it
    traverse a growing heap."""
    robot = create(**options)
    robot.reset(robot.options.seed)
    step = robot.step
    sensors: list[dict[str, Any]] = []
    keep = sensors.append
    collecting = gc.isenabled()
    gc.disable()
    try:
        start = time.perf_counter()
        for slice_commands in commands:
            keep(step(slice_commands))
        elapsed = time.perf_counter() - start
    finally:
        if collecting:
            gc.enable()
    return (len(commands) / elapsed if elapsed > 0 else math.inf), sensors
