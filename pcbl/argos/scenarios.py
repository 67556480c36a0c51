"""Named scenarios of the Argos controller: the situations of the dissertation's
results (section 3.7.2, Figures 3.19-3.21) and of its terrain adaptation and path
planning (sections 3.5 and 3.7.1), each a run with a check (``pcbl run
controllers/argos/argos.pcbl --sim argos --scenario NAME``, ``pcbl scenarios``).

Every scenario runs 20 seeds (0-19) from random postures (feet anywhere in their
workspace circles), so that the seeds differ where the ground does not:

``step-climb``         Figure 3.19: a step 20 cm high, 5 cm more than a leg reaches
                       from the reference posture, climbed in 90 % of the seeds.
``heading-sequence``   Figure 3.20: straight, turn in place, straight, an arc of
                       150 cm, straight; the arc's walked radius within 10 %.
``random-headings``    Figure 3.21, on the spider: a random (r, alpha) every 5-15 s
                       drawn from the seed; every judged arc within 10 %.
``settle-step``        released with one foot on a block 20 cm high, no walking
                       (layers up to terrain): every foot down, the body no more
                       tilted than its footholds, room in every workspace, at rest.
``settle-hole``        the same with one foot over a hole 25 cm deep (5 cm more than
                       a leg reaches down) and wider than its workspace: the body
                       descends until the foot stands at the bottom.
``abrupt``             random cell heights: walking on without a fall.
``slope``              a slope rising 30 cm: walking up it without a fall.
``obstacle-too-high``  a wall 60 cm high ahead (over the body's clearance): path
                       planning turns the robot away from it (section 3.7.1).
``cliff``              a drop out of the legs' reach ahead: the same.

Every scenario also asks for no fall and a positive stability margin at every
slice (the issue's target; Rule 3.1 with the workspace circles of Figure 3.10).

A frame is the sensors and the simulator's ground truth, which the controller never
sees: the body's pose and height, where each foot is in the world and the ground
under it.  The machinery (commands, criteria, the run loop, the report) is
:mod:`pcbl.scenarios`; the heading error is :mod:`pcbl.trajectory`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pcbl import scenarios as _shared
from pcbl import trajectory
from pcbl.core.values import Vec
from pcbl.scenarios import (LEGS, Command, Criterion, Robot, Run, Scenario, all_feet_down,
                            contact, foot_on, no_falls, walks)
from sim2d.stability import support_plane

__all__ = ["SCENARIOS", "Frame", "climbed", "get", "heading_commands", "heading_error",
           "heading_segments"]

# -- the recorded run ---------------------------------------------------------------


@dataclass(frozen=True)
class Frame(_shared.Frame):
    """One slice of a run (:class:`pcbl.scenarios.Frame`), and where the feet are."""

    feet: tuple[tuple[float, float], ...] = ()
    """World (x, y) of each foot (legs 1..6)."""
    command: tuple[float, float] | None = None
    """The heading command (r, alpha) in force: HeadingControl's input, whoever sent
    it (a host, the scenario, the path planner); None without the heading layer."""

    @property
    def support(self) -> tuple[bool, ...]:
        """Whether each foot supports (is on the ground and carries)."""
        return tuple(contact(self, leg) for leg in LEGS)

    @property
    def margin(self) -> float:
        return self.sensors["stability_margin"]


def _frame(session) -> Frame:
    # the Argos simulator's state; these scenarios run on it only (Scenario.sim)
    robot = session.robot
    x, y, heading = robot.pose
    command = session.input("HeadingControl", "command") \
        if "HeadingControl" in session.program.instances else None
    return Frame(session.sensors, x, y, heading, robot.plane[0], tuple(robot.ground),
                 feet=tuple(robot.anchor), command=command and tuple(command))


def commands_in_force(run: Run) -> list[tuple[int, float, float, bool]]:
    """Every change of the heading command in force (:attr:`Frame.command`) after
    the start: (frame, r, alpha, whether the scenario gave it); the others come from
    the controller itself (its path planner)."""
    given = {k for k, c in run.given if (c.instance, c.port) == ("HeadingControl", "command")}
    changes = []
    for k in range(1, len(run.frames)):
        now, before = run.frames[k].command, run.frames[k - 1].command
        if now is not None and now != before:
            # a command given after slice j is delivered in slice j + 1, seen in frame j + 2
            changes.append((k, now[0], now[1], bool({k - 1, k - 2} & given)))
    return changes


def heading_commands(run: Run) -> list[tuple[int, float, float]]:
    """The heading commands of a run as :func:`pcbl.trajectory.segments` takes them:
    (slice, r, alpha), straight ahead from slice 0 first (the controller's
    InitialHeading), then every command given to ``HeadingControl.command``."""
    given = [(k, float(c.value[0]), float(c.value[1])) for k, c in run.given
             if (c.instance, c.port) == ("HeadingControl", "command")]
    return [(0, trajectory.STRAIGHT, 0.0), *given]


def heading_segments(run: Run) -> list[trajectory.Segment]:
    """:func:`pcbl.trajectory.segments` of the run's body track."""
    poses = [(f.x, f.y, f.heading) for f in run.frames]
    return trajectory.segments(poses, heading_commands(run))


