"""The Argos controller's heading layer (controllers/argos/heading.pcbl, section
3.6.2): heading commands (r, alpha) injected into HeadingControl.command, the turning
centre (equation 3.6), the AEP of every leg (equation 3.7), the token re-assignment by
the angle delta, and the trajectory balance M_{r,alpha}(gamma) below the posture
balances' priority.

On flat ground, on both robots of the `argos` simulator: straight ahead (the default)
keeps the heading within a few degrees; an arc of radius r walks a circle whose
radius, fitted (least squares) to the body's world positions, is within 10 % of r
(the issue's target); r = 0 turns in place; and at every slice of every run no fall
and a positive stability margin (what Rule 3.1 and the workspace restriction promise).

Measured (1000 slices, seed 0, command from slice 1, the fit from slice 200 on):
Argos r = 150 -> 149.9, 300 -> 300.0, -150 -> 150.6, (200, 0.5) -> 200.0; spider
150 -> 150.0, 300 -> 300.5, -150 -> 149.2, (200, 0.5) -> 199.6.  Straight: largest
heading 0.1 degrees on either robot.  In place: 1514 (Argos) and 1652 (spider)
degrees with the body centre within 2.6 cm of where it started.  Without the raised balance margins
(BalanceMargins) the posture balances cap the rotation at their own gesture size and
r = 150 walks circles of 316 (Argos) and 297 (spider)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import CONTROLLERS

from pcbl import api
from pcbl.core.values import Vec

TOP = CONTROLLERS / "argos" / "argos.pcbl"
ROBOTS = ["argos", "spider"]
SLICES = 1000
FIT_FROM = 200                                 # the fit leaves out the first steps into the arc
STRAIGHT = 1000000.0


@pytest.fixture
def program(compiled) -> api.Program:
    return compiled(TOP)


def drive(program: api.Program, robot: str, commands: dict, slices: int = SLICES, seed: int = 0, **options):
    """Run with the heading commands {slice: (r, alpha)} injected; returns the session,
    the body's world track (x, y, heading per slice), the smallest margin and the falls."""
    session = program.bind(seed=seed, log=None, sim_options={"robot": robot, **options})
    track, margin, fallen = [], float("inf"), 0
    for t in range(slices):
        if t in commands:
            session.inject("HeadingControl", "command", Vec(*commands[t]))
        session.step()
        s = session.sensors
        track.append((s["position_x"], s["position_y"], s["heading"]))
        margin = min(margin, s["stability_margin"])
        fallen += s["fallen"]
    assert not session.faults, session.render_fault(session.faults[0])
    return session, np.array(track), margin, fallen


def fit_circle(xs, ys):
    """Least-squares circle (Kasa): centre and radius."""
    a = np.c_[2 * xs, 2 * ys, np.ones_like(xs)]
    cx, cy, c = np.linalg.lstsq(a, xs ** 2 + ys ** 2, rcond=None)[0]
    return cx, cy, math.sqrt(c + cx * cx + cy * cy)


def assert_safe(session, margin, fallen):
    assert fallen == 0 and session.summary()["falls"] == 0
    assert margin > 0.0


# -- the layer -----------------------------------------------------------------------

def test_the_heading_layer_is_below_path_planning_only(program):
    assert program.layers[-2:] == ["heading", "path"]
    for name in ("HeadingControl", "HeadingBalance", "InitialHeading"):
        assert name in program.instances
    # without it (`--upto gait`) the controller still walks straight ahead
    assert "HeadingControl" not in program.upto("gait").instances


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_turning_centre_and_the_aeps(program, robot):
    """Equations 3.6 and 3.7: o = r (-sin alpha, cos alpha); AEP_i = M(gamma/2) r_i,
    on the circle about o through the reference position, the largest chord the
    gait's stride (so every AEP is inside its workspace)."""
    r, alpha = 200.0, 0.5
    session = program.bind(seed=0, log=None, sim_options={"robot": robot})
    session.run(2)
    session.inject("HeadingControl", "command", Vec(r, alpha))
    session.run(2)
    o = session.register("HeadingControl", "o")
    assert o[0] == pytest.approx(-r * math.sin(alpha)) and o[1] == pytest.approx(r * math.cos(alpha))
    aeps = session.input("AepPlacement[1]", "aeps")
    s = session.sensors
    radius = s["workspace_radius"]
    chords = []
    for leg in range(1, 7):
        ref = np.array([s[f"leg[{leg}].ref_x"], s[f"leg[{leg}].ref_y"]])
        aep = ref + np.array([aeps[leg - 1][0], aeps[leg - 1][1]])
        centre = np.array(o)
        assert np.linalg.norm(aep - centre) == pytest.approx(np.linalg.norm(ref - centre))
        # ahead along the counter-clockwise arc (r > 0)
        u, v = ref - centre, aep - centre
        assert u[0] * v[1] - u[1] * v[0] > 0.0
        chords.append(np.linalg.norm(aep - ref))
    assert max(chords) == pytest.approx(0.7 * radius)      # AEP_SHARE of the workspace radius
    assert max(chords) < radius


# -- flat ground ---------------------------------------------------------------------

