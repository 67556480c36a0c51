"""Leg layout and leg kinematics of a six-legged robot with 2-DOF legs (Genghis II).

Legs are numbered as in the dissertation's Figure 3.4: 1 and 2 front, 3 and 4
middle, 5 and 6 rear; odd legs on the left, even legs on the right (legs 1, 3, 5
climb the obstacle at the left in Figure 3.25).  Neighbours follow the clockwise
circuit 1, 2, 4, 6, 5, 3 (Rule 3.1); the tripods are (1, 4, 5) and (2, 3, 6).

Each leg has two degrees of freedom, as Genghis II's (section 3.7.2): ``x``, the
foot's advance along the body's longitudinal axis relative to its hip (forward
positive), and ``z``, the foot's height relative to the body's underside (up
positive, so a foot on the ground under a body at height 80 has z = -80).  A leg
moves toward its target under speed limits, in the order the dissertation's step
uses: up first, then horizontally, then down.
"""
from __future__ import annotations

import math
from typing import Any

LEGS = (1, 2, 3, 4, 5, 6)
CIRCUIT = (1, 2, 4, 6, 5, 3)
"""Figure 3.4: the clockwise circuit around the body."""
LEFT = (1, 3, 5)
RIGHT = (2, 4, 6)
TRIPODS = (frozenset({1, 4, 5}), frozenset({2, 3, 6}))
"""The two tripods; neither holds two neighbours."""
ROWS = ("front", "middle", "rear")
"""Where legs 1-2, 3-4 and 5-6 stand along the body."""


def leg_name(leg: int) -> str:
    """Where ``leg`` stands on the body, as the dissertation's diagram of the robot
    (Figure 6.9) shows it: ``"left front"`` for leg 1, ``"right rear"`` for leg 6."""
    if leg not in LEGS:
        raise ValueError(f"legs are numbered 1 to 6, got {leg!r}")
    return f"{'left' if leg in LEFT else 'right'} {ROWS[(leg - 1) // 2]}"


def neighbours(leg: int) -> tuple[int, int]:
    """The two legs next to ``leg`` on the circuit (Rule 3.1)."""
    k = CIRCUIT.index(leg)
    return CIRCUIT[k - 1], CIRCUIT[(k + 1) % len(CIRCUIT)]


def hip_layout(hip_spacing: float, foot_offset: float) -> list[tuple[float, float]]:
    """Body-frame (longitudinal, lateral) position of each leg's foot at x = 0:
    rows at +hip_spacing, 0, -hip_spacing; left feet at +foot_offset."""
    rows = {1: hip_spacing, 2: hip_spacing, 3: 0.0, 4: 0.0, 5: -hip_spacing, 6: -hip_spacing}
    return [(rows[leg], foot_offset if leg in LEFT else -foot_offset) for leg in LEGS]


def approach(value: float, target: float, up: float, down: float) -> float:
    """``value`` moved toward ``target`` by at most ``up`` (increasing) or ``down``."""
    if target > value:
        return min(target, value + up)
    return max(target, value - down)


def travel(old_pose, pose) -> float:
    """How far a body moved from planar pose ``old_pose`` to ``pose`` (x, y, heading)
    along its heading, signed: the odometry of one slice, measured along the mean
    of the two headings."""
    mid = 0.5 * (pose[2] + old_pose[2])
    return (pose[0] - old_pose[0]) * math.cos(mid) + (pose[1] - old_pose[1]) * math.sin(mid)


def clamp(value: float, lo: float, hi: float) -> float:
    return lo if value < lo else hi if value > hi else value


def parse_target(value: Any, size: int = 2) -> tuple[float, ...] | None:
    """A vector motor command of ``size`` components (a :class:`pcbl.core.values.Vec`
    or any sequence: Genghis's (x, z), Argos's (x, y, z)) as finite floats, or None
    when it is not one."""
    if isinstance(value, tuple) and len(value) == size:
        for v in value:             # floats already (a Vec's are): ``float`` keeps them
            if v.__class__ is not float or not -math.inf < v < math.inf:
                break
        else:
            return tuple(value)
    try:
        if len(value) != size:
            return None
        parts = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        return None
    return parts if all(math.isfinite(v) for v in parts) else None