def heading_error(run: Run) -> dict[str, Any]:
    """:func:`pcbl.trajectory.heading_error` of the run (``--json``)."""
    return trajectory.heading_error(heading_segments(run))


def climbed(run: Run) -> bool:
    """Whether the robot climbed the step of its terrain (as tests/test_argos_terrain.py
    defines it): at some slice the body centre is over the step's top with the
    underside above the top, and at the end it is beyond the far edge."""
    o = run.session.robot.options
    end = o.feature_at + o.feature_length
    on_top = any(o.feature_at <= f.x <= end and f.height > o.step_height for f in run.frames)
    return on_top and run.frames[-1].x > end


def _run_json(run: Run) -> dict[str, Any]:
    """The per-run fields of ``--json``."""
    s = run.summary
    out = {"seed": run.seed, "falls": s["falls"], "distance": round(s["distance"], 3),
           "min_stability_margin": round(s["min_stability_margin"], 3),
           "x": round(s["x"], 3), "y": round(s["y"], 3), "heading": round(s["heading"], 4),
           "height": round(s["height"], 3), "collisions": s["collisions"],
           "bumps": s["bumps"]}
    if run.given:
        out["heading_error"] = heading_error(run)
    if run.session.robot.options.terrain == "step":
        out["climbed"] = climbed(run)
    return out


ARGOS = Robot("argos", _frame, _run_json)


def _argos(*args: Any, **options: Any) -> Scenario:
    return Scenario(*args, robot=ARGOS, seeds=SEEDS, **options)


# -- criteria -----------------------------------------------------------------------


def stable() -> Criterion:
    """The stability margin positive at every slice (from the reset on)."""
    def measure(run: Run) -> tuple[Any, bool]:
        least = min(f.margin for f in run.frames)
        return round(least, 2), least > 0.0
    return Criterion("least stability margin", "> 0", measure)


def climbs(share: float) -> Criterion:
    def measure(run: Run) -> tuple[Any, bool]:
        done = climbed(run)
        return done, done
    return Criterion("climbed the step", f"true on {share:.0%} of the seeds", measure, share)


def follows_arcs(tolerance: float) -> Criterion:
    """Every judged arc within ``tolerance`` of its radius, and one at least
    (:func:`pcbl.scenarios.follows_arcs`)."""
    return _shared.follows_arcs(heading_segments, tolerance, need_arc=True)


def foothold_tilt(frame: Frame) -> tuple[float, float]:
    """Pitch and roll (radians) of the plane fitted (least squares) to the ground
    under the feet, in the body frame: how tilted a body parallel to its footholds
    is."""
    s = frame.sensors
    us = [s[f"leg[{leg}].ref_x"] + s[f"leg[{leg}].x"] for leg in LEGS]
    vs = [s[f"leg[{leg}].ref_y"] + s[f"leg[{leg}].y"] for leg in LEGS]
    _, p, q = support_plane(range(6), us, vs, frame.ground, 0.0)
    return math.atan(p), math.atan(q)


def level(margin: float = 0.02) -> Criterion:
    """The body no more tilted than its footholds (:func:`pcbl.scenarios.level`,
    section 3.5.1)."""
    return _shared.level(lambda run: foothold_tilt(run.frames[-1]), margin)


def room(margin: float) -> Criterion:
    """At the end every foot is at least ``margin`` inside the heights of its
    workspace (section 3.5.1, extreme situations: the body moves so that a leg at an
    extreme of its workspace can reach further)."""
    def measure(run: Run) -> tuple[Any, bool]:
        s = run.frames[-1].sensors
        least = min(min(s[f"leg[{leg}].z"] - s["workspace_z_min"],
                        s["workspace_z_max"] - s[f"leg[{leg}].z"]) for leg in LEGS)
        return round(least, 2), least >= margin
    return Criterion("least room of a foot to its workspace's heights", f">= {margin:g}",
                     measure)


