"""The scenarios of pcbl/genghis/scenarios.py (issue 3, item 7): each one passes with the
complete Genghis controller, each check can fail (the layers that do the work
switched off, or the wrong controller), and the criteria read the run correctly."""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import pytest
from conftest import CONTROLLERS

from pcbl import api
from pcbl.core.values import Vec
from pcbl.genghis import scenarios


@pytest.fixture
def program(compiled) -> Callable[..., api.Program]:
    """``program(name="genghis.pcbl")``: controllers/genghis/NAME, compiled once per
    session (``conftest.compiled``)."""
    return lambda name="genghis.pcbl": compiled(CONTROLLERS / "genghis" / name)


def failed(report: scenarios.Report) -> dict:
    return {r["name"]: r["values"] for r in report.results if not r["passed"]}


# -- every scenario passes ------------------------------------------------------------

@pytest.mark.parametrize("name", ["step-climb", "settle-step", "settle-hole", "obstacle",
                                  "inversion"])
def test_the_scenario_passes_with_the_complete_controller(name, program):
    report = scenarios.run(program(), scenarios.get(name))
    assert report.passed, failed(report)
    assert all(run.summary["falls"] == 0 for run in report.runs)


@pytest.mark.slow
def test_walking_on_20_seeds_of_abrupt_terrain_never_falls(program):
    report = scenarios.run(program(), scenarios.get("abrupt"))
    assert [run.seed for run in report.runs] == list(range(20))
    assert report.passed, failed(report)


def test_the_step_is_one_leg_length_and_the_robot_goes_up_and_down_it(program):
    report = scenarios.run(program(), scenarios.get("step-climb"))
    assert report.options["step_height"] == 80.0
    heights = [f.height for f in report.runs[0].frames]
    assert max(heights) > 80.0 + 40.0              # on the top, clear of it
    assert report.runs[0].frames[-1].ground == (0.0,) * 6   # down again, past the step


# -- each check can fail --------------------------------------------------------------

def test_without_the_walking_layers_the_step_is_not_climbed(program):
    report = scenarios.run(program(), scenarios.get("step-climb"), upto="posture")
    assert set(failed(report)) == {"highest underside", "final x"}
    assert report.to_json()["upto"] == "posture"          # what ran, not the scenario's
    assert "layers up to posture" in scenarios.format_report(report)


def test_released_on_a_block_the_leg_layer_alone_leaves_a_foot_at_its_limit(program):
    """Released, leg 1 stands on the block at the top of its workspace; the posture
    balances (and the terrain layer) move the body so that it has room again."""
    report = scenarios.run(program(), scenarios.get("settle-step"), upto="legs")
    assert set(failed(report)) == {"least room of a foot to its workspace's limits"}
    assert report.runs[0].frames[-1].sensors["leg[1].z"] == 0.0


def test_released_over_a_hole_the_posture_layer_alone_leaves_a_foot_hanging(program):
    report = scenarios.run(program(), scenarios.get("settle-hole"), upto="posture")
    assert "feet down at the end" in failed(report)
    assert not report.runs[0].frames[-1].sensors["leg[1].contact"]


def test_released_over_a_hole_one_foot_hangs_and_ends_at_its_bottom(program):
    report = scenarios.run(program(), scenarios.get("settle-hole"))
    first, last = report.runs[0].frames[0], report.runs[0].frames[-1]
    assert [first.sensors[f"leg[{leg}].contact"] for leg in range(1, 7)] == [False] + [True] * 5
    assert last.ground[0] == -80.0 and last.sensors["leg[1].contact"]
    assert last.height < 80.0 - 20.0               # the body went down to let it reach


@pytest.mark.parametrize("length", [150.0, 175.0, 200.0])
@pytest.mark.parametrize("at", [50.0, 60.0, 70.0, 80.0])
def test_over_any_hole_too_wide_to_step_out_of_the_foot_ends_at_its_bottom(at, length, program):
    """Leg 1's foot (world x 150) over holes from ``at`` to ``at + length``: its
    foothold searches (to the end of its workspace, 45 behind) cannot step out of
    them, and the settling works wherever the hole's edges lie, not in the scenario's
    geometry alone.  (With the hole from 90 the searches find its near edge: another
    case.)"""
    report = scenarios.run(program(), scenarios.get("settle-hole"),
                           options={"feature_at": at, "hole_length": length})
    assert report.passed, failed(report)


def test_over_a_hole_the_whiskers_touch_the_ground_ahead_and_the_body_stays_down(program):
    """The body lowered and pitched for the foot in the hole brings the whiskers to
    the ground ahead; ObstacleClimbing does not raise the body then (it would take
    the foot off the bottom it reached, and the descent would start again)."""
    run = scenarios.run(program(), scenarios.get("settle-hole")).runs[0]
    touching = [k for k, f in enumerate(run.frames)
                if f.sensors["whisker[1]"] or f.sensors["whisker[2]"]]
    assert len(touching) > 100
    assert run.session.register("ObstacleClimbing", "was") == 0.0
    assert max(f.height for f in run.frames[touching[0]:]) < 80.0 - 20.0


