"""The geometry of a six-legged robot with 3-DOF legs, as data: Argos and a spider.

A robot is given to the :mod:`sim2d.argos` simulator by name (``--option robot=argos``
or ``robot=spider``); everything the simulator knows of its shape is a
:class:`Geometry`: the mounting of each leg (its hip on the body and the direction
its coxa points), the lengths of its three segments (coxa, femur, tibia) and their
joint limits, the body outline, and the reference posture (Definition 3.18): one
reference position per foot, "in the center of their workspaces" (Figure 3.1).

Each leg's workspace is restricted to a vertical cylinder: a circle of
``workspace_radius`` around its reference position in the X-Y plane (Figure 3.10)
and heights from ``z_down`` to ``z_up`` relative to the reference height.  The
circle is what makes Rule 3.1 (never lift two neighbours) sufficient for stability:
"even in the worst case (segment 'B' tangent to the two restricted workspaces) the
center of gravity is inside (or on the border of) the support polygon" (Figure 3.10
caption).  :func:`worst_case_radius` computes that bound from the reference
positions; each robot's radius is just under it.  :func:`inverse_kinematics` gives
the joint angles of a foot position; the tests check that the whole restricted
workspace of both robots is reachable within the joint limits, so a foot target
inside it is always a posture the leg can take.

Body frame: u forward along the body axis, v to the left, z up, origin at the body
centre on its underside (the plane whose height and slope the simulator solves for);
the centre of gravity is at the origin.  Units are centimetres, as in Figure 3.1.
Legs are numbered as in Figure 3.4 (1, 2 front; odd on the left); the circuit of
neighbours is that of :mod:`sim2d.legs`.

Argos (Figure 3.1; section 1.2: six 3-DOF legs, "total length about 1 m").  The
figure's drawing is lost; its caption keeps the measures 40, 40, 40, 20, 35, 35 (cm),
read here as: reference feet 40 apart along X (front, middle, rear rows at
u = +40, 0, -40), 35 either side of the axis (v = +-35), and the underside 20 above
the feet (reference z = -20); the third 40 is not used.  A leg can raise its foot 15
above the reference height (section 3.7.2: the 20 cm step is "5 cm larger that the
height a leg can be raised from the reference position"), so ``z_up`` = 15.  The
segment lengths and joint limits are not given in the text: they are chosen so the
restricted workspace is reachable (hips on the body's sides, 15 from the axis).
Figure 3.10's worst case: with leg 1 lifted, the support edge from leg 2 to leg 3
must keep the centre of gravity inside; that edge's distance from the centre is
about 17.4, so the radius is 17 (and adjacent circles, 40 apart, do not overlap).

Spider (Figure 3.21: "a spider-like six-legged robot"; no measures are given): a
round body of radius 12 with the hips on its rim every 60 degrees (legs 1 and 2 at
+-30 degrees from the axis, 3 and 4 at +-90, 5 and 6 at +-150), long legs with the
reference feet 50 from the centre on the hips' rays and the underside 15 above them.
The worst case of Figure 3.10 (leg 1 lifted, edge from leg 2 to leg 3, 120 degrees
apart) is 25 from the centre; the radius is 24.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim2d.legs import CIRCUIT, LEFT, LEGS, neighbours
from sim2d.stability import stability_margin

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Leg:
    """One 3-DOF leg: a coxa turning about a vertical axis at the hip, then a femur and
    a tibia turning about horizontal axes (knee up)."""

    number: int
    hip: tuple[float, float]
    """Body-frame (u, v) of the coxa's vertical axis, on the underside's plane."""
    mount: float
    """Direction of the coxa at yaw 0 (radians from the body axis, counter-clockwise)."""
    coxa: float
    femur: float
    tibia: float
    yaw_limits: tuple[float, float]
    """Coxa yaw relative to ``mount`` (radians)."""
    femur_limits: tuple[float, float]
    """Femur elevation above the horizontal (radians, up +)."""
    knee_limits: tuple[float, float]
    """Inner angle between femur and tibia (radians; pi is straight)."""
    reference: Vec3
    """The foot's reference position (u, v, z) in the body frame (Figure 3.1)."""


@dataclass(frozen=True)
class Geometry:
    """A robot's shape: its legs, body outline, workspaces and reference posture."""

    name: str
    legs: tuple[Leg, ...]
    outline: tuple[tuple[float, float], ...]
    """The body's outline in the X-Y plane (body frame, counter-clockwise): the shape
    obstacles stop."""
    workspace_radius: float
    """Radius of each foot's workspace circle around its reference position (Figure 3.10)."""
    z_down: float
    """Lowest foot height relative to the reference height (negative)."""
    z_up: float
    """Highest foot height relative to the reference height."""
    source: str

    @property
    def clearance(self) -> float:
        """Height of the underside over flat ground in the reference posture."""
        return -self.legs[0].reference[2]

    @property
    def length(self) -> float:
        us = [u for u, _ in self.outline]
        return max(us) - min(us)


