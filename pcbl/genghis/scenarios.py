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

The machinery (commands, criteria, the run loop, the report) is the robot-neutral
:mod:`pcbl.scenarios`, re-exported here; what is Genghis's is its frame (the ground
truth its criteria read) and the criteria and scenarios below.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import groupby
from typing import Any

from pcbl import scenarios as _shared
from pcbl.core.values import Vec
from pcbl.genghis.gait import LEGS, Phase
from pcbl.genghis.phases import LIFT, MOVED, leg_phases
from pcbl.scenarios import (Command, Criterion, Report, Robot, Run, Scenario, format_report,
                            no_falls, run, walks)

__all__ = ["Command", "Criterion", "Frame", "Report", "Run", "SCENARIOS", "Scenario",
           "format_report", "get", "run"]

# -- the recorded run ---------------------------------------------------------------


@dataclass
class Frame:
    """One slice of a run: the sensors and the simulator's ground truth."""

    sensors: dict[str, Any]
    x: float
    """World x of the body centre."""
    height: float
    """World height of the body's underside at its centre."""
    ground: tuple[float, ...]
    """Ground height under each foot (legs 1..6)."""


def _frame(session) -> Frame:
    # the Genghis simulator's state; scenarios run on it only (Scenario.sim)
    robot = session.robot
    return Frame(session.sensors, robot.pose[0], robot.plane[0], tuple(robot.ground))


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


def all_feet_down() -> Criterion:
    """At the end every foot is on the ground and carries weight."""
    def measure(run: Run) -> tuple[Any, bool]:
        last = run.frames[-1].sensors
        down = [leg for leg in LEGS if last[f"leg[{leg}].contact"] and last[f"leg[{leg}].load"] > 0]
        return len(down), len(down) == 6
    return Criterion("feet down at the end", "6", measure)


def foot_on(leg: int, ground: float) -> Criterion:
    """At the end ``leg`` stands on ground at height ``ground`` (the step's top, the
    hole's bottom), not somewhere else."""
    def measure(run: Run) -> tuple[Any, bool]:
        last = run.frames[-1]
        return last.ground[leg - 1], _contact(last, leg) and last.ground[leg - 1] == ground
    return Criterion(f"ground under leg {leg}", f"{ground:g}", measure)


def foothold_tilt(frame: Frame, hip_u: list[float], hip_v: list[float]) -> tuple[float, float]:
    """Pitch and roll (radians) of the plane fitted (least squares) to the ground
    heights under the feet: how tilted a body parallel to its footholds is (the
    simulator's support plane with no sag is that fit)."""
    from sim2d.stability import support_plane

    us = [u + frame.sensors[f"leg[{k + 1}].x"] for k, u in enumerate(hip_u)]
    _, p, q = support_plane(range(len(us)), us, hip_v, frame.ground, 0.0)
    return math.atan(p), math.atan(q)


def level(margin: float = 0.02) -> Criterion:
    """At the end the body is level: pitch and roll no larger than those of the plane
    through its footholds (plus ``margin`` radians).  The balances keep the body
    parallel to its feet (equations 3.1-3.5), so with one foot on a block or in a
    hole a body exactly horizontal is not what the posture control aims at; a body
    tipped further than the footholds is a body not settled."""
    def measure(run: Run) -> tuple[Any, bool]:
        last = run.frames[-1]
        robot = run.session.robot
        fit_p, fit_r = foothold_tilt(last, robot.hip_u, robot.hip_v)
        pitch, roll = last.sensors["pitch"], last.sensors["roll"]
        value = {"pitch": round(pitch, 3), "roll": round(roll, 3),
                 "footholds_pitch": round(fit_p, 3), "footholds_roll": round(fit_r, 3)}
        ok = abs(pitch) <= abs(fit_p) + margin and abs(roll) <= abs(fit_r) + margin
        return value, ok
    return Criterion("body tilt at the end", f"|pitch|, |roll| <= footholds' + {margin:g}",
                     measure)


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
    """No foot moved in the last ``slices`` slices: the settling is over."""
    def measure(run: Run) -> tuple[Any, bool]:
        tail = run.frames[-slices - 1:]
        moved = max(abs(f.sensors[f"leg[{leg}].{axis}"] - tail[0].sensors[f"leg[{leg}].{axis}"])
                    for f in tail for leg in LEGS for axis in ("x", "z"))
        return round(moved, 2), moved < MOVED
    return Criterion(f"foot motion over the last {slices} slices", f"< {MOVED:g}", measure)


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
             {**_SETTLE, "terrain": "hole", "hole_depth": STEP, "feature_at": 100.0,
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
)}


def get(name: str) -> Scenario:
    """The scenario called ``name``; OptionError naming the others."""
    return _shared.get(SCENARIOS, name)
