"""Terrain adaptation of the Argos controller (sections 3.5 and 3.7.1, Figures 3.13,
3.14, 3.19): per leg Retract (a swinging foot that collides moves back, lifts higher
and reissues its step) and FootholdSearch (a foot at the bottom of its workspace
without ground steps again around its AEP); LegDescent's ground accommodation (a foot
that touches nothing or carries too little is lowered); the body positioning
mechanisms (SlopeAdaptation, ObstacleClimbing, ObstacleDescending) that shift the
balances' reference through the posture layer's ReferenceModification.

What the dissertation promises and what is measured now (argos, 1000 slices, seeds
0-19, argos.pcbl; before this layer's fixes in brackets):

* the 20 cm step of Figure 3.19 (5 cm above what a leg reaches from the reference
  position): climbed in 20 of 20 seeds from random postures, all 20 with no fall
  [before a swing on rough ground ended where its foot stood (LegDescent): 19 with
  no fall, 1 fall; before the body's pitch was tilted further toward the end
  of a leg in trouble while the feet held that end up or down (ObstacleDescending,
  ObstacleClimbing): climbed in 19, 18 with no fall, 4 falls; before the simulator
  told a foot that lands high and presses its corner of the body up from the body
  tipping onto it: climbed in 20, 16 with no fall, 4 falls; before a foot on the
  ground that carries too little was
  lowered in small steps (LegDescent): 11 with no fall, 10 falls; before this
  layer's fixes: 3-21 falls in every run, 224 in all]; from the reference posture
  with no fall (a run that does not depend on the seed) [10 falls].  So "climbed with
  no fall in 90 % of the seeds" holds (the test below);
* a slope of 0.15 rad: walked up to the top and along it with no fall, both robots,
  all 20 seeds from random postures [falls in 19 runs of the Argos, 37 in all, and
  in 14 of the spider, 23];
* a hole under the left feet: the gait no longer deadlocks [it stopped at x = 56
  cm]: the legs over it search footholds beside it and the body tilts toward them,
  and the layers below path planning reach x = 115-162 cm in 1000 slices (seeds 0-5,
  random postures) with no fall [109-190]; with the path-planning layer the robot
  turns back in 1 of 20 seeds [4] (it takes the front foot's searches over the hole
  for a cliff), reaches x = 111-162 in the others [92-190], x = 269 from the
  reference posture, over the hole (the test below) [150]; no fall [one: seed 8,
  the underside on the ground after the turn].

'Climbed' (from the options): at some slice the body centre is over the step's top
(feature_at <= x <= feature_at + feature_length) with the underside above the top
(height > step_height), and the run ends with the body centre beyond the far edge.
"""
from __future__ import annotations

import re

import pytest
from conftest import CONTROLLERS

from pcbl import api
from pcbl import scenarios as shared
from pcbl.argos import scenarios

TOP = CONTROLLERS / "argos" / "argos.pcbl"
LEGS = range(1, 7)
AT, LENGTH, STEP = 80.0, 60.0, 20.0          # the simulator's defaults (docs/robots.md)


@pytest.fixture
def program(compiled) -> api.Program:
    return compiled(TOP)


def run(program: api.Program, seed: int, slices: int = 1000, **options):
    """Summary, smallest margin, falls seen, the highest underside over the step's top
    while the body centre is over it, and the collisions then the heights of each
    foot (per slice)."""
    session = program.bind(seed=seed, log=None, sim_options=options)
    margin, fallen, on_top = float("inf"), 0, float("-inf")
    feet = []
    for _ in range(slices):
        session.step()
        s = session.sensors
        margin = min(margin, s["stability_margin"])
        fallen += s["fallen"]
        if AT <= s["position_x"] <= AT + LENGTH:
            on_top = max(on_top, session.summary()["height"])
        feet.append([(s[f"leg[{i}].collision"], s[f"leg[{i}].contact"], s[f"leg[{i}].z"]) for i in LEGS])
    return session.summary(), margin, fallen, on_top, feet


def climbed(summary, on_top) -> bool:
    return on_top > STEP and summary["x"] > AT + LENGTH


# -- the behaviors ---------------------------------------------------------------------

def test_the_terrain_adaptation_behaviors(program):
    kinds = {re.sub(r"\[.*", "", name) for name in program.instances}
    assert {"Retract", "FootholdSearch", "SlopeAdaptation", "ObstacleClimbing",
            "ObstacleDescending", "ReferenceModification"} <= kinds
    for kind in ("Retract", "FootholdSearch"):
        assert [f"{kind}[{leg}]" for leg in LEGS] == [i for i in program.instances if i.startswith(kind + "[")]


# -- the step of Figure 3.19 -------------------------------------------------------------

def test_a_colliding_foot_retracts_and_steps_higher(program):
    """Leg collision avoidance: after a swinging foot collides with the step face it
    is, a few slices later and still in the air, higher than where it collided."""
    _, _, _, _, feet = run(program, 0, slices=300, terrain="step")
    raised = total = 0
    for t in range(len(feet) - 3):
        for i in range(6):
            hit, contact, z = feet[t][i]
            if hit and not contact and not feet[t + 1][i][0]:
                total += 1
                later = [feet[u][i] for u in range(t + 1, t + 4) if not feet[u][i][1]]
                raised += any(zz > z + 1.0 for _, _, zz in later)
    assert total > 0
    assert raised >= 0.8 * total