STILL = 0.1
"""A foot that moved less than this (cm, 1 mm) in every axis has not moved."""


def at_rest(slices: int = 20) -> Criterion:
    """No foot moved ``STILL`` in any axis in the last ``slices`` slices
    (:func:`pcbl.scenarios.at_rest`)."""
    return _shared.at_rest(STILL, "xyz", slices)


def escapes(turn: float, away: float) -> Criterion:
    """Path planning's escape from the feature ahead (a wall, a cliff at world x
    ``feature_at``): the body centre never gets past its edge, the heading at the
    end differs from the heading at the nearest approach by at least ``turn``
    radians, and the body ends at least ``away`` further from the edge than at its
    nearest approach."""
    def measure(run: Run) -> tuple[Any, bool]:
        edge = run.session.robot.options.feature_at
        nearest = max(range(len(run.frames)), key=lambda k: run.frames[k].x)
        closest, last = run.frames[nearest], run.frames[-1]
        turned = abs(last.heading - closest.heading)
        back = closest.x - last.x
        value = {"nearest": round(edge - closest.x, 1), "turned_deg": round(math.degrees(turned), 1),
                 "away": round(back, 1)}
        return value, closest.x < edge and turned >= turn and back >= away
    return Criterion("escape (cm before the edge at the nearest, degrees turned, cm walked away)",
                     f"nearest > 0, turned >= {math.degrees(turn):.0f}, away >= {away:g}",
                     measure)


# -- commands -----------------------------------------------------------------------


def _heading(slice_: int, r: float, alpha: float = 0.0) -> Command:
    return Command(slice_, "HeadingControl", "command", Vec(float(r), float(alpha)))


RANDOM_EVERY = (50, 150)
"""Slices between random heading commands: every 5 to 15 s."""
RANDOM_RADIUS = (100.0, 300.0)
"""|r| of a random arc (cm): the radii the heading layer's tests walk, 1-3 times the
spider's leg span."""
RANDOM_CRAB = 0.5
"""Largest |alpha| of a random straight line or arc (radians)."""


def random_headings(seed: int, slices: int) -> tuple[Command, ...]:
    """Figure 3.21's heading commands generated at random, drawn from ``seed``: after
    each interval of ``RANDOM_EVERY`` slices, straight ahead (a quarter of the
    draws), a turn in place (a quarter, either way) or an arc (half, either way,
    radius in ``RANDOM_RADIUS``), straight lines and arcs with a crab angle up to
    ``RANDOM_CRAB``."""
    rng = np.random.default_rng(seed)
    out = []
    k = int(rng.integers(*RANDOM_EVERY, endpoint=True))
    while k < slices:
        kind = rng.choice(("straight", "turn", "arc"), p=(0.25, 0.25, 0.5))
        sense = 1.0 if rng.random() < 0.5 else -1.0
        if kind == "turn":      # r = 0 turns counter-clockwise, a tiny negative r clockwise
            out.append(_heading(k, 0.0 if sense > 0 else -0.001))
        else:
            r = trajectory.STRAIGHT if kind == "straight" else sense * rng.uniform(*RANDOM_RADIUS)
            out.append(_heading(k, r, rng.uniform(-RANDOM_CRAB, RANDOM_CRAB)))
        k += int(rng.integers(*RANDOM_EVERY, endpoint=True))
    return tuple(out)


# -- scenarios ----------------------------------------------------------------------


SEEDS = tuple(range(20))
STEP = 20.0
"""Figure 3.19's step: "5 cm larger than the height a leg can be raised from the
reference position" (the Argos raises a foot 15)."""
HOLE = 25.0
"""The settling hole: 5 cm deeper than a foot reaches below the ground from the
reference posture (20), within reach once the body descends."""
ARC = 150.0
"""Figure 3.20's arc (cm)."""
FEATURE = 150.0
"""World x of the wall and of the cliff edge: some 100 slices of walking away."""