def test_the_tripod_controller_cannot_take_a_direction_inversion(program):
    with pytest.raises(ValueError, match="HeadingControl.command"):
        scenarios.run(program("tripod.pcbl"), scenarios.get("inversion"))


def test_an_inversion_given_late_in_a_step_is_not_undone(program):
    """The heading command needs slices to reach the token managers: legs about to
    touch down land forward; the undo criterion sees it."""
    base = scenarios.get("inversion")
    late = dataclasses.replace(base, commands=(scenarios.Command(
        100, "HeadingControl", "command", Vec(-1.0, -1.0)),))
    report = scenarios.run(program(), late, slices=130)
    assert "legs in the air at the inversion: x at lift-off, foremost, at touchdown" \
        in failed(report)


def test_legs_in_the_air_at_the_inversion_undo_their_step(program):
    report = scenarios.run(program(), scenarios.get("inversion"))
    run = report.runs[0]
    k = run.inject_slice
    assert k >= 100
    up = [leg for leg in range(1, 7) if not run.frames[k].sensors[f"leg[{leg}].contact"]]
    assert up and all(run.frames[k - 1].sensors[f"leg[{leg}].contact"] for leg in up)
    assert run.session.register("TokenAssignment", "assignments") == 2


def test_the_obstacle_makes_only_the_left_legs_retract(program):
    report = scenarios.run(program(), scenarios.get("obstacle"))
    events = scenarios.retract_events(report.runs[0])
    assert all(events[leg] >= 1 for leg in (1, 3, 5))
    assert all(events[leg] == 0 for leg in (2, 4, 6))
    assert report.runs[0].summary["collisions"] >= sum(events.values())


# -- the criteria ----------------------------------------------------------------------

def test_foothold_tilt_of_one_raised_foot():
    """Leg 1 (front left) 80 up, the others on the floor: the least-squares plane
    rises toward the front and the left."""
    frame = scenarios.Frame({f"leg[{leg}].x": 0.0 for leg in range(1, 7)}, 0.0, 0.0, 0.0,
                            80.0, (80.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    u = [150.0, 150.0, 0.0, 0.0, -150.0, -150.0]
    v = [130.0, -130.0] * 3
    pitch, roll = scenarios.foothold_tilt(frame, u, v)
    assert pitch == pytest.approx(math.atan(80.0 * 150.0 / (4 * 150.0 ** 2)))
    assert roll == pytest.approx(math.atan(80.0 * 130.0 / (6 * 130.0 ** 2)))


def test_the_same_scenario_gives_the_same_report(program):
    a = scenarios.run(program(), scenarios.get("obstacle")).to_json()
    b = scenarios.run(program(), scenarios.get("obstacle")).to_json()
    assert a == b and a["passed"] and a["sim"] == "genghis"


def test_unknown_scenario_names_the_scenarios():
    with pytest.raises(ValueError, match="step-climb"):
        scenarios.get("stairs")


def test_the_report_text_says_what_passed(capsys, program):
    report = scenarios.run(program(), scenarios.get("step-climb"), slices=50)
    text = scenarios.format_report(report)
    assert "[pass] falls: 0" in text and "[FAIL] final x" in text
    assert text.endswith("step-climb: FAILED")


def test_the_released_posture_is_put_down_as_on_flat_ground():
    """posture=released (sim2d/genghis.py): body level at its nominal height over the
    ground under its centre, feet 80 below it or on higher ground, hanging over lower
    ground; the neutral posture instead lowers the body until every foot reaches."""
    from sim2d import genghis

    hole = {"terrain": "hole", "hole_depth": 80.0, "feature_at": 100.0, "hole_length": 150.0}
    released = genghis.create(posture="released", **hole)
    height, pitch, roll = released.plane        # the feet's springs give a little
    assert 80.0 - 12.0 < height <= 80.0 and abs(pitch) < 0.02 and abs(roll) < 0.02
    assert released.contact == [False] + [True] * 5 and released.z == [-80.0] * 6
    neutral = genghis.create(posture="neutral", **hole)
    assert all(neutral.contact) and neutral.plane[0] < 80.0 - 20.0
    block = genghis.create(posture="released", terrain="obstacle", obstacle_height=80.0,
                           feature_at=120.0, obstacle_length=60.0)
    assert all(block.contact) and block.z == [0.0] + [-80.0] * 5
    with pytest.raises(ValueError, match="random, neutral, released"):
        genghis.create(posture="dropped")


def test_a_scenario_refuses_a_program_for_another_robot(capsys):
    """A cart program on a Genghis scenario ran, and faulted on `no entry 'position'`."""
    from pcbl.cli import main

    cart = str(CONTROLLERS / "examples" / "cart_bumper.pcbl")
    assert main(["run", cart, "--scenario", "abrupt"]) == 2
    err = capsys.readouterr().err
    assert "runs on genghis" in err and "a program for cart (`robot cart`)" in err
