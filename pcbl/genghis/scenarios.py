"""Named scenarios: the situations of the dissertation's results that a Genghis
controller must get through, each a run with a check (``pcbl run FILE --sim genghis
--scenario NAME``, ``pcbl scenarios``).

A :class:`Scenario` is the simulator's options, the layers to run (``upto``, as the
dissertation tests each level with the ones above it switched off), the slices and
seeds, the commands given from outside at given slices (``commands``: a driver's
heading command), and the criteria that say whether the run went well.  A criterion
reads the recorded run: the sensors of every slice, as the controller saw them, and
the simulator's ground truth, which the controller never sees (where the body is,
the ground height under each foot).  The scenarios (section 3.7.2):

``step-climb``     climb up and down a step one leg length (80) high.
``settle-step``    released (``posture=released``) with one foot on a block 80 high,
                   the layers up to terrain adaptation (no walking) settle with every
                   foot down, each with room in its workspace, the body no more tilted
                   than its footholds (ground accommodation, extreme situations).
``settle-hole``    the same with one foot over a hole 80 deep and too wide to step out
                   of: the body descends until the foot stands at its bottom.
``obstacle``       a block at the left: the left legs collide while swinging, retract
                   and step higher, and climb onto it (Figure 3.25).
``inversion``      a sudden inversion of the direction of advance: legs in the air get
                   both tokens and undo their step (Figure 3.26).
``abrupt``         20 seeds of abrupt terrain (Figure 3.32) without a fall.
``heading-sequence``  straight, turn in place, straight, arc, straight (Figure 3.20),
                   the walked turning radius against the commanded one.
``random-headings``   stroke commands drawn at random every 5 to 20 s (Figure 3.21).

A heading command on Genghis is a stroke per side (controllers/genghis/heading.pcbl);
its commanded turning radius is what those strokes make the simulated body walk
(:func:`turning_radius`), and :mod:`pcbl.trajectory` measures the walked one.

The machinery (commands, criteria, the run loop, the report) is the robot-neutral
:mod:`pcbl.scenarios`, re-exported here; what is Genghis's is its frame (the ground
truth its criteria read) and the criteria and scenarios below.
"""
from __future__ import annotations

import math
from itertools import groupby
from typing import Any

import numpy as np

from pcbl import scenarios as _shared
from pcbl import trajectory
from pcbl.core.values import Vec
from pcbl.genghis.gait import LEGS, Phase
from pcbl.genghis.phases import LIFT, MOVED, leg_phases
from pcbl.scenarios import (Command, Criterion, Frame, Report, Robot, Run, Scenario,
                            all_feet_down, foot_on, format_report, no_falls, run, walks)

__all__ = ["Command", "Criterion", "Frame", "Report", "Run", "SCENARIOS", "Scenario",
           "format_report", "get", "run", "turning_radius"]

# -- the recorded run ---------------------------------------------------------------


def _frame(session) -> Frame:
    # the Genghis simulator's state; scenarios run on it only (Scenario.sim)
    robot = session.robot
    x, y, heading = robot.pose
    return Frame(session.sensors, x, y, heading, robot.plane[0], tuple(robot.ground))


_contact = _shared.contact


def _run_json(run: Run) -> dict[str, Any]:
    """The per-run fields of ``--json``."""
    return {"seed": run.seed, "falls": run.summary["falls"],
            "distance": round(run.summary["distance"], 3),
            "x": round(run.frames[-1].x, 3),
            "pitch": round(run.frames[-1].sensors["pitch"], 4),
            "roll": round(run.frames[-1].sensors["roll"], 4),
            "collisions": run.summary["collisions"]}


GENGHIS = Robot("genghis", _frame, _run_json)


def _genghis(*args: Any, **options: Any) -> Scenario:
    return Scenario(*args, robot=GENGHIS, **options)


# -- criteria -----------------------------------------------------------------------


def reaches(x: float) -> Criterion:
    def measure(run: Run) -> tuple[Any, bool]:
        end = run.frames[-1].x
        return round(end, 1), end >= x
    return Criterion("final x", f">= {x:g}", measure)


def rises_above(height: float) -> Criterion:
    """The body's underside got above ``height`` (it was on top of a step that high)."""
    def measure(run: Run) -> tuple[Any, bool]:
        top = max(f.height for f in run.frames)
        return round(top, 1), top > height
    return Criterion("highest underside", f"> {height:g}", measure)


