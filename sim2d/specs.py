"""The sensors and motors of the built-in robots: what ``robot none``, ``robot cart``,
``robot genghis`` and ``robot argos`` let a program read and write.

The checker needs only these, so they are kept apart from the simulators
(:mod:`sim2d.none`, :mod:`sim2d.cart`, :mod:`sim2d.genghis`, :mod:`sim2d.argos`): checking a program
imports neither numpy nor pymunk.
"""
from __future__ import annotations

from sim2d.legs import LEGS
from sim2d.robot import RobotSpec, Signal

SLICE_SECONDS = 0.1
"""One slice of either simulator (seconds)."""
CART_WHEELS = (1, 2)
GENGHIS_WHISKERS = (1, 2)

NONE = RobotSpec("none", doc="No robot: no sensors and no motors; log output only.")

CART = RobotSpec(
    "cart",
    sensors=(
        Signal("position", "float", doc="Distance from the start line (m)."),
        Signal("velocity", "float", doc="Speed along the line (m/s), wheels included."),
        Signal("bumper", "bool", doc="True while touching the wall at `length`."),
        Signal("wheel", "float", field="speed", indices=CART_WHEELS, doc="Wheel speed (m/s)."),
    ),
    motors=(
        Signal("force", "float", doc="Force on the body (N); mass is 1 kg."),
        Signal("wheel", "float", field="target", indices=CART_WHEELS,
               doc="Target wheel speed (m/s), approached at `wheel_rate` m/s per slice."),
        Signal("led", "bool", doc="A lamp on top; the summary counts slices it was on."),
    ),
    slice_seconds=SLICE_SECONDS,
    doc="A point of mass on a line with a wall at `length` (default 10 m).",
)

GENGHIS = RobotSpec(
    "genghis",
    sensors=(
        Signal("leg", "float", field="x", indices=LEGS,
               doc="Foot advance along the body axis relative to its hip (units, forward +)."),
        Signal("leg", "float", field="z", indices=LEGS,
               doc="Foot height relative to the body's underside (units, up +; "
                   "about -80 on the ground at nominal height)."),
        Signal("leg", "bool", field="contact", indices=LEGS,
               doc="The foot is on the ground and carries weight."),
        Signal("leg", "float", field="load", indices=LEGS,
               doc="Share of the body weight on this foot (0..1; 0 in the air)."),
        Signal("leg", "bool", field="collision", indices=LEGS,
               doc="This slice the foot, moving in the air, hit an obstacle or step edge "
                   "and stopped there."),
        Signal("pitch", "float", doc="Inclinometer: body pitch (radians, nose up +)."),
        Signal("roll", "float", doc="Body roll (radians, left side up +)."),
        Signal("whisker", "bool", indices=GENGHIS_WHISKERS,
               doc="Front whisker (1 left, 2 right) touches ground or an obstacle ahead."),
        Signal("odometry", "float",
               doc="Distance the body centre travelled along its heading (units, signed)."),
        Signal("heading", "float", doc="Body heading (radians, counter-clockwise +, "
                                       "not wrapped; 0 at reset)."),
        Signal("belly", "bool", doc="The body's underside rests on the ground, or its "
                                    "front or rear edge bumped into a step or obstacle."),
        Signal("fallen", "bool", doc="The robot fell this slice (and was set down again)."),
        Signal("stability_margin", "float",
               doc="Signed distance of the centre of gravity to the support polygon's "
                   "boundary (units; negative outside; -1000 with no foot down)."),
    ),
    motors=(
        Signal("leg", "vec2", field="target", indices=LEGS,
               doc="Target (x, z) of the foot, clamped to the workspace (x in [-50, 50], "
                   "z in [-120, 0]) and reached under speed limits: up and along 100 "
                   "per slice, down 8 per slice (5 slices from z = -40 to the ground)."),
    ),
    slice_seconds=SLICE_SECONDS,
    doc="Genghis II: six 2-DOF legs (1, 2 front, odd left; circuit 1 2 4 6 5 3), a "
        "rigid body moved only by its grounded feet; terrains flat, abrupt, step, hole, "
        "obstacle.",
)

