"""The Argos controller's path-planning layer (controllers/argos/path.pcbl, section
3.7.1): a single behavior, PathPlanner, that issues new heading commands to escape
from obstacles too large to climb and from cliffs (the same argos.pcbl on both robots
of the `argos` simulator).

A wall: terrain=obstacle, 60 cm high (over the body's clearance, so pymunk stops the
body) across the robot's path, x from 80 cm.  A cliff: terrain=cliff, the ground drops
50 cm (out of reach) at x = 80 cm across the whole width.  With the path layer the
robot backs off, turns in place (away from the wall, about from the cliff) and walks
straight on along its new heading; with `upto("heading")` it stays at the wall and at
the cliff edge.  On open ground the layer never sends anything: the motor commands
are those of the controller without it, slice for slice.  The tests run the
reference posture (seed 0): first escape command at slice 171 (Argos) and 82 (spider)
at the wall, 212 and 366 at the cliff.

Measured over seeds 0-9 from random postures (800 slices at the wall, 1000 at the
cliff; "escaped" as the tests below judge it):
* wall: Argos 10/10, first command at slices 156-555; spider 10/10, at 83-99; the
  heading at the end 92-102 degrees from the start; no fall in any run;
* cliff: Argos 10/10, at slices 212-626; spider 10/10, at 265-414; the heading at
  the end 184-190 degrees from the start; no fall in any run (before the terrain
  layer tilted the body further toward a leg in trouble, seeds 1, 6 and 7 fell once
  each at slice 265, the body pitched down over the edge);
* without the layer (`upto("heading")`): no escape; at the wall the body gets no
  further than x = 30 (Argos) and 39-48 (spider), at the cliff than x = 51-55 and
  52-60 (its centre; the edge is at 80); no fall.
"""
from __future__ import annotations

import math

import pytest
from conftest import CONTROLLERS

from pcbl import api

TOP = CONTROLLERS / "argos" / "argos.pcbl"
ROBOTS = ["argos", "spider"]
EDGE = 80.0                                    # feature_at: the wall's face, the cliff's edge
SPAN = 60.0                                    # the wall spans y in [-SPAN, SPAN]
WALL = {"terrain": "obstacle", "obstacle_height": 60.0, "feature_at": EDGE,
        "obstacle_y0": -SPAN, "obstacle_y1": SPAN}
CLIFF = {"terrain": "cliff", "feature_at": EDGE}
SLICES = {"obstacle": 800, "cliff": 1000, "step": 1000}


@pytest.fixture
def full(compiled) -> api.Program:
    return compiled(TOP)


@pytest.fixture
def alone(compiled) -> api.Program:
    """Without the path layer."""
    return compiled(TOP, "heading")


_RUNS: dict[tuple, dict] = {}


def walk(program: api.Program, robot: str, options: tuple, seed: int = 0) -> dict:
    """:func:`record`, once per program (the ``compiled`` fixture gives each one object),
    robot, options and seed: several tests judge the same run."""
    at = (id(program), robot, options, seed)
    if at not in _RUNS:
        _RUNS[at] = record(program, robot, dict(options), seed)
    return _RUNS[at]


def record(program: api.Program, robot: str, options: dict, seed: int) -> dict:
    """One run: the body's world track (x, y, heading), the ground heights under the
    feet that stood (the simulator's anchors: 0 is the ground the robot starts on, not
    the wall's top nor the cliff's bottom), the slices of its falls, the planner's
    escapes and the slice of its first escape's first command."""
    session = program.bind(seed=seed, log=None, sim_options={"robot": robot, **options})
    sim = session.robot
    track, stood, falls = [], set(), []
    for t in range(SLICES[options["terrain"]]):
        session.step()
        s = session.sensors
        track.append((s["position_x"], s["position_y"], s["heading"]))
        if s["fallen"]:
            falls.append(t)
        stood |= {sim.terrain.height(*sim.anchor[i]) for i in range(6) if sim.contact[i]}
    assert not session.faults, session.render_fault(session.faults[0])
    planned = "PathPlanner" in program.instances
    return {"track": track, "stood": stood, "falls": falls,
            "escapes": session.register("PathPlanner", "escapes") if planned else 0,
            "escaped_at": session.register("PathPlanner", "escaped_at") if planned else -1}


def key(options: dict) -> tuple:
    return tuple(sorted(options.items()))


# -- the layer -----------------------------------------------------------------------