def foothold_tilt(frame: Frame, hip_u: list[float], hip_v: list[float]) -> tuple[float, float]:
    """Pitch and roll (radians) of the plane fitted (least squares) to the ground
    heights under the feet: how tilted a body parallel to its footholds is (the
    simulator's support plane with no sag is that fit)."""
    from sim2d.stability import support_plane

    us = [u + frame.sensors[f"leg[{k + 1}].x"] for k, u in enumerate(hip_u)]
    _, p, q = support_plane(range(len(us)), us, hip_v, frame.ground, 0.0)
    return math.atan(p), math.atan(q)


def level(margin: float = 0.02) -> Criterion:
    """The body no more tilted than its footholds (:func:`pcbl.scenarios.level`)."""
    def footholds(run: Run) -> tuple[float, float]:
        robot = run.session.robot
        return foothold_tilt(run.frames[-1], robot.hip_u, robot.hip_v)
    return _shared.level(footholds, margin)


def room(margin: float) -> Criterion:
    """At the end every foot is at least ``margin`` inside the vertical limits of its
    workspace: no leg is left at an extreme of its workspace (section 3.5.1, extreme
    situations: the body moves so that the leg can reach further)."""
    def measure(run: Run) -> tuple[Any, bool]:
        o = run.session.robot.options
        last = run.frames[-1].sensors
        least = min(min(last[f"leg[{leg}].z"] - o.z_min, o.z_max - last[f"leg[{leg}].z"])
                    for leg in LEGS)
        return round(least, 1), least >= margin
    return Criterion("least room of a foot to its workspace's limits", f">= {margin:g}",
                     measure)


def at_rest(slices: int = 20) -> Criterion:
    """No foot moved ``MOVED`` along x or z (a 2-DOF leg has no y) in the last
    ``slices`` slices (:func:`pcbl.scenarios.at_rest`)."""
    return _shared.at_rest(MOVED, "xz", slices)


def retract_events(run: Run) -> dict[int, int]:
    """Per leg, the retract-and-step-higher events: the foot hit an obstacle while
    swinging (a ``retract`` phase begins, read from the sensors alone by
    :mod:`pcbl.genghis.phases`) and then rose by more than ``LIFT`` before
    going down again."""
    history = [f.sensors for f in run.frames]
    phases = leg_phases(history)
    events = {}
    for leg in LEGS:
        zs = [sensors[f"leg[{leg}].z"] for sensors in history[1:]]   # after each slice
        events[leg] = k = 0
        for retract, group in groupby(phase[leg] is Phase.RETRACT for phase in phases):
            n = len(list(group))
            if retract:     # the retract's slices and the one after: did it rise?
                events[leg] += max(zs[k:k + n + 1]) > zs[k] + LIFT
            k += n
    return events


def retracts_on(legs: tuple[int, ...], at_least: int, others_at_most: int = 0) -> Criterion:
    """Every leg of ``legs`` retracts and steps higher at least ``at_least`` times;
    the other legs at most ``others_at_most``."""
    def measure(run: Run) -> tuple[Any, bool]:
        events = retract_events(run)
        ok = all(events[leg] >= at_least for leg in legs) and \
            all(events[leg] <= others_at_most for leg in LEGS if leg not in legs)
        return {str(leg): n for leg, n in events.items()}, ok
    others = ", ".join(str(leg) for leg in LEGS if leg not in legs)
    return Criterion("retract-and-step-higher events per leg",
                     f">= {at_least} on each of legs {', '.join(map(str, legs))}, "
                     f"<= {others_at_most} on legs {others}", measure)


def climbs_onto(legs: tuple[int, ...], height: float) -> Criterion:
    """Every leg of ``legs`` stood on the top of the obstacle (ground ``height``) at
    some slice (marks A, B, C of Figure 3.25)."""
    def measure(run: Run) -> tuple[Any, bool]:
        first = {}
        for k, f in enumerate(run.frames):
            for leg in legs:
                if leg not in first and _contact(f, leg) and f.ground[leg - 1] == height:
                    first[leg] = k
        return {str(leg): first.get(leg) for leg in legs}, len(first) == len(legs)
    return Criterion("first slice on top of the obstacle", "a slice for every leg", measure)


