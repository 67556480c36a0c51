"""Argos, a six-legged robot with 3-DOF legs, walking over a height map.

The dissertation tests its complete controller on a simulated Argos "with 3 DOF per
leg and with variable number of legs and even leg arrangements" (section 3.7.2,
Figures 3.17-3.21).  This simulator is a top view: the body's pose in the X-Y plane
(x, y, heading), in which heading control lives (section 3.6), is a pymunk body that
obstacles (pymunk static polygons) stop; the ground is a height map
(:mod:`sim2d.heightmap`) for Z; the robot's geometry is data given by name
(:mod:`sim2d.hexapod`: ``robot=argos`` after Figure 3.1, ``robot=spider`` after Figure
3.21), so one controller reading the geometry through its sensors walks both.

* **Legs.** Each foot is commanded as a target (x, y, z) *relative to its reference
  position* in the body frame (x forward, y left, z up), so that 0 is the reference
  posture (Figure 3.1) whatever the robot.  A target is clamped to the leg's
  workspace: horizontally to the circle of ``workspace_radius`` around the reference
  position (Figure 3.10), vertically to [``z_down``, ``z_up``] of the geometry.  A
  foot moves toward its target under speed limits: on the ground along a straight
  line at ``stance_speed`` per slice and up or down at ``lift_speed`` /
  ``descent_speed``; in the air up first, then along at ``swing_speed``, then down.
* **Vertically** each leg is a stiff spring (``compliance``), as in the Genghis
  simulator: the body's underside settles where the springs of the feet pressed
  into the ground carry its weight and balance its moments
  (:func:`sim2d.stability.equilibrium`), which gives its height, pitch and roll,
  which feet touch (``contact``) and the share of the weight on each (``load``,
  summing to 1 over the feet in contact).  A foot raised more than ``settle`` above
  the ground has left it.
* **Horizontally** the grounded feet do not slip: the body takes the rigid planar
  motion that best moves the grounded feet's body-frame positions, as the legs move
  them, onto where the feet stand in the world (least squares over the stance feet,
  a 2-D Kabsch fit).  Moving the stance feet back by a stroke moves the body forward
  by it; rotating them about the centre turns it the other way.  The motion is then
  applied to the pymunk body: if the body's outline would overlap an obstacle's, it
  stops where it touches (the largest fraction of the motion free of overlap, found
  by bisection with ``Space.shape_query``), and the stance feet slip by the rest
  (``summary()["slip"]``).
* **Swinging feet** that run into ground rising above them (a step face, a rock, an
  obstacle) stop just short of it and read ``collision`` for that slice.
* **Falls.** No spring equilibrium (the centre of gravity outside the support of the
  feet that can carry), tipping by more than ``tip_limit`` in one slice onto feet
  that did not carry (the body coming down onto them; a foot that lands on higher
  ground and presses its corner of the body up does not tip it), or the underside
  touching the ground is a fall: ``fallen``
  reads true for that slice, ``summary()["falls"]`` counts it, and the robot is set
  down again at rest: level over the ground under its feet and clear of the ground
  under its underside, every foot on the ground where it is or at the nearest point
  of its workspace where it reaches, the targets reset to that posture; where that
  does not hold the body (a step edge under it, feet over a hole), at the nearest
  place along its axis where it does, so a fall is never followed by another at once.
* **Stability margin** (:func:`sim2d.stability.stability_margin`) of the feet in
  contact, projected on the body's X-Y plane, with the centre of gravity at the body
  centre, every slice.
* **Front obstacle detectors** (``whisker[1]`` left, ``whisker[2]`` right): a beam
  from each front corner of the body, ``detector_range`` ahead, ``detector_drop``
  below the underside; true when the ground rises above the beam anywhere along it.

The geometry's constants (reference positions, workspace radius and height range)
are sensors that never change: RobotSpec has no notion of constants, and a
controller reads them as it reads anything else about its robot.

A slice runs: commands -> targets; grounded legs move; the spring equilibrium over
the feet near the ground says which still carry; the body follows them (Kabsch fit,
obstacles); the legs in the air move (stopping at rising ground); the spring
equilibrium over all feet gives the contacts, loads, height, pitch and roll; the
margin, odometry and sensors.  Units are centimetres; one slice is 0.1 s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pymunk

from sim2d import heightmap
from sim2d.hexapod import ROBOTS, Geometry, clamp_to_workspace
from sim2d.legs import LEGS, approach, parse_target, travel
from sim2d.options import SEED, Range, parse
from sim2d.robot import signal_key
from sim2d.specs import ARGOS as SPEC
from sim2d.stability import NO_SUPPORT_MARGIN, equilibrium, stability_margin

_TARGET_KEYS = [signal_key("leg", i, "target") for i in LEGS]
_LEG_FIELDS = ("x", "y", "z", "contact", "load", "collision", "ref_x", "ref_y", "ref_z")
_SENSOR_KEYS = [signal_key("leg", i, f) for i in LEGS for f in _LEG_FIELDS]
_SENSOR_KEYS += ["workspace_radius", "workspace_z_min", "workspace_z_max", "pitch", "roll",
                 "whisker[1]", "whisker[2]", "odometry", "heading", "position_x",
                 "position_y", "fallen", "stability_margin"]
_BACKOFF = 0.2
"""How far short of rising ground a colliding foot stops (cm)."""
_SWEEP_STEP = 1.0
"""Spacing of the samples along a swinging foot's path (cm): ground narrower than
this can be stepped through."""
_BISECTIONS = 10
"""Bisections of the body's motion into an obstacle, or of a foot's path between two
samples (1/1024 of it)."""
_RIM_STEP = 5.0
"""Spacing of the points along the body's outline checked against the ground (cm)."""
_TIE = 1e-9
"""How near the underside's plane a foot that did not carry may touch and still carry
nothing (cm): rounding, not a press (:meth:`Argos._equilibrium`)."""
_SET_DOWN_SHIFTS = tuple(sign * 2.5 * k for k in range(41) for sign in ((-1.0, 1.0) if k else (0.0,)))
"""Where along its axis the robot may be set down after a fall (cm, behind first):
the place itself, then every 2.5 cm up to a body length of the Argos either way."""
_REACH = 10_000.0
"""Bound of the sizes and positions among the options (cm)."""