def test_one_path_planner_on_top_of_heading_control(full, alone):
    assert full.layers[-1] == "path"
    assert [i for i in full.instances if i.startswith("PathPlanner")] == ["PathPlanner"]
    assert "PathPlanner" not in alone.instances
    wires = {c.source: c.priority for c in full.linked.channels
             if getattr(c.target, "instance", None) == "HeadingControl" and c.target.port == "command"}
    assert wires["PathPlanner"] > wires["InitialHeading"]


@pytest.mark.parametrize("robot", ROBOTS)
def test_on_flat_ground_the_layer_never_sends(full, alone, robot):
    """The same motor commands, slice for slice, as without the layer."""
    def commands(prog):
        session = prog.bind(seed=0, log=None, sim_options={"robot": robot, "posture": "random"})
        out = []
        for _ in range(500):
            session.step()
            out.append(session.commands)
        return session, out

    with_path, a = commands(full)
    _, b = commands(alone)
    assert a == b
    assert with_path.register("PathPlanner", "escapes") == 0
    assert with_path.summary()["distance"] > 500.0


# -- a wall --------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
def test_it_escapes_from_a_wall(full, robot):
    run = walk(full, robot, key(WALL))
    track = run["track"]
    assert run["escapes"] >= 1 and run["escaped_at"] > 0
    # never through the wall nor on it (it may walk on past its end)
    assert all(x < EDGE for x, y, _ in track if -SPAN <= y <= SPAN) and run["stood"] == {0.0}
    assert abs(track[-1][2]) > math.radians(60.0)          # turned away ...
    x0, y0, _ = track[run["escaped_at"]]
    assert math.dist(track[-1][:2], (x0, y0)) > 100.0      # ... and walked on


@pytest.mark.parametrize("robot", ROBOTS)
def test_without_the_layer_it_stays_at_the_wall(alone, robot):
    run = walk(alone, robot, key(WALL))
    track = run["track"]
    assert max(x for x, _, _ in track) < EDGE
    assert math.dist(track[-1][:2], track[len(track) // 2][:2]) < 5.0
    assert abs(track[-1][2]) < math.radians(10.0)


def test_it_turns_away_from_the_side_the_wall_blocks(full):
    """A wall in front of the left side only blocks leg 1: the robot turns right
    (clockwise), away from it."""
    run = walk(full, "argos", key({**WALL, "obstacle_y0": 0.0, "obstacle_y1": 100.0}))
    assert run["escapes"] >= 1
    assert run["track"][-1][2] < -math.radians(60.0)


# -- a cliff -------------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
def test_it_escapes_from_a_cliff(full, robot):
    run = walk(full, robot, key(CLIFF))
    track = run["track"]
    assert run["escapes"] >= 1 and run["escaped_at"] > 0
    assert max(x for x, _, _ in track) < EDGE and run["stood"] == {0.0}   # never down the cliff
    assert abs(track[-1][2]) > math.radians(150.0)         # turned about ...
    assert track[-1][0] < track[run["escaped_at"]][0] - 100.0   # ... and walked away from the edge


def test_it_escapes_from_a_cliff_from_a_random_posture(full):
    run = walk(full, "argos", key({**CLIFF, "posture": "random"}), seed=5)
    assert run["escapes"] >= 1 and run["falls"] == [] and run["stood"] == {0.0}


@pytest.mark.parametrize("robot", ROBOTS)
def test_without_the_layer_it_stops_at_the_cliff_edge(alone, robot):
    run = walk(alone, robot, key(CLIFF))
    track = run["track"]
    assert max(x for x, _, _ in track) < EDGE and run["stood"] == {0.0}
    assert math.dist(track[-1][:2], track[len(track) // 2][:2]) < 5.0


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("terrain", ["obstacle", "cliff"])
def test_the_layer_only_watches_until_it_escapes_and_then_no_fall(full, alone, robot, terrain):
    """Up to its first command the run is the run without the layer, slice for slice
    (falls there are the lower layers'); from it on, no fall."""
    options = key(WALL if terrain == "obstacle" else CLIFF)
    run, without = walk(full, robot, options), walk(alone, robot, options)
    first = run["escaped_at"]
    assert first > 0 and run["track"][:first] == without["track"][:first]
    assert [t for t in run["falls"] if t >= first] == []


def test_a_step_it_can_climb_is_no_obstacle(full):
    """The 20 cm step of Figure 3.19 is climbed, not escaped."""
    run = walk(full, "argos", key({"terrain": "step"}))
    assert run["escapes"] == 0
