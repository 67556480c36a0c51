"""The Genghis heading scenarios of pcbl/genghis/scenarios.py (issue 11, item 7): the
commanded turning radius of a stroke command is the one the simulator walks, the
scenarios run and report their heading error, the random commands come from the seed,
and the radius criterion tells a good arc from a wide one."""
from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import pytest
from conftest import CONTROLLERS

from pcbl import trajectory
from pcbl.core.values import Vec
from pcbl.genghis import scenarios
from sim2d import genghis as sim
from sim2d.legs import LEFT, TRIPODS
from sim2d.robot import signal_key

B = scenarios.half_track(sim.GenghisOptions())


@pytest.fixture
def program(compiled):
    return compiled(CONTROLLERS / "genghis" / "genghis.pcbl")


def stroke_cycle(left: float, right: float, full: float = 25.0) -> list[dict]:
    """The simulator's tripod script (sim2d.genghis.tripod_script) with a stroke per
    side: each foot swings to +stroke and strokes back to -stroke of its side."""
    def target(leg: int, sign: float, z: float) -> tuple[float, float]:
        return sign * full * (left if leg in LEFT else right), z
    cycle = []
    for swing, stance in (TRIPODS, TRIPODS[::-1]):
        lifted = {signal_key("leg", i, "target"): target(i, 1.0, -40.0) for i in swing}
        lifted.update({signal_key("leg", i, "target"): target(i, -1.0, -80.0) for i in stance})
        lowered = {**lifted, **{signal_key("leg", i, "target"): target(i, 1.0, -80.0)
                                for i in swing}}
        cycle += [lifted] + [lowered] * 5
    return cycle


@pytest.mark.parametrize("left, right", [(0.5, 1.0), (1.0, 0.3), (1.0, 0.0)])
def test_the_simulator_walks_the_commanded_radius_of_exact_strokes(left, right):
    robot = sim.create(terrain="flat", posture="neutral")
    cycle = stroke_cycle(left, right)
    poses = []
    for k in range(20 * len(cycle)):
        robot.step(cycle[k % len(cycle)])
        poses.append(robot.pose)
    poses = poses[len(cycle):]                       # from the first full cycle on
    walked = trajectory.circle_radius([p[0] for p in poses], [p[1] for p in poses])
    commanded = scenarios.turning_radius(left, right, B)
    assert walked == pytest.approx(abs(commanded), rel=0.01)
    # positive: the turning centre at the left, the body turns counter-clockwise
    assert math.copysign(1.0, poses[-1][2] - poses[0][2]) == math.copysign(1.0, commanded)
    assert robot.falls == 0


def test_equal_strokes_go_straight_and_opposite_ones_turn_in_place():
    assert B == pytest.approx(130.0 + 3 * 150.0 ** 2 / (4 * 130.0))
    for strokes in [(1.0, 1.0), (-1.0, -1.0)]:
        assert trajectory.kind_of(scenarios.turning_radius(*strokes, B)) == "straight"
    assert scenarios.turning_radius(1.0, -1.0, B) == 0.0
    assert scenarios.turning_radius(0.5, 1.0, B) == pytest.approx(3 * B)
    assert scenarios.turning_radius(1.0, 0.5, B) == pytest.approx(-3 * B)


def test_the_heading_sequence_reports_its_heading_error(program):
    report = scenarios.run(program, scenarios.get("heading-sequence"), seeds=(0,))
    out = report.to_json()["runs"][0]
    error = out["heading_error"]
    assert [s["kind"] for s in error["segments"]] == \
        ["straight", "turn", "straight", "arc", "straight"]
    assert out["commands"] == [list(c) for c in scenarios.HEADING_SEQUENCE]
    assert out["falls"] == 0 and error["radius"] is not None
    assert report.passed, error["radius"]                # the arc within the tolerance
    radius = next(r for r in report.results if r["name"].startswith("largest relative radius"))
    assert radius["values"]["0"] == error["radius"]
    # the other scenarios' fields are all there
    assert set(scenarios.GENGHIS.run_json(report.runs[0])) < set(out)


def test_random_headings_report_the_commands_drawn_for_the_seed(program):
    report = scenarios.run(program, scenarios.get("random-headings"), seeds=(3,), slices=400)
    out = report.to_json()["runs"][0]
    drawn = [[c.slice, *c.value] for c in scenarios.random_headings(3, 400)]
    assert out["commands"] == drawn
    assert len(out["heading_error"]["segments"]) == len(drawn)


def test_random_headings_are_drawn_from_the_seed():
    first = scenarios.random_headings(0, 2000)
    assert first == scenarios.random_headings(0, 2000)
    assert first != scenarios.random_headings(1, 2000)
    slices = [c.slice for c in first]
    assert slices[0] == 0 and slices[-1] < 2000
    lo, hi = scenarios.INTERVAL
    assert all(lo <= b - a <= hi for a, b in itertools.pairwise(slices))
    lo, hi = scenarios.INNER
    for c in first:
        left, right = c.value
        assert (left, right) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0)] or \
            1.0 in (left, right) and lo <= min(left, right) <= hi


def arc_run(walked: float) -> scenarios.Run:
    """A run whose body went round a circle of radius ``walked`` to the left through
    1 radian, under the command (0.5, 1.0) given at slice 0."""
    n = 300
    frames = []
    for k in range(n + 1):
        phi = k / n
        frames.append(scenarios.Frame({}, walked * math.sin(phi), walked * (1 - math.cos(phi)),
                                      phi, 80.0, (0.0,) * 6))
    command = scenarios.Command(0, "HeadingControl", "command", Vec(0.5, 1.0))
    session = SimpleNamespace(robot=SimpleNamespace(options=sim.GenghisOptions()))
    return scenarios.Run(0, frames, {"falls": 0}, session, 0, [(0, command)])


@pytest.mark.parametrize("error, passes", [(0.05, True), (-0.05, True), (0.2, False),
                                           (-0.2, False)])
def test_the_radius_criterion_judges_the_walked_arc(error, passes):
    measured, ok = scenarios.follows_radius().measure(arc_run(3 * B * (1 + error)))
    assert measured == pytest.approx(abs(error), abs=1e-3)
    assert ok is passes