@dataclass
class ArgosOptions:
    """Parameters of the Argos simulator (``--option key=value``)."""

    robot: str = "argos"
    """The geometry (:mod:`sim2d.hexapod`): argos (Figure 3.1) or spider (Figure 3.21)."""
    terrain: str = "flat"
    """Ground: flat, slope, step, hole, rocks, abrupt, obstacle or cliff (:mod:`sim2d.heightmap`;
    the cliff drops ``hole_depth`` at ``feature_at`` for the rest of the world)."""
    seed: int = 0
    """Seed used when :meth:`Argos.reset` gets none (terrain and posture)."""
    posture: str = "reference"
    """Initial posture: reference (every foot at its reference position) or random
    (feet anywhere in their workspace circles)."""
    swing_speed: float = 20.0
    """Horizontal speed of a foot in the air (cm per slice)."""
    stance_speed: float = 10.0
    """Horizontal speed of a foot on the ground (cm per slice)."""
    lift_speed: float = 15.0
    """Upward speed of a foot (cm per slice): a full raise in one slice."""
    descent_speed: float = 2.5
    """Downward speed of a foot (cm per slice)."""
    compliance: float = 1.2
    """How far one leg would give carrying the whole weight (cm): 0.2 each on six legs."""
    settle: float = 2.0
    """A foot less than this above the ground carries again if the body settles onto it."""
    tip_limit: float = 0.05
    """Largest change of the body's slope (about radians) in one slice onto feet that
    did not carry before that is a settling rather than a fall."""
    detector_range: float = 30.0
    """How far ahead of the body's front corners the obstacle detectors see (cm)."""
    detector_drop: float = 5.0
    """How far below the underside the detectors' beams run (cm)."""
    feature_at: float = 80.0
    """World x where the slope, step, hole, rocks or obstacle begin (the robot starts
    at 0)."""
    feature_length: float = 60.0
    """Length along x of the slope's rise, the step's top, the hole, the rocks' field
    and the obstacle."""
    step_height: float = 20.0
    """Height of the step (Figure 3.19: "an obstacle of about 20 cm")."""
    slope_angle: float = 0.15
    """Inclination of the slope (radians)."""
    hole_depth: float = 50.0
    """Depth of the hole and of the holes of abrupt terrain (out of reach)."""
    hole_y0: float = 20.0
    """The hole spans world y from ``hole_y0`` to ``hole_y1`` (default: under the left feet)."""
    hole_y1: float = 50.0
    obstacle_height: float = 60.0
    """Height of the block (terrain=obstacle); over the clearance it also stops the body."""
    obstacle_y0: float = -60.0
    """The block spans world y from ``obstacle_y0`` to ``obstacle_y1``."""
    obstacle_y1: float = 60.0
    rock_count: int = 30
    """Number of rocks (terrain=rocks)."""
    rock_radius: float = 6.0
    """Largest rock radius (radii uniform from half of it)."""
    rock_height: float = 8.0
    """Largest rock height (heights uniform from a quarter of it)."""
    field_width: float = 160.0
    """Width across y of the rocks' field."""
    roughness: float = 4.0
    """Heights of abrupt terrain are uniform in [-roughness, +roughness]."""
    cell: float = 10.0
    """Side of a square cell of abrupt terrain."""
    hole_fraction: float = 0.0
    """Fraction of abrupt cells that are holes ``hole_depth`` deep."""

    RANGES: ClassVar[dict[str, Range]] = {
        "robot": Range(str, choices=tuple(ROBOTS)),
        "terrain": Range(str, choices=heightmap.TERRAINS), "seed": SEED,
        "posture": Range(str, choices=("reference", "random")),
        **dict.fromkeys(("swing_speed", "stance_speed", "lift_speed", "descent_speed",
                         "feature_length", "field_width", "cell", "rock_radius"),
                        Range(float, above=0.0, hi=_REACH)),
        **dict.fromkeys(("settle", "detector_range", "detector_drop", "step_height",
                         "hole_depth", "obstacle_height", "roughness", "rock_height"),
                        Range(float, 0.0, _REACH)),
        **dict.fromkeys(("feature_at", "hole_y0", "hole_y1", "obstacle_y0", "obstacle_y1"),
                        Range(float, -_REACH, _REACH)),
        "compliance": Range(float, above=0.0, hi=10.0),
        "tip_limit": Range(float, above=0.0, hi=math.pi / 2),
        "slope_angle": Range(float, -0.6, 0.6),
        "rock_count": Range(int, 0, 1000), "hole_fraction": Range(float, 0.0, 1.0)}
    """The valid values of each option (:mod:`sim2d.options`)."""