def _undo_moves(run: Run, start: int) -> tuple[list[int], dict[int, tuple[float, float, float]]]:
    """The legs in the air at frame ``start`` and, for each, the x where it lifted off
    before ``start``, the foremost x it reached in the air, and the x where it next
    touched down."""
    frames = run.frames
    up = [leg for leg in LEGS if not _contact(frames[start], leg)]
    moves = {}
    for leg in up:
        off = next((k for k in range(start, -1, -1) if _contact(frames[k], leg)), None)
        down = next((k for k in range(start, len(frames)) if _contact(frames[k], leg)), None)
        if off is not None and down is not None:
            xs = [frames[k].sensors[f"leg[{leg}].x"] for k in range(off, down + 1)]
            moves[leg] = (xs[0], max(xs), xs[-1])
    return up, moves


def undoes_steps() -> Criterion:
    """Each leg in the air when the inversion is commanded had stepped forward (its
    foremost x in the air more than ``LIFT`` past its lift-off) and touched down
    nearer where it lifted off than that foremost x: it undid the step (Figure 3.26)."""
    def measure(run: Run) -> tuple[Any, bool]:
        if run.inject_slice is None:
            return "no command given", False
        up, moves = _undo_moves(run, run.inject_slice)
        value = {str(leg): [round(x, 1) for x in m] for leg, m in moves.items()}
        ok = bool(up) and len(moves) == len(up) and all(
            fore > off + LIFT and down - off < fore - down for off, fore, down in moves.values())
        return value, ok
    return Criterion("legs in the air at the inversion: x at lift-off, foremost, at touchdown",
                     "some; each touches down nearer its lift-off than its foremost x", measure)


def reassigned(times: int) -> Criterion:
    """The token-gait controller assigned the tokens ``times`` times (at the start and
    at each new direction of advance)."""
    def measure(run: Run) -> tuple[Any, bool]:
        n = run.session.register("TokenAssignment", "assignments")
        return n, n == times
    return Criterion("token assignments", str(times), measure)


def walks_back(distance: float) -> Criterion:
    """After the inversion the robot walks back at least ``distance``."""
    def measure(run: Run) -> tuple[Any, bool]:
        if run.inject_slice is None:
            return "no command given", False
        at = run.frames[run.inject_slice].x
        back = at - run.frames[-1].x
        return round(back, 1), back >= distance
    return Criterion("walked back after the inversion", f">= {distance:g}", measure)


# -- heading: the walked turning radius against the commanded one --------------------


def half_track(options) -> float:
    """``b`` of :func:`turning_radius` for the simulator's ``options``
    (:class:`sim2d.genghis.GenghisOptions`): ``f + 3 h^2 / (4 f)``, with ``f`` the
    feet's lateral offset and ``h`` the hip spacing (260 for the defaults).

    A tripod stands on feet at (h, +-f), (0, -+f), (-h, +-f) of the body frame.  When
    its legs stroke back along the body axis, ``s_l`` on the left and ``s_r`` on the
    right, the simulator moves the body by the planar motion that best keeps those
    feet where they stand (its Kabsch fit): for small strokes the body turns by
    ``(s_r - s_l) 2 f / (3 h^2 + 4 f^2)`` and its centre advances, over the two
    tripods, by ``(s_l + s_r) / 2``; their ratio is the radius.  A differential
    drive on wheels ``f`` off the axis would turn faster (``b = f``; twice as fast
    for the defaults): 2-DOF legs cannot move sideways, so the front and rear feet
    of a turning body slip sideways, and the fit shares the rotation between the
    lateral and the longitudinal lever arms (section 3.7.2, Figure 3.23)."""
    f, h = options.foot_offset, options.hip_spacing
    return f + 3.0 * h * h / (4.0 * f)


def turning_radius(left: float, right: float, b: float) -> float:
    """The turning radius a stroke command (left, right) of HeadingControl asks for:
    ``R = b (left + right) / (right - left)``, ``b`` from :func:`half_track`.  As r in
    equation 3.6 with alpha = 0 (Genghis's legs cannot crab): the turning centre
    is at ``R`` on the body's Y axis, positive to the left; 0 turns in place and
    equal strokes (forward, backward or none) are straight ahead
    (``trajectory.STRAIGHT``)."""
    if left == right:
        return trajectory.STRAIGHT
    r = b * (left + right) / (right - left)
    return math.copysign(min(abs(r), trajectory.STRAIGHT), r)