def inverse_kinematics(leg: Leg, foot: Vec3) -> tuple[float, float, float] | None:
    """Joint angles (yaw, femur, knee) that put the foot at body-frame ``foot`` (knee
    up), or None when the segments cannot reach it."""
    u, v, z = foot
    du, dv = u - leg.hip[0], v - leg.hip[1]
    yaw = math.remainder(math.atan2(dv, du) - leg.mount, math.tau)
    r = math.hypot(du, dv) - leg.coxa
    d = math.hypot(r, z)
    f, t = leg.femur, leg.tibia
    if d > f + t or d < abs(f - t) or d == 0.0:
        return None
    knee = math.acos(max(-1.0, min(1.0, (f * f + t * t - d * d) / (2 * f * t))))
    femur = math.atan2(z, r) + math.acos(max(-1.0, min(1.0, (f * f + d * d - t * t) / (2 * f * d))))
    return yaw, femur, knee


def forward_kinematics(leg: Leg, angles: tuple[float, float, float]) -> Vec3:
    """The body-frame foot position of joint ``angles`` (the inverse of
    :func:`inverse_kinematics`)."""
    yaw, femur, knee = angles
    heading = leg.mount + yaw
    tibia = femur - (math.pi - knee)           # the tibia's elevation
    r = leg.coxa + leg.femur * math.cos(femur) + leg.tibia * math.cos(tibia)
    z = leg.femur * math.sin(femur) + leg.tibia * math.sin(tibia)
    return leg.hip[0] + r * math.cos(heading), leg.hip[1] + r * math.sin(heading), z


def within_limits(leg: Leg, angles: tuple[float, float, float]) -> bool:
    return all(lo <= a <= hi for a, (lo, hi) in
               zip(angles, (leg.yaw_limits, leg.femur_limits, leg.knee_limits)))


def clamp_to_workspace(geometry: Geometry, x: float, y: float, z: float) -> Vec3:
    """A foot target relative to its reference position, clamped to the workspace: the
    horizontal part projected onto the circle of ``workspace_radius`` (Figure 3.10),
    the height to [``z_down``, ``z_up``]."""
    radius = geometry.workspace_radius
    d = math.hypot(x, y)
    if d > radius:
        x, y = x * radius / d, y * radius / d
    return x, y, min(geometry.z_up, max(geometry.z_down, z))


def worst_case_radius(geometry: Geometry) -> float:
    """Figure 3.10's bound on the workspace radius: the smallest distance from the
    centre of gravity to a support edge between the two neighbours of a lifted leg
    (those legs' feet anywhere in circles of this radius keep the COG inside or on
    the border of the support polygon), and half the distance between neighbouring
    reference positions (the circles do not overlap)."""
    ref = {leg.number: leg.reference[:2] for leg in geometry.legs}
    out = math.inf
    for number in LEGS:
        a, b = (ref[n] for n in neighbours(number))
        out = min(out, _line_distance((0.0, 0.0), a, b))
    for k, number in enumerate(CIRCUIT):
        a, b = ref[number], ref[CIRCUIT[(k + 1) % len(CIRCUIT)]]
        out = min(out, 0.5 * math.dist(a, b))
    return out


def _line_distance(p, a, b) -> float:
    (px, py), (ax, ay), (bx, by) = p, a, b
    return abs((bx - ax) * (py - ay) - (by - ay) * (px - ax)) / math.hypot(bx - ax, by - ay)


def reference_margin(geometry: Geometry) -> float:
    """The stability margin of the reference posture (all six feet down)."""
    return stability_margin([leg.reference[:2] for leg in geometry.legs])


def _argos() -> Geometry:
    rows = {1: 40.0, 2: 40.0, 3: 0.0, 4: 0.0, 5: -40.0, 6: -40.0}
    deg = math.radians
    legs = []
    for number in LEGS:
        side = 1.0 if number in LEFT else -1.0
        legs.append(Leg(number, hip=(rows[number], 15.0 * side), mount=side * math.pi / 2,
                        coxa=5.0, femur=25.0, tibia=28.0,
                        yaw_limits=(deg(-65), deg(65)), femur_limits=(deg(-60), deg(90)),
                        knee_limits=(deg(5), deg(175)),
                        reference=(rows[number], 35.0 * side, -20.0)))
    return Geometry("argos", tuple(legs),
                    outline=((50.0, -15.0), (50.0, 15.0), (-50.0, 15.0), (-50.0, -15.0)),
                    workspace_radius=17.0, z_down=-20.0, z_up=15.0,
                    source="Figure 3.1, Figure 3.10, sections 1.2 and 3.7.2")


def _spider() -> Geometry:
    angles = {1: 30.0, 2: -30.0, 3: 90.0, 4: -90.0, 5: 150.0, 6: -150.0}
    deg = math.radians
    legs = []
    for number in LEGS:
        a = deg(angles[number])
        c, s = math.cos(a), math.sin(a)
        legs.append(Leg(number, hip=(12.0 * c, 12.0 * s), mount=a,
                        coxa=6.0, femur=34.0, tibia=40.0,
                        yaw_limits=(deg(-50), deg(50)), femur_limits=(deg(-60), deg(120)),
                        knee_limits=(deg(5), deg(175)),
                        reference=(50.0 * c, 50.0 * s, -15.0)))
    outline = tuple((12.0 * math.cos(deg(a)), 12.0 * math.sin(deg(a)))
                    for a in range(0, 360, 30))
    return Geometry("spider", tuple(legs), outline=outline, workspace_radius=24.0,
                    z_down=-20.0, z_up=12.0, source="Figure 3.21, Figure 3.10")


ROBOTS: dict[str, Geometry] = {g.name: g for g in (_argos(), _spider())}
"""The robots the simulator knows by name (``--option robot=NAME``)."""