def make_heightmap(o: ArgosOptions, geometry: Geometry,
                   rng: np.random.Generator) -> heightmap.HeightMap:
    """The ground the options ask for."""
    at, length = o.feature_at, o.feature_length
    if o.terrain == "flat":
        return heightmap.flat()
    if o.terrain == "slope":
        return heightmap.slope(at, o.slope_angle, length)
    if o.terrain == "step":
        return heightmap.step(at, length, o.step_height)
    if o.terrain == "hole":
        return heightmap.hole(at, length, o.hole_y0, o.hole_y1, o.hole_depth)
    if o.terrain == "rocks":
        return heightmap.rocks(rng, o.rock_count, at, length, o.field_width,
                               (0.5 * o.rock_radius, o.rock_radius),
                               (0.25 * o.rock_height, o.rock_height))
    if o.terrain == "abrupt":
        return heightmap.abrupt(rng, o.roughness, o.cell, o.hole_fraction, o.hole_depth)
    if o.terrain == "cliff":
        return heightmap.cliff(at, o.hole_depth)
    return heightmap.obstacle(at, length, o.obstacle_y0, o.obstacle_y1, o.obstacle_height,
                              wall=o.obstacle_height > geometry.clearance)


def kabsch(body: list[tuple[float, float]], world: list[tuple[float, float]],
           heading: float) -> tuple[float, float, float]:
    """The planar pose (x, y, heading) that best maps body-frame points ``body`` onto
    world points ``world`` (least squares); with one point the heading is kept, and
    the result's heading is the nearest to ``heading`` (not wrapped)."""
    n = len(body)
    mbu = sum(u for u, _ in body) / n
    mbv = sum(v for _, v in body) / n
    mfx = sum(x for x, _ in world) / n
    mfy = sum(y for _, y in world) / n
    if n == 1:
        th = heading
    else:
        dot = cross = 0.0
        for (u, v), (x, y) in zip(body, world):
            au, av, wx, wy = u - mbu, v - mbv, x - mfx, y - mfy
            dot += au * wx + av * wy
            cross += au * wy - av * wx
        th = heading + math.remainder(math.atan2(cross, dot) - heading, math.tau)
    c, s = math.cos(th), math.sin(th)
    return mfx - c * mbu + s * mbv, mfy - s * mbu - c * mbv, th