def _strokes(run: Run) -> list[tuple[int, float, float]]:
    """The heading commands given in ``run``: (slice, left, right)."""
    return [(k, c.value.x, c.value.y) for k, c in run.given
            if (c.instance, c.port) == ("HeadingControl", "command")]


def heading_segments(run: Run) -> list[trajectory.Segment]:
    """The run's segments of :func:`pcbl.trajectory.segments`, each command's radius
    from its strokes on the run's robot."""
    b = half_track(run.session.robot.options)
    poses = [(f.x, f.y, f.heading) for f in run.frames]
    return trajectory.segments(poses, [(k, turning_radius(left, right, b), 0.0)
                                       for k, left, right in _strokes(run)])


RADIUS_TOLERANCE = 0.10
"""Largest relative error of a walked turning radius (the Argos target on flat
ground, issue 11).  :func:`turning_radius` already holds what 2-DOF legs change:
with the strokes executed exactly, the simulated body walks the arc it gives to
0.1 % (tests/test_genghis_heading_scenarios.py).  On flat ground no foothold moves
away from its intended AEP (the reason section 3.6.2 gives why an arc cannot be
granted), so what is left is how exactly the controller makes the strokes it is
commanded; the dissertation's "only approximate the desired trajectories" is the
loss of the AEP's Y component, which b > f measures (:func:`half_track`)."""


def follows_radius(tolerance: float = RADIUS_TOLERANCE) -> Criterion:
    """Every judged arc within ``tolerance`` of its radius; a run with no arc long
    enough to judge has nothing to judge (:func:`pcbl.scenarios.follows_arcs`)."""
    return _shared.follows_arcs(heading_segments, tolerance, need_arc=False)


def _heading_run_json(run: Run) -> dict[str, Any]:
    """The per-run fields of ``--json`` of the heading scenarios: the others' and
    the final pose, the commands and the heading error."""
    last = run.frames[-1]
    return {**_run_json(run), "y": round(last.y, 3), "heading": round(last.heading, 4),
            "commands": [list(c) for c in _strokes(run)],
            "heading_error": trajectory.heading_error(heading_segments(run))}


GENGHIS_HEADING = Robot("genghis", _frame, _heading_run_json)
"""Genghis for the heading scenarios: its ``--json`` has the heading error too."""


INTERVAL = (50, 200)
"""Slices between random heading commands (5 to 20 s)."""
INNER = (0.0, 0.8)
"""Inner side's stroke of a random arc (the outer one strokes fully): from a pivot
about the inner feet (R = b) to a gentle arc (R = 9 b)."""


def random_headings(seed: int, slices: int) -> tuple[Command, ...]:
    """Heading commands drawn from ``seed`` every INTERVAL slices until ``slices``
    (Figure 3.21): straight ahead, turning in place or an arc, with equal chances,
    to the left or to the right."""
    rng = np.random.default_rng(seed)
    out, k = [], 0
    while k < slices:
        kind = rng.integers(3)            # straight, turning in place, an arc
        inner = round(float(rng.uniform(*INNER)), 3) if kind == 2 else (1.0, -1.0)[kind]
        # the outer side strokes fully; to the left the right side is the outer one
        left, right = (inner, 1.0) if rng.random() < 0.5 else (1.0, inner)
        out.append(Command(k, "HeadingControl", "command", Vec(left, right)))
        k += int(rng.integers(INTERVAL[0], INTERVAL[1] + 1))
    return tuple(out)


HEADING_SEQUENCE = ((0, 1.0, 1.0), (150, -1.0, 1.0), (250, 1.0, 1.0), (400, 0.5, 1.0),
                    (750, 1.0, 1.0))
"""(slice, left, right) of Figure 3.20: straight (snapshot A), turning in place to the
left (B, C), straight (D), an arc to the left with half the stroke on the inner side
(E-G; R = 3 b), straight (H); 150 slices after the last."""


# -- scenarios ----------------------------------------------------------------------


STEP = 80.0
"""About a leg length (Genghis II: legs about 10 cm, "vertical steps of more than 10
cm, which is about the leg length"; here the body clears 80, the legs reach 120)."""