ARGOS_WHISKERS = (1, 2)

ARGOS = RobotSpec(
    "argos",
    sensors=(
        Signal("leg", "float", field="x", indices=LEGS,
               doc="Foot position along the body axis relative to its reference position "
                   "(cm, forward +)."),
        Signal("leg", "float", field="y", indices=LEGS,
               doc="Foot position across the body relative to its reference position "
                   "(cm, left +)."),
        Signal("leg", "float", field="z", indices=LEGS,
               doc="Foot height relative to its reference position (cm, up +; 0 on flat "
                   "ground in the reference posture)."),
        Signal("leg", "bool", field="contact", indices=LEGS,
               doc="The foot is on the ground and carries weight."),
        Signal("leg", "float", field="load", indices=LEGS,
               doc="Share of the body weight on this foot (0..1; 0 in the air)."),
        Signal("leg", "bool", field="collision", indices=LEGS,
               doc="This slice the foot, moving in the air, ran into ground rising above "
                   "it (a step face, a rock, an obstacle) and stopped there."),
        Signal("leg", "float", field="ref_x", indices=LEGS,
               doc="Constant: the reference position's x in the body frame (cm from the "
                   "centre of gravity, forward +)."),
        Signal("leg", "float", field="ref_y", indices=LEGS,
               doc="Constant: the reference position's y in the body frame (cm, left +)."),
        Signal("leg", "float", field="ref_z", indices=LEGS,
               doc="Constant: the reference position's z relative to the body's underside "
                   "(cm, negative)."),
        Signal("workspace_radius", "float",
               doc="Constant: radius of each foot's workspace circle around its reference "
                   "position (cm, Figure 3.10)."),
        Signal("workspace_z_min", "float",
               doc="Constant: lowest foot height relative to the reference (cm)."),
        Signal("workspace_z_max", "float",
               doc="Constant: highest foot height relative to the reference (cm)."),
        Signal("pitch", "float", doc="Inclinometer: body pitch (radians, nose up +)."),
        Signal("roll", "float", doc="Inclinometer: body roll (radians, left side up +)."),
        Signal("whisker", "bool", indices=ARGOS_WHISKERS,
               doc="Front obstacle detector (1 left, 2 right): ground or an obstacle ahead "
                   "rises above the detector's beam."),
        Signal("odometry", "float",
               doc="Distance the body centre travelled along its heading (cm, signed)."),
        Signal("heading", "float", doc="Body heading (radians, counter-clockwise +, not "
                                       "wrapped; 0 at reset)."),
        Signal("position_x", "float", doc="World x of the body centre (cm; 0 at reset)."),
        Signal("position_y", "float", doc="World y of the body centre (cm; 0 at reset)."),
        Signal("fallen", "bool", doc="The robot fell this slice (and was set down again)."),
        Signal("stability_margin", "float",
               doc="Signed distance of the centre of gravity to the support polygon's "
                   "boundary (cm; negative outside; -1000 with no foot down)."),
    ),
    motors=(
        Signal("leg", "vec3", field="target", indices=LEGS,
               doc="Target (x, y, z) of the foot relative to its reference position in the "
                   "body frame, clamped to the workspace (the circle of workspace_radius, "
                   "z in [workspace_z_min, workspace_z_max]) and reached under speed "
                   "limits (along, up, down per slice)."),
    ),
    slice_seconds=SLICE_SECONDS,
    doc="Argos: six 3-DOF legs (1, 2 front, odd left), geometry by name (robot=argos or "
        "spider); a rigid body moved only by its grounded feet; terrains flat, slope, step, "
        "hole, rocks, abrupt, obstacle.",
)

BUILT_IN = {spec.name: spec for spec in (NONE, CART, GENGHIS, ARGOS)}