@pytest.mark.slow
@pytest.mark.parametrize("posture,seed", [("reference", 0), ("random", 0), ("random", 1)])
def test_the_body_gets_over_a_step_higher_than_a_leg_reaches(program, posture, seed):
    """Figure 3.19's 20 cm step (workspace_z_max is 15): the body ends up on the top
    (the underside above it) and beyond the far edge; falls are counted by the next
    test."""
    summary, _, _, on_top, _ = run(program, seed, terrain="step", posture=posture)
    assert climbed(summary, on_top), (summary["x"], on_top)


@pytest.mark.slow
def test_from_the_reference_posture_the_step_is_climbed_with_no_fall(program):
    summary, margin, fallen, on_top, _ = run(program, 0, terrain="step")
    assert climbed(summary, on_top), (summary["x"], on_top)
    assert fallen == 0 and summary["falls"] == 0 and margin > 0.0


@pytest.mark.slow
def test_the_step_is_climbed_with_no_fall_in_90_percent_of_the_seeds(program):
    """Issue 11's target, over the scenarios' 20 seeds."""
    good = 0
    for seed in range(20):
        summary, margin, fallen, on_top, _ = run(program, seed, terrain="step", posture="random")
        good += climbed(summary, on_top) and fallen == 0 and margin > 0.0
    assert good >= 18


# -- slope and hole ----------------------------------------------------------------------

@pytest.mark.slow
def test_it_walks_up_a_slope(program):
    summary, _, _, _, _ = run(program, 0, terrain="slope")
    assert summary["x"] > AT + LENGTH + 100.0    # up the rise and on along the top


@pytest.mark.slow
@pytest.mark.parametrize("robot,posture,seed", [("argos", "reference", 0), ("argos", "random", 1),
                                                ("spider", "random", 2)])
def test_on_a_slope_there_is_no_fall(program, robot, posture, seed):
    summary, margin, fallen, _, _ = run(program, seed, terrain="slope", robot=robot, posture=posture)
    assert fallen == 0 and summary["falls"] == 0 and margin > 0.0
    assert summary["x"] > AT + LENGTH + 100.0


@pytest.mark.slow
def test_it_crosses_a_hole_under_one_side_with_no_fall(program):
    summary, margin, fallen, _, _ = run(program, 0, terrain="hole")
    assert fallen == 0 and margin > 0.0
    assert summary["x"] > AT + LENGTH + 50.0


# -- rough ground: where a swing ends ---------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("terrain,seed,slices", [("abrupt", 1, 500), ("step", 19, 1000)])
def test_on_rough_ground_a_swing_ends_where_the_foot_stood_and_lands_with_no_fall(
        program, terrain, seed, slices):
    """LegDescent on rough ground (a foot more than APPROACH off the plane of the
    others): the swing ends where the foot stood and descends LEAD a slice from there.
    Both runs fell when a swinging foot came down at the full descent speed to a
    target below the ground the plane of the other feet predicted (abrupt seed 1,
    slice 111: 3.35 cm below, pressed in 2.45 cm, the body tipped onto foot 1; the
    step's seed 19, slice 328: leg 3 landed high coming down the far side and lifted
    the body off leg 1)."""
    summary, margin, fallen, _, _ = run(program, seed, slices=slices, terrain=terrain,
                                        posture="random")
    assert fallen == 0 and summary["falls"] == 0 and margin > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("seed", [11, 15])
def test_rough_ground_seen_by_one_foot_holds_for_the_steps_of_every_leg(program, seed):
    """RoughGround: a foot found more than APPROACH off the plane of the others marks
    the ground rough for every leg's step for MEMORY slices, and a swing on rough
    ground ends APPROACH above where its foot stood.  Both runs fell after a step
    that looked smooth (its foot and the others on one plane) came down at the full
    descent speed to where its foot stood, on a cell higher than that in the body
    frame: seed 11, leg 6 at slice 153 (1.5 cm) lifted leg 4 off, then leg 3 at 155
    (2.8 cm) tipped the body; seed 15, leg 5 at slice 388 (the body had moved
    during the swing) lifted leg 3 off as legs 1 and 4 lifted, a fall at 390."""
    summary, margin, fallen, _, _ = run(program, seed, slices=500, terrain="abrupt",
                                        posture="random")
    assert fallen == 0 and summary["falls"] == 0 and margin > 0.0


# -- standing: the settle scenarios ----------------------------------------------------

def settled(program: api.Program, name: str, seeds: tuple[int, ...]) -> dict:
    """The criteria of the Argos scenario ``name`` that failed on ``seeds``, with their
    values (none: every one passed)."""
    report = shared.run(program, scenarios.get(name), seeds=seeds)
    return {r["name"]: r["values"] for r in report.results if not r["passed"]}


@pytest.mark.slow
def test_on_a_block_the_body_pitches_as_its_footholds_and_comes_to_rest(program):
    # seeds 14, 19: pitched 0.111 and 0.136 (the block's 20 cm over the reference
    # rows, 0.125) against footholds of 0.086 and 0.095; seed 14 rose and came back
    # down for a cramped foot in a cycle of some 70 slices
    assert settled(program, "settle-step", (14, 19)) == {}


@pytest.mark.slow
def test_over_a_hole_the_body_comes_down_until_every_foot_stands_with_room(program):
    # seeds 8, 12, 13, 18: leg 1 never found the bottom again, or the body rose and
    # came down for it without end; 18, 19: a foot within 3 cm of its workspace's
    # bottom or top
    assert settled(program, "settle-hole", (8, 12, 13, 18, 19)) == {}