_SETTLE = {"posture": "released", "feature_side": "left", "feature_at": 120.0}
"""Released as if on flat ground (all feet at x = 0 and 80 below the level body, or
on higher ground), leg 1's foot (front left, at world x 150) over the feature: on a
block it stands at the top of its workspace, over a hole it hangs in the air."""

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (
    _genghis("step-climb", f"climb up and down a step {STEP:g} high, about one leg length "
             "(section 3.7.2)",
             {"terrain": "step", "step_height": STEP, "feature_at": 600.0,
              "step_length": 400.0}, 1000,
             # on the top, then the body's rear edge past the far end of the top
             (no_falls(), rises_above(STEP), reaches(600.0 + 400.0 + 200.0))),
    _genghis("settle-step", f"released with one foot on a block {STEP:g} high, no walking "
             "(layers up to terrain): every foot down with room to move, body level "
             "(ground accommodation, section 3.7.2)",
             {**_SETTLE, "terrain": "obstacle", "obstacle_height": STEP,
              "obstacle_length": 60.0}, 150,
             (no_falls(), all_feet_down(), foot_on(1, STEP), level(), room(10.0), at_rest()),
             upto="terrain"),
    _genghis("settle-hole", f"released with one foot over a hole {STEP:g} deep, too wide to "
             "step out of, no walking (layers up to terrain): the body descends until the "
             "foot is down (extreme situations, foothold search, section 3.5)",
             # (leg 1's foot at world x 150: the hole's near edge 80 behind it, beyond
             # the foothold search, which reaches the end of the workspace, 45)
             {**_SETTLE, "terrain": "hole", "hole_depth": STEP, "feature_at": 70.0,
              "hole_length": 150.0}, 300,
             (no_falls(), all_feet_down(), foot_on(1, -STEP), level(), room(10.0), at_rest()),
             upto="terrain"),
    _genghis("obstacle", "an obstacle 70 high at the left: left legs retract and step "
             "higher, then climb onto it (Figure 3.25)",
             {"terrain": "obstacle", "obstacle_height": 70.0, "feature_side": "left",
              "feature_at": 600.0, "obstacle_length": 300.0}, 700,
             # ... and the body's rear edge past the obstacle's far end
             (no_falls(), retracts_on((1, 3, 5), 1), climbs_onto((1, 3, 5), 70.0),
              reaches(600.0 + 300.0 + 200.0))),
    _genghis("inversion", "walking forward, a sudden command to walk backward as legs "
             "have just lifted (from slice 100 on): they get both tokens and undo their "
             "step (Figure 3.26)",
             {"terrain": "flat"}, 250,
             (no_falls(), reassigned(2), undoes_steps(), walks_back(300.0)),
             commands=(Command(100, "HeadingControl", "command", Vec(-1.0, -1.0),
                               after_lift=True),)),
    _genghis("abrupt", "500 slices on abrupt terrain, seeds 0-19, without a fall "
             "(Figure 3.32)",
             # walking, not standing still: an eighth of the tripod's 8 per slice on flat
             # (the default abrupt ground has 5 % holes; docs/results.md has the speeds)
             {"terrain": "abrupt"}, 500, (no_falls(), walks(500.0)),
             seeds=tuple(range(20))),
    Scenario("heading-sequence", "straight, turn in place, straight, arc, straight on flat "
             "ground, seeds 0-19: the walked turning radius within "
             f"{RADIUS_TOLERANCE:.0%} of the commanded one (Figure 3.20)",
             {"terrain": "flat"}, HEADING_SEQUENCE[-1][0] + 150,
             (no_falls(), follows_radius()), GENGHIS_HEADING, seeds=tuple(range(20)),
             commands=tuple(Command(k, "HeadingControl", "command", Vec(left, right))
                            for k, left, right in HEADING_SEQUENCE)),
    Scenario("random-headings", "random stroke commands every 5 to 20 s on flat ground, "
             f"seeds 0-19: no fall, judged arcs within {RADIUS_TOLERANCE:.0%} of the "
             "commanded radius (Figure 3.21)",
             {"terrain": "flat"}, 2000, (no_falls(), follows_radius()), GENGHIS_HEADING,
             seeds=tuple(range(20)), commands_for=random_headings),
)}


def get(name: str) -> Scenario:
    """The scenario called ``name``; OptionError naming the others."""
    return _shared.get(SCENARIOS, name)