_WALK = {"posture": "random"}
_ONE_FOOT = {"posture": "random", "feature_at": 20.0, "feature_length": 40.0}
"""A feature under leg 1 only (front left, reference at (40, 35)): x from 20 to 60,
covering its whole workspace circle (radius 17); legs 2-6 on flat ground."""

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    _argos("step-climb", f"climb a step {STEP:g} cm high, 5 cm more than a leg reaches "
           "from the reference posture, in 90 % of the seeds, without a fall",
           {**_WALK, "terrain": "step", "step_height": STEP, "feature_at": 80.0,
            "feature_length": 60.0}, 1000,
           (no_falls(), stable(), climbs(0.9)), figure="Figure 3.19"),
    _argos("heading-sequence", "straight, turn in place (slice 200), straight (400), an arc "
           f"of r = {ARC:g} (550), straight (800): the arc walked within 10 %",
           {**_WALK, "terrain": "flat"}, 1000,
           (no_falls(), stable(), follows_arcs(0.1)),
           commands=(_heading(200, 0.0), _heading(400, trajectory.STRAIGHT),
                     _heading(550, ARC), _heading(800, trajectory.STRAIGHT)),
           figure="Figure 3.20"),
    _argos("random-headings", "the spider-like robot with a random heading command every "
           "5-15 s (drawn from the seed): every judged arc walked within 10 %",
           {**_WALK, "robot": "spider", "terrain": "flat"}, 1500,
           (no_falls(), stable(), follows_arcs(0.1)), commands_for=random_headings,
           figure="Figure 3.21"),
    _argos("settle-step", f"released with leg 1 on a block {STEP:g} cm high, no walking "
           "(layers up to terrain): every foot down with room to move, the body no more "
           "tilted than its footholds, at rest",
           {**_ONE_FOOT, "terrain": "obstacle", "obstacle_height": STEP,
            "obstacle_y0": 16.0, "obstacle_y1": 54.0}, 200,
           (no_falls(), stable(), all_feet_down(), foot_on(1, STEP), level(), room(3.0),
            at_rest()),
           upto="terrain", figure="sections 3.5.2 and 3.7.2"),
    _argos("settle-hole", f"released with leg 1 over a hole {HOLE:g} cm deep and wider than "
           "its workspace, no walking (layers up to terrain): the body descends until the "
           "foot stands at its bottom",
           {**_ONE_FOOT, "terrain": "hole", "hole_depth": HOLE, "hole_y0": 15.0,
            "hole_y1": 55.0}, 200,
           (no_falls(), stable(), all_feet_down(), foot_on(1, -HOLE), level(), room(3.0),
            at_rest()),
           upto="terrain", figure="sections 3.5.1 and 3.5.2"),
    _argos("abrupt", "500 slices on abrupt terrain (cells of random height, +-4 cm) without "
           "a fall, walking on",
           # half of what it walks in 500 slices on flat ground (about 730)
           {**_WALK, "terrain": "abrupt"}, 500, (no_falls(), stable(), walks(300.0)),
           figure="section 3.5"),
    _argos("slope", "up a slope of 0.15 rad rising 30 cm (twice what a leg reaches up) "
           "without a fall, and on along the top",
           # to the top (x = 280) and 100 on along it
           {**_WALK, "terrain": "slope", "slope_angle": 0.15, "feature_at": 80.0,
            "feature_length": 200.0}, 800, (no_falls(), stable(), walks(380.0)),
           figure="section 3.5.1"),
    _argos("obstacle-too-high", "a wall 60 cm high across the way (over the body's "
           "clearance): a new heading command turns the robot away from it",
           {**_WALK, "terrain": "obstacle", "obstacle_height": 60.0, "feature_at": FEATURE,
            # 1000 slices: detecting (to slice 150-260), backing off, turning and walking
            # away take 600 to 700 (at 600 slices four seeds had walked 44-49 cm away)
            "feature_length": 60.0, "obstacle_y0": -60.0, "obstacle_y1": 60.0}, 1000,
           (no_falls(), stable(), escapes(math.radians(90), 50.0)),
           figure="section 3.7.1"),
    _argos("cliff", "a drop of 50 cm across the way, out of the legs' reach: a new heading "
           "command turns the robot away from the edge",
           {**_WALK, "terrain": "cliff", "feature_at": FEATURE, "hole_depth": 50.0}, 1000,
           (no_falls(), stable(), escapes(math.radians(90), 50.0)),
           figure="section 3.7.1"),
)}


def get(name: str) -> Scenario:
    """The scenario called ``name``; OptionError naming the others."""
    return _shared.get(SCENARIOS, name)