@pytest.mark.parametrize("robot", ROBOTS)
def test_straight_ahead_keeps_the_heading(program, robot):
    session, track, margin, fallen = drive(program, robot, {})
    assert_safe(session, margin, fallen)
    assert np.max(np.abs(np.degrees(track[:, 2]))) < 5.0
    assert track[-1, 0] > 1000.0                # and it walks (some 1250-1320 cm measured)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("command", [(150.0, 0.0), (300.0, 0.0), (-150.0, 0.0), (200.0, 0.5)])
def test_an_arc_of_radius_r_walks_a_circle_of_radius_r(program, robot, command):
    r, alpha = command
    session, track, margin, fallen = drive(program, robot, {1: command})
    assert_safe(session, margin, fallen)
    cx, cy, radius = fit_circle(track[FIT_FROM:, 0], track[FIT_FROM:, 1])
    assert abs(radius - abs(r)) <= 0.1 * abs(r), f"fitted radius {radius:.1f} for r = {r}"
    # turning the commanded way, about the centre of equation 3.6 (world = body frame at
    # slice 0, less than one step away from the start)
    assert np.sign(track[-1, 2]) == np.sign(r) and abs(track[-1, 2]) > math.pi
    assert math.hypot(cx + r * math.sin(alpha), cy - r * math.cos(alpha)) < 0.15 * abs(r)


@pytest.mark.parametrize("robot", ROBOTS)
def test_r_zero_turns_in_place(program, robot):
    session, track, margin, fallen = drive(program, robot, {1: (0.0, 0.0)})
    assert_safe(session, margin, fallen)
    heading = track[:, 2]
    assert heading[-1] > 4 * math.pi                        # several turns, counter-clockwise
    # steadily: every 100 slices it turns, counter-clockwise
    assert all(heading[t + 100] - heading[t] > 0.5 for t in range(100, SLICES - 100, 100))
    assert np.max(np.hypot(track[:, 0], track[:, 1])) < 5.0   # little displacement
    # a negative radius (the sign of r is the sense): clockwise
    _, back, margin, fallen = drive(program, robot, {1: (-0.001, 0.0)}, slices=300)
    assert fallen == 0 and margin > 0.0 and back[-1, 2] < -1.0


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_sequence_of_commands_re_assigns_the_tokens(program, robot):
    """Figure 3.20's sequence: straight, turn in place, straight, an arc, straight.
    Every new command re-assigns the tokens (legs in the air get both) and the walk
    goes on without a fall."""
    commands = {200: (0.0, 0.0), 400: (STRAIGHT, 0.0), 550: (150.0, 0.0), 800: (STRAIGHT, 0.0)}
    session, track, margin, fallen = drive(program, robot, commands)
    assert_safe(session, margin, fallen)
    assert session.register("TokenAssignment", "assignments") == 1 + len(commands)
    assert session.register("HeadingControl", "changes") == len(commands)
    turned = np.degrees(track[:, 2])
    assert abs(turned[200] - turned[0]) < 5.0
    assert turned[400] - turned[200] > 90.0                 # the turn in place
    assert abs(turned[550] - turned[400]) < 10.0            # straight again
    assert turned[800] - turned[550] > 45.0                 # the arc
    assert abs(turned[999] - turned[800]) < 10.0
    assert session.summary()["distance"] > 500.0


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("seed", [1, 2])
def test_arcs_from_random_postures(program, robot, seed):
    session, track, margin, fallen = drive(program, robot, {1: (150.0, 0.0)}, seed=seed, posture="random")
    assert_safe(session, margin, fallen)
    radius = fit_circle(track[FIT_FROM:, 0], track[FIT_FROM:, 1])[2]
    assert abs(radius - 150.0) <= 15.0, f"fitted radius {radius:.1f}"


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("at", [200, 203, 207, 211])
def test_at_a_new_command_the_legs_in_the_air_get_both_tokens(program, robot, at):
    """Section 3.6.2: "when a new turning center is defined, legs that are in the air
    receive two tokens so they can be immediately moved to the new AEP" (commands at
    several phases of the gait: some with legs in the air, some without)."""
    session = program.bind(seed=0, log=None, sim_options={"robot": robot})
    session.run(at)
    session.inject("HeadingControl", "command", Vec(0.0, 0.0))
    before = session.register("TokenAssignment", "assignments")
    for _ in range(5):
        air = [leg for leg in range(1, 7) if not session.sensors[f"leg[{leg}].contact"]]   # what the slice reads
        session.step()
        if session.register("TokenAssignment", "assignments") > before:
            break
    assert session.register("TokenAssignment", "assignments") == before + 1
    tokens = session.register("TokenAssignment", "t")
    assert all(tuple(tokens[leg - 1]) == (True, True) for leg in air)


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_new_command_never_doubles_a_token(program, robot):
    """A token that a step passes just before a new assignment arrives is one the
    assignment gives anew: whatever the phase of the gait at the command, the managers
    hold at most one of each of the six shared tokens (two would let both neighbours
    of a pair step together, against Rule 3.1)."""
    for at in range(200, 212):
        session = program.bind(seed=0, log=None, sim_options={"robot": robot})
        session.run(at)
        session.inject("HeadingControl", "command", Vec(0.0, 0.0))
        for _ in range(20):
            session.step()
            held = sum(session.register(f"TokenManager[{leg}]", side) for leg in range(1, 7)
                       for side in ("tp", "tn"))
            assert held <= 6, f"{held} tokens {session.slice - at} slices after a command at {at}"