class Argos:
    """The Argos simulator; see the module docstring."""

    spec = SPEC

    def __init__(self, options: ArgosOptions) -> None:
        self.options = options
        g = self.geometry = ROBOTS[options.robot]
        self.ref_u = [leg.reference[0] for leg in g.legs]
        self.ref_v = [leg.reference[1] for leg in g.legs]
        self.ref_z = [leg.reference[2] for leg in g.legs]
        self.front = max(u for u, _ in g.outline)
        self.half_width = max(v for _, v in g.outline)
        self.space = pymunk.Space()
        self.body = pymunk.Body(50.0, pymunk.moment_for_poly(50.0, g.outline))
        self.shape = pymunk.Poly(self.body, g.outline)
        self.space.add(self.body, self.shape)
        self._walls: list[pymunk.Poly] = []
        self._terrain_seed: int | None = None
        self._constants = [g.workspace_radius, g.z_down, g.z_up]
        self._rim = _rim(g.outline)
        self.reset(options.seed)

    # -- set-up ------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> dict[str, Any]:
        o, g = self.options, self.geometry
        seed = o.seed if seed is None else int(seed)
        terrain_seq, posture_seq = np.random.SeedSequence(seed).spawn(2)
        if self._terrain_seed != seed:
            self.terrain = make_heightmap(o, g, np.random.default_rng(terrain_seq))
            self._terrain_seed = seed
            self.space.remove(*self._walls)
            self._walls = [pymunk.Poly(self.space.static_body, block)
                           for block in self.terrain.blocks]
            self.space.add(*self._walls)
        rng = np.random.default_rng(posture_seq)
        if o.posture == "random":
            r = g.workspace_radius * np.sqrt(rng.random(6))
            a = rng.uniform(0.0, math.tau, size=6)
            self.x = (r * np.cos(a)).tolist()
            self.y = (r * np.sin(a)).tolist()
        else:
            self.x, self.y = [0.0] * 6, [0.0] * 6
        self.z = [0.0] * 6
        self.pose = (0.0, 0.0, 0.0)
        self._place_body()
        self.collision = [False] * 6
        self.odometry = 0.0
        self.slices = 0
        self.falls = 0
        self.fallen = False
        self.steps = [0] * 6
        self.collisions = 0
        self.bumps = 0
        self.slip = 0.0
        self._set_down()
        self.margin = self._margin()
        self.min_margin = self.margin
        return self._sensors()

    def _place_body(self) -> None:
        X, Y, th = self.pose
        self.body.position = X, Y
        self.body.angle = th
        if self._walls:
            self.space.reindex_shapes_for_body(self.body)

    def _world(self, u: float, v: float, pose=None) -> tuple[float, float]:
        X, Y, th = self.pose if pose is None else pose
        c, s = math.cos(th), math.sin(th)
        return X + c * u - s * v, Y + s * u + c * v

    def _set_down(self) -> None:
        """Put the robot down at rest (reset and recovery after a fall): the body
        level, over the ground under the feet and clear of the ground under its
        underside, every foot on the ground where it is or, where it cannot reach
        (against a step face, over a hole), at the nearest point of its workspace
        where it can; the targets that posture.  Where that rest does not hold the
        body (no equilibrium, no positive margin, the underside on the ground: it
        would fall again at once), the robot is put down at the nearest place along
        its axis where it does, behind before ahead (:data:`_SET_DOWN_SHIFTS`);
        where there is none, level where it was on the feet that reach."""
        x0, y0, (X, Y, th) = self.x[:], self.y[:], self.pose
        c, s = math.cos(th), math.sin(th)
        for d in _SET_DOWN_SHIFTS:
            self.pose = X + c * d, Y + s * d, th
            self._place_body()
            if self._walls and self.space.shape_query(self.shape):
                continue
            self.x, self.y = x0[:], y0[:]
            rest, stands = self._rest()
            if stands:
                break
        else:
            self.pose = X, Y, th
            self._place_body()
            self.x, self.y = x0[:], y0[:]
            rest, _ = self._rest()
        self.plane, self.contact, self.load = rest
        self.tx, self.ty, self.tz = self.x[:], self.y[:], self.z[:]
        self._last: list[Any] = [None] * 6

    def _rest(self):
        """The rest of :meth:`_set_down` where the body is: sets the feet (x, y, z),
        their anchors and the ground under them; returns ((plane, contact, load),
        whether it stands)."""
        g = self.geometry
        ground = [self.terrain.height(*self._world(*uv)) for uv in zip(*self._body_uv())]
        h = max(self._rest_height(ground), self._clear_height())
        for i in range(6):
            if not g.z_down <= ground[i] - h - self.ref_z[i] <= g.z_up:
                self.x[i], self.y[i] = self._foothold(i, h)
        us, vs = self._body_uv()
        feet = [self._world(us[i], vs[i]) for i in range(6)]
        ground = [self.terrain.height(fx, fy) for fx, fy in feet]
        self.z = [min(g.z_up, max(g.z_down, ground[i] - h - self.ref_z[i])) for i in range(6)]
        self.anchor, self.ground = feet, ground
        rs = [ground[i] - self.ref_z[i] - self.z[i] for i in range(6)]
        reach = [i for i in range(6) if rs[i] >= h - 1e-9]
        found = equilibrium(list(range(6)), reach, us, vs, rs, self.options.compliance)
        if found is None:
            share = 1.0 / len(reach) if reach else 0.0
            return ((h, 0.0, 0.0), [i in reach for i in range(6)],
                    [share if i in reach else 0.0 for i in range(6)]), False
        plane, active = found
        stands = stability_margin([(us[i], vs[i]) for i in active]) > 0.0 \
            and not self._on_ground(plane)
        return (plane, [i in active for i in range(6)], self._loads(plane, active, us, vs, rs)), stands

    def _clear_height(self) -> float:
        """The lowest level body height whose underside, sagging on its springs, stays
        clear of the ground under it."""
        highest = max(self.terrain.height(*self._world(u, v)) for u, v in self._rim)
        return highest + self.options.compliance

    def _rest_height(self, ground) -> float:
        """The body's height at rest: over the mean ground of the most feet that can
        all reach their ground from one height (clamped to where they can), leaving
        out those over holes or over ground too high."""
        g = self.geometry
        need = [ground[i] - self.ref_z[i] for i in range(6)]     # the height if at z = 0
        bounds = [(r - g.z_up, r - g.z_down) for r in need]
        best: tuple[int, float] | None = None
        for h0 in sorted({b for pair in bounds for b in pair}):
            count = sum(lo <= h0 + 1e-9 and h0 - 1e-9 <= hi for lo, hi in bounds)
            if best is None or count > best[0]:
                best = count, h0
        assert best is not None
        h0 = best[1]
        held = [k for k, (lo, hi) in enumerate(bounds) if lo <= h0 + 1e-9 and h0 - 1e-9 <= hi]
        lo = max(bounds[k][0] for k in held)
        hi = min(bounds[k][1] for k in held)
        return min(hi, max(lo, sum(need[k] for k in held) / len(held)))

    def _foothold(self, i: int, h: float) -> tuple[float, float]:
        """The nearest point of leg ``i``'s workspace (the reference, then rings of it,
        eight directions each) where the foot reaches the ground from body height
        ``h`` (not too high: a step face, a rock; not too low: a hole); the reference
        position when there is none."""
        g = self.geometry
        radius = g.workspace_radius
        x0, y0 = self.x[i], self.y[i]
        points = [(0.0, 0.0)] + [(f * radius * math.cos(a * math.pi / 4),
                                  f * radius * math.sin(a * math.pi / 4))
                                 for f in (0.5, 1.0) for a in range(8)]
        points.sort(key=lambda p: math.hypot(p[0] - x0, p[1] - y0))
        for px, py in points:
            wx, wy = self._world(self.ref_u[i] + px, self.ref_v[i] + py)
            if g.z_down <= self.terrain.height(wx, wy) - h - self.ref_z[i] <= g.z_up:
                return px, py
        return 0.0, 0.0

    def _body_uv(self, x=None, y=None) -> tuple[list[float], list[float]]:
        x = self.x if x is None else x
        y = self.y if y is None else y
        return ([self.ref_u[i] + x[i] for i in range(6)],
                [self.ref_v[i] + y[i] for i in range(6)])

    def _loads(self, plane, active, us, vs, rs) -> list[float]:
        h, p, q = plane
        c = self.options.compliance
        return [(rs[i] - h - p * us[i] - q * vs[i]) / c if i in active else 0.0
                for i in range(6)]

    def _margin(self) -> float:
        us, vs = self._body_uv()
        feet = [(us[i], vs[i]) for i in range(6) if self.contact[i]]
        return stability_margin(feet) if feet else NO_SUPPORT_MARGIN

    # -- one slice ---------------------------------------------------------------

    def step(self, commands: dict[str, Any]) -> dict[str, Any]:
        o = self.options
        self._read(commands)
        was = self.contact
        old_pose = self.pose
        self.collision = [False] * 6
        self.fallen = False
        x, y, z = self._move_grounded(was)

        # which feet still carry after the grounded legs moved
        us, vs = self._body_uv(x, y)
        rs = [self.ground[i] - self.ref_z[i] - z[i] for i in range(6)]
        h, p, q = self.plane
        near = [i for i in range(6) if h + p * us[i] + q * vs[i] - rs[i] <= o.settle]
        carrying = [i for i in range(6) if was[i]]
        loaded = [i for i in carrying if self.load[i] * o.compliance > _TIE]
        found = self._equilibrium(near, near, us, vs, rs, loaded)
        if found is None or self._tipped(found, self.plane, carrying, us, vs):
            return self._fall(x, y, z, old_pose)
        plane, support = found
        for i in range(6):
            if was[i] and i not in support:     # lifted off: it swings from where it was
                x[i], y[i] = self.x[i], self.y[i]

        # the body follows the supporting feet, as far as obstacles let it
        if support:
            wanted = kabsch([(us[i], vs[i]) for i in support],
                            [self.anchor[i] for i in support], old_pose[2])
            self._move_body(wanted, support, us, vs, plane)
        self._swing(x, y, z, was, support, plane)

        # all feet: contacts, loads, height, pitch and roll
        us, vs = self._body_uv(x, y)
        feet, ground = list(self.anchor), list(self.ground)
        height = self.terrain.height
        for i in range(6):
            if i not in support:
                feet[i] = self._world(us[i], vs[i])
                ground[i] = height(*feet[i])
        rs = [ground[i] - self.ref_z[i] - z[i] for i in range(6)]
        h, p, q = plane
        active = [i for i in range(6) if i in support or rs[i] - h - p * us[i] - q * vs[i] > 0]
        loaded = [i for i in support if rs[i] - h - p * us[i] - q * vs[i] > _TIE]
        found = self._equilibrium(list(range(6)), active, us, vs, rs, loaded)
        if found is None or self._tipped(found, plane, support, us, vs):
            return self._fall(x, y, z, old_pose)
        plane, active = found
        if self._on_ground(plane):
            return self._fall(x, y, z, old_pose)
        self.x, self.y, self.z, self.plane = x, y, z, plane
        self.load = self._loads(plane, active, us, vs, rs)
        contact = [i in active for i in range(6)]
        for i in range(6):
            if was[i] and not contact[i]:
                self.steps[i] += 1
        self.contact, self.anchor, self.ground = contact, feet, ground
        self.margin = self._margin()
        return self._finish(old_pose)

    def _read(self, commands: dict[str, Any]) -> None:
        """New targets from the commands, clamped to the workspace; a motor with no
        (valid) command keeps its target."""
        g, last = self.geometry, self._last
        for i in range(6):
            command = commands.get(_TARGET_KEYS[i])
            if command is None or command is last[i] and isinstance(command, tuple):
                continue
            last[i] = command
            target = parse_target(command, 3)
            if target is not None:
                self.tx[i], self.ty[i], self.tz[i] = clamp_to_workspace(g, *target)

    def _move_grounded(self, was):
        """Grounded feet move toward their targets (along at stance speed, up or
        down); feet in the air only move up for now."""
        o = self.options
        x, y, z = self.x[:], self.y[:], self.z[:]
        for i in range(6):
            if was[i]:
                x[i], y[i] = _toward(x[i], y[i], self.tx[i], self.ty[i], o.stance_speed)
                z[i] = approach(z[i], self.tz[i], o.lift_speed, o.descent_speed)
            elif self.tz[i] > z[i]:
                z[i] = min(self.tz[i], z[i] + o.lift_speed)
        return x, y, z

    def _equilibrium(self, candidates, active, us, vs, rs, loaded):
        """:func:`equilibrium`, where a foot that does not carry (not in ``loaded``)
        and touches the plane of the others to within :data:`_TIE` carries nothing:
        such an exact tie (a foot set down just onto the ground, frequent on flat
        ground where heights are sums of the same gestures) leaves the spring
        equilibrium with no consistent support, which would read as a fall."""
        found = equilibrium(candidates, active, us, vs, rs, self.options.compliance)
        if found is None:
            eased = [r if i in loaded else r - _TIE for i, r in enumerate(rs)]
            found = equilibrium(candidates, active, us, vs, eased, self.options.compliance)
        return found

    def _tipped(self, found, before, carrying, us, vs) -> bool:
        """Tilting by more than ``tip_limit`` onto feet that did not carry is tipping
        over: the body came down onto them.  The weight shifting among feet that stay
        down is not, and neither is a foot that came down on ground higher than the
        others' and pressed its corner of the body up (the body rose there: it was
        lifted, not tipped)."""
        plane, support = found
        new = [i for i in support if i not in carrying]
        if not new or math.hypot(plane[1] - before[1], plane[2] - before[2]) \
                <= self.options.tip_limit:
            return False
        h, p, q = plane
        h0, p0, q0 = before
        return any(h + p * us[i] + q * vs[i] < h0 + p0 * us[i] + q0 * vs[i] for i in new)

    def _on_ground(self, plane) -> bool:
        """Whether the underside (its outline's corners and centre) is at or below the
        ground under it."""
        h, p, q = plane
        height = self.terrain.height
        if h - abs(p) * self.geometry.length - abs(q) * self.half_width > self.terrain.highest:
            return False
        return any(h + p * u + q * v <= height(*self._world(u, v)) for u, v in self._rim)

    def _move_body(self, wanted, support, us, vs, plane) -> None:
        """Move the pymunk body to pose ``wanted``, or as far toward it as it can go
        (:meth:`_blocked`: an obstacle, or ground higher than the underside); if it is
        stopped, the supporting feet slip to where it puts them."""
        old = self.pose
        self.pose = wanted
        self._place_body()
        if not self._blocked(plane):
            return
        lo, hi = 0.0, 1.0
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            self.pose = tuple(a + mid * (b - a) for a, b in zip(old, wanted))
            self._place_body()
            if self._blocked(plane):
                hi = mid
            else:
                lo = mid
        self.pose = tuple(a + lo * (b - a) for a, b in zip(old, wanted))
        self._place_body()
        self.bumps += 1
        anchors = list(self.anchor)
        for i in support:
            anchors[i] = self._world(us[i], vs[i])
            self.slip += math.dist(anchors[i], self.anchor[i])
        self.anchor = anchors

    def _blocked(self, plane) -> bool:
        """Whether the body where it is now overlaps an obstacle (a pymunk shape query
        against the walls) or its outline, tilted by ``plane``, is below the ground
        under it (the body runs into a step face or a rock)."""
        if self._walls and self.space.shape_query(self.shape):
            return True
        h, p, q = plane
        if h - abs(p) * self.geometry.length - abs(q) * self.half_width > self.terrain.highest:
            return False
        height = self.terrain.height
        return any(h + p * u + q * v < height(*self._world(u, v)) for u, v in self._rim)

    def _swing(self, x, y, z, was, support, plane) -> None:
        """Feet in the air move along at swing speed at their raised height, then
        down.  Each moves in the world from where it was (carried by the body and moved
        by its leg) and stops short of ground rising above it in its way."""
        o = self.options
        h, p, q = plane
        highest = self.terrain.highest
        g = self.geometry
        X, Y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        for i in range(6):
            if i in support:
                continue
            x1, y1 = _toward(x[i], y[i], self.tx[i], self.ty[i], o.swing_speed)
            u1, v1 = self.ref_u[i] + x1, self.ref_v[i] + y1
            foot = h + p * u1 + q * v1 + self.ref_z[i] + z[i]
            if foot < highest:
                stop = self._sweep(self.anchor[i], self._world(u1, v1), foot)
                if stop is not None:
                    self.collision[i] = True
                    self.collisions += 1
                    du, dv = stop[0] - X, stop[1] - Y
                    wanted = c * du + s * dv - self.ref_u[i], -s * du + c * dv - self.ref_v[i]
                    x1, y1, _ = clamp_to_workspace(g, *wanted, 0.0)
                    if (x1, y1) != wanted:   # the leg cannot give way: it holds the body back
                        X, Y = self._hold_back(support, c * (wanted[0] - x1) - s * (wanted[1] - y1),
                                               s * (wanted[0] - x1) + c * (wanted[1] - y1))
            x[i], y[i] = x1, y1
            if self.tz[i] < z[i] and not was[i]:    # a lifted-off foot has moved already
                z[i] = max(self.tz[i], z[i] - o.descent_speed)

    def _hold_back(self, support, dx: float, dy: float) -> tuple[float, float]:
        """Move the body by (dx, dy) in the world (a foot against rising ground at the
        end of its workspace stops it); the supporting feet slip with it."""
        X, Y, th = self.pose
        self.pose = X + dx, Y + dy, th
        self._place_body()
        anchors = list(self.anchor)
        for i in support:
            anchors[i] = anchors[i][0] + dx, anchors[i][1] + dy
        self.slip += math.hypot(dx, dy) * len(support)
        self.anchor = anchors
        return self.pose[0], self.pose[1]

    def _sweep(self, start, end, foot) -> tuple[float, float] | None:
        """The world path of a foot at height ``foot`` from ``start`` to ``end``: where
        the ground first rises above the foot (and above the ground it comes from), the
        point ``_BACKOFF`` short of it; None when the path is free."""
        height = self.terrain.height
        (x0, y0), (x1, y1) = start, end
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0.0:
            return None
        ground0 = height(x0, y0)
        n = max(1, math.ceil(length / _SWEEP_STEP))
        for k in range(1, n + 1):
            t = k / n
            ground = height(x0 + t * (x1 - x0), y0 + t * (y1 - y0))
            if ground > foot and ground > ground0:
                lo, hi = (k - 1) / n, t
                for _ in range(_BISECTIONS):      # the face between two samples
                    mid = 0.5 * (lo + hi)
                    ground = height(x0 + mid * (x1 - x0), y0 + mid * (y1 - y0))
                    if ground > foot and ground > ground0:
                        hi = mid
                    else:
                        lo = mid
                back = max(0.0, lo - _BACKOFF / length)
                return x0 + back * (x1 - x0), y0 + back * (y1 - y0)
        return None

    def _fall(self, x, y, z, old_pose) -> dict[str, Any]:
        """No support holds the body: count the fall, then set the robot down."""
        self.falls += 1
        self.fallen = True
        self.x, self.y, self.z = x, y, z
        self._set_down()
        self.margin = self._margin()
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
        reach = self.front + o.detector_range
        if h - abs(p) * reach - abs(q) * self.half_width - o.detector_drop > self.terrain.highest:
            return False, False
        height = self.terrain.height
        out = []
        n = max(1, math.ceil(o.detector_range / _SWEEP_STEP))
        for v in (self.half_width, -self.half_width):
            seen = False
            for k in range(n + 1):
                u = self.front + o.detector_range * k / n
                if height(*self._world(u, v)) > h + p * u + q * v - o.detector_drop:
                    seen = True
                    break
            out.append(seen)
        return out[0], out[1]

    def _sensors(self) -> dict[str, Any]:
        values: list[Any] = []
        for i in range(6):
            values += (self.x[i], self.y[i], self.z[i], self.contact[i], self.load[i],
                       self.collision[i], self.ref_u[i], self.ref_v[i], self.ref_z[i])
        _, p, q = self.plane
        left, right = self._whiskers()
        X, Y, th = self.pose
        values += (*self._constants, math.atan(p), math.atan(q), left, right, self.odometry,
                   th, X, Y, self.fallen, self.margin)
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
            "bumps": self.bumps,
            "slip": self.slip,
            "robot": self.geometry.name,
            "terrain": self.terrain.name,
        }


def _rim(outline) -> list[tuple[float, float]]:
    """Points along the body's outline (at most ``_RIM_STEP`` apart) and its centre:
    where the underside is checked against the ground."""
    points = [(0.0, 0.0)]
    for (u0, v0), (u1, v1) in zip(outline, outline[1:] + outline[:1]):
        n = max(1, math.ceil(math.hypot(u1 - u0, v1 - v0) / _RIM_STEP))
        points += [(u0 + k / n * (u1 - u0), v0 + k / n * (v1 - v0)) for k in range(n)]
    return points


def _toward(x: float, y: float, tx: float, ty: float, speed: float) -> tuple[float, float]:
    """(x, y) moved toward (tx, ty) along a straight line by at most ``speed``."""
    dx, dy = tx - x, ty - y
    d = math.hypot(dx, dy)
    if d <= speed:
        return tx, ty
    return x + dx * speed / d, y + dy * speed / d


def create(**options: Any) -> Argos:
    """A new Argos simulator; ``options`` are the fields of :class:`ArgosOptions` (text
    from the command line is converted to the field's kind); OptionError for an
    unknown option or a value out of its range."""
    return Argos(parse(ArgosOptions, options, "argos option"))
