"""The Genghis II controller in PCBL (controllers/genghis/): checks, walking, the
rules of the token gait, the tripod gait, running layer by layer, determinism, and a
few scenarios (a hole, an obstacle, a direction inversion, turns and arcs).

The numbers asserted are loose bounds on what the controller does now (see the
module docstrings of the .pcbl files); they catch a controller that stops walking,
falls, or breaks a gait rule."""
from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from conftest import CONTROLLERS

from pcbl import api
from pcbl.core.source import PCBLError
from pcbl.core.values import Vec
from pcbl.genghis import gait
from pcbl.lang import layers

HERE = CONTROLLERS / "genghis"
FILES = sorted(p.name for p in HERE.glob("*.pcbl"))
PROGRAMS = ("genghis.pcbl", "tripod.pcbl", "tokens_no_ccn.pcbl")
NEIGHBOURS = {leg: gait.neighbours(leg) for leg in gait.LEGS}


@pytest.fixture
def program(compiled) -> Callable[..., api.Program]:
    """``program(name, upto=None)``: controllers/genghis/NAME (cut to the layers up to
    ``upto``), compiled once per session (``conftest.compiled``)."""
    return lambda name, upto=None: compiled(HERE / name, upto)


@pytest.fixture
def run(program) -> Callable[..., api.Session]:
    """``run(name, slices, seed=0, upto=None, **options)``: a session of the program
    on its robot (with simulator ``options``), run for ``slices``."""
    def run_program(name: str, slices: int, seed: int = 0, upto: str | None = None,
                    **options) -> api.Session:
        session = program(name, upto).bind(seed=seed, log=None, **options)
        session.run(slices)
        return session

    return run_program


def contacts(sensors) -> dict[int, bool]:
    return {leg: sensors[f"leg[{leg}].contact"] for leg in gait.LEGS}


# -- the files -----------------------------------------------------------------------

def test_all_the_controller_files_are_there():
    for name in ("legs.pcbl", "posture.pcbl", "posture2dof.pcbl", "terrain.pcbl", "gait.pcbl",
                 "heading.pcbl", "path.pcbl") + PROGRAMS:
        assert name in FILES


@pytest.mark.parametrize("name", FILES)
def test_every_controller_file_checks_without_errors(name, program):
    linked = program(name).linked          # pcbl.load: checked (no errors) and compiled
    assert linked.robot is not None and linked.robot.name == "genghis"


@pytest.mark.parametrize("name", PROGRAMS)
def test_the_complete_controllers_have_no_warnings(name, program):
    linked = program(name).linked
    assert [d.render(linked.sources) for d in linked.diagnostics] == []


def test_the_layers_in_include_order(program):
    assert program("genghis.pcbl").layers == [
        "legs", "posture2dof", "posture", "terrain", "gait", "heading", "path"]
    assert program("tripod.pcbl").layers == ["legs", "posture2dof", "posture", "terrain", "tripod"]


# -- walking -----------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_token_gait_walks_forward_without_falls_on_flat_ground(seed, run):
    s = run("genghis.pcbl", 300, seed)
    summary = s.summary()
    assert summary["falls"] == 0 and not s.faults
    assert summary["distance"] > 6.0 * 300
    assert abs(summary["heading"]) < 0.1


def test_on_flat_ground_the_token_gait_is_as_fast_as_the_tripod_gait(run):
    """A tripod cycle is 7 slices: the lift, 5 slices of descent under the servo's
    speed limit, and one slice for the gait's decision to reach Step (one hop): 48 to
    50 units per cycle, near 7 units a slice (the dissertation: 6 slices, ~8)."""
    def speed(name):
        return sum(run(name, 300, seed).summary()["distance"] for seed in range(4)) / (4 * 300)
    tokens, tripod = speed("genghis.pcbl"), speed("tripod.pcbl")
    assert tokens > 6.3 and tripod > 6.3
    assert abs(tokens - tripod) < 0.05 * tripod


@pytest.mark.parametrize("name", ["genghis.pcbl", "tripod.pcbl"])
def test_both_gaits_walk_on_abrupt_terrain_without_falls(name, run):
    """Seeds 0-7, 200 slices each: no fall at all, and at least 1.8 units a slice
    (issue 3, item 7; the 20-seed, 500-slice measurement is in docs/results.md)."""
    falls = distance = 0.0
    for seed in range(8):
        s = run(name, 200, seed, terrain="abrupt")
        assert not s.faults
        falls += s.summary()["falls"]
        distance += s.summary()["distance"]
    assert falls == 0
    assert distance > 1.8 * 200 * 8


def test_on_flat_ground_the_token_gait_becomes_a_tripod_gait(program):
    """After a few steps the legs of each tripod step together (Figure 3.29); now
    and then one leg goes a slice ahead of the other two of its tripod (a free gait:
    it steps as soon as its neighbours are down, Figure 3.24 mark C)."""
    s = program("genghis.pcbl").bind(seed=3, log=None)
    lifts = []
    before = contacts(s.sensors)
    for t in range(200):
        s.step()
        now = contacts(s.sensors)
        up = frozenset(l for l in gait.LEGS if before[l] and not now[l])
        if up and t > 60:
            lifts.append(up)
        before = now
    assert all(any(group <= tripod for tripod in gait.TRIPODS) for group in lifts)
    for tripod in gait.TRIPODS:
        assert frozenset().union(*(g for g in lifts if g <= tripod)) == tripod


def test_the_tripod_controller_alternates_the_two_tripods(program):
    s = program("tripod.pcbl").bind(seed=1, log=None)
    lifts, before = [], contacts(s.sensors)
    for _ in range(150):
        s.step()
        now = contacts(s.sensors)
        up = frozenset(l for l in gait.LEGS if before[l] and not now[l])
        if up:
            lifts.append(up)
        before = now
    assert len(lifts) >= 10
    assert all(group in gait.TRIPODS for group in lifts)
    assert all(a != b for a, b in itertools.pairwise(lifts))        # 1 4 5, 2 3 6, 1 4 5, ...
    assert s.summary()["falls"] == 0 and s.summary()["distance"] > 6.0 * 150


@pytest.mark.parametrize("terrain", ["flat", "abrupt"])
def test_rule_3_1_the_token_managers_never_step_two_neighbours_at_once(terrain, program):
    """A token manager is stepping from its trigger until its leg is down again;
    no two neighbours ever are (Rule 3.1); on flat ground no two neighbouring feet
    are ever off the ground together either."""
    s = program("genghis.pcbl").bind(seed=4, log=None, terrain=terrain)
    for _ in range(250):
        s.step()
        stepping = {l for l in gait.LEGS if s.register(f"TokenManager[{l}]", "phase") != 0}
        assert not any(set(NEIGHBOURS[l]) & stepping for l in stepping), stepping
        if terrain == "flat":
            up = {l for l, c in contacts(s.sensors).items() if not c}
            assert gait.rule_3_1_holds(up), up


@pytest.mark.parametrize("seed", [0, 3, 7, 11])
def test_the_initial_tokens_are_those_of_pcbl_gait(seed, program):
    """Tokens by leg position (ties to 1, 4, 5), then the CCN adjustment; without
    the adjustment in tokens_no_ccn.pcbl."""
    for name, adjust in (("genghis.pcbl", True), ("tokens_no_ccn.pcbl", False)):
        s = program(name).bind(seed=seed, log=None)
        advance = {l: s.sensors[f"leg[{l}].x"] for l in gait.LEGS}
        s.run(2)
        state = s.register("TokenAssignment", "state")
        assert state == gait.initial_state(advance, adjust=adjust)
        if adjust:
            assert gait.ccn(state) == 3


@pytest.mark.slow
def test_without_the_ccn_adjustment_the_gait_is_slower_when_the_ccn_is_not_3(program, run):
    slower = 0
    for seed in range(12):
        s = program("genghis.pcbl").bind(seed=seed, log=None)
        advance = {l: s.sensors[f"leg[{l}].x"] for l in gait.LEGS}
        if gait.ccn(gait.tokens_from_positions(advance)) == 3:
            continue
        with_ccn = run("genghis.pcbl", 300, seed).summary()["distance"]
        without = run("tokens_no_ccn.pcbl", 300, seed).summary()["distance"]
        assert without < 0.9 * with_ccn
        slower += 1
    assert slower >= 4


def test_the_same_seed_gives_the_same_run_bit_for_bit(run):
    a = run("genghis.pcbl", 150, 5, terrain="abrupt").summary()
    b = run("genghis.pcbl", 150, 5, terrain="abrupt").summary()
    assert a == b
    assert run("genghis.pcbl", 150, 6, terrain="abrupt").summary()["distance"] != a["distance"]


# -- layer by layer (--upto) ---------------------------------------------------------------

def test_upto_legs_stands_still(program, run):
    s = run("genghis.pcbl", 60, 2, upto="legs")
    start = program("genghis.pcbl").bind(seed=2, log=None).sensors
    assert s.summary()["distance"] == 0.0 and s.summary()["falls"] == 0
    assert all(s.sensors[f"leg[{l}].x"] == start[f"leg[{l}].x"] for l in gait.LEGS)
    assert sorted(i.split("[")[0] for i in program("genghis.pcbl", "legs").instances) \
        == ["LegPosition"] * 6


def test_upto_posture_balances_the_body_over_its_feet(program, run):
    start = program("genghis.pcbl").bind(seed=2, log=None).sensors
    s = run("genghis.pcbl", 60, 2, upto="posture")

    def mean_x(sensors):
        return sum(sensors[f"leg[{l}].x"] for l in gait.LEGS) / 6

    assert abs(mean_x(start)) > 10 > abs(mean_x(s.sensors))   # x balance: centred
    assert s.summary()["falls"] == 0 and all(contacts(s.sensors).values())
    assert all(s.register(f"Balance[{d}]", "balanced") for d in ("x", "z", "pitch", "roll", "yaw"))
    assert s.summary()["steps_per_leg"] == {l: 0 for l in gait.LEGS}


def test_upto_terrain_accommodates_a_foot_over_a_hole(run):
    """Leg 1 starts over a hole out of its reach: it descends to the bottom of its
    workspace, searches for a foothold nearby and settles on it; no walking."""
    s = run("genghis.pcbl", 120, 0, upto="terrain", terrain="hole", posture="neutral",
            feature_at=120.0)
    assert all(contacts(s.sensors).values()) and s.summary()["falls"] == 0
    assert s.register("FootholdSearch[1]", "searches") >= 1
    assert abs(s.summary()["distance"]) < 30


def test_a_foothold_search_widens_to_the_end_of_the_workspace(run):
    """Leg 1 starts over a hole 90 long, out of its reach, whose near edge is 40
    behind it: the search steps progressively wider until it finds the ground there
    (section 3.5.1), beyond the 36 of the offsets that once stopped there."""
    s = run("genghis.pcbl", 200, 0, upto="terrain", terrain="hole", posture="neutral",
            feature_at=110.0, hole_length=90.0)
    assert all(contacts(s.sensors).values()) and s.summary()["falls"] == 0
    assert s.sensors["leg[1].x"] < -36.0 + 10.0     # (the body lowered, and moved a little)
    assert s.register("FootholdSearch[1]", "searches") >= 6


def test_one_legs_advance_moves_the_body(program):
    """A single leg stepping to the front of its workspace moves the mean of the feet
    by 7.5, under the x balance's activation threshold; the step forces the balance,
    so the body advances while the leg is in the air ("the reaction of the balance
    behavior to the advance movements of the leg makes the robot advance", section
    3.7.2)."""
    s = program("genghis.pcbl", "terrain").bind(seed=0, log=None, posture="neutral")
    s.run(5)
    s.inject("Step[2]", "aep", 45.0)
    s.inject("Step[2]", "trigger", True)
    s.run(15)
    assert s.summary()["distance"] > 10.0 and s.summary()["falls"] == 0
    assert s.sensors["leg[2].contact"] and s.sensors["leg[2].x"] == 45.0
    assert all(s.sensors[f"leg[{leg}].x"] < -10.0 for leg in (1, 3, 4, 5, 6))


def test_a_foot_without_ground_descends_at_one_speed_the_servos(program):
    """Released over a hole, leg 1's foot descends to the bottom of its workspace
    at the servo's descent speed, one speed all the way (the dissertation's
    simulated step descends "until it touches the ground" in 5 slices: 40 at 8 a
    slice, section 3.7.2)."""
    s = program("genghis.pcbl", "terrain").bind(
        seed=0, log=None, terrain="hole", posture="released", feature_at=100.0,
        hole_length=150.0, hole_depth=80.0)
    zs = []
    for _ in range(7):
        s.step()
        zs.append(s.sensors["leg[1].z"])
    speed = s.robot.options.descent_speed
    assert [b - a for a, b in itertools.pairwise(zs[1:6])] == [-speed] * 4
    assert zs[-1] == -118.0                      # Z_BOTTOM


@pytest.mark.parametrize("layer", ["gait", "heading", "path"])
def test_upto_gait_and_above_walk(layer, run):
    s = run("genghis.pcbl", 200, 1, upto=layer)
    assert s.summary()["distance"] > 6.0 * 200 and s.summary()["falls"] == 0


def test_upto_an_unknown_layer_names_the_layers(program):
    with pytest.raises(PCBLError) as info:
        layers.upto(program("genghis.pcbl").linked, "gaits")
    text = info.value.render()
    assert "unknown layer `gaits`" in text and "`gait`" in text and "`path`" in text


def test_upto_drops_a_top_level_switch_of_a_dropped_layer(program):
    cut = program("tokens_no_ccn.pcbl", "terrain")
    assert "NoCCNAdjustment" not in cut.instances and "TokenAssignment" not in cut.instances
    assert "NoCCNAdjustment" in program("tokens_no_ccn.pcbl", "gait").instances
    assert layers.upto(program("genghis.pcbl").linked, "posture").layers == (
        "legs", "posture2dof", "posture")


def test_a_re_step_of_a_leg_that_found_the_ground_is_dropped(run):
    """A foothold search (or a retract) re-steps a leg in the air; once its foot is
    on the ground the re-step is dropped, as its neighbours may be lifting now
    (Rule 3.1).  The search's advance is for that one step: the next step of the
    gait goes to the AEP again."""
    s = run("genghis.pcbl", 20, 0, upto="terrain", posture="neutral")

    def leg2():
        return (s.register("Step[2]", "steps"), s.register("Step[2]", "dropped"),
                s.sensors["leg[2].contact"], s.sensors["leg[2].x"])

    assert leg2() == (0, 0, True, 0.0)
    s.inject("Step[2]", "aep", 30.0)             # a search on the ground: no step
    s.inject("Step[2]", "search", True)
    s.run(3)
    assert leg2() == (0, 1, True, 0.0)
    s.inject("Step[2]", "trigger", True)         # the gait's step, neighbours down
    s.run(2)
    assert leg2()[:3] == (1, 1, False)
    s.inject("Step[2]", "aep", -30.0)            # in the air: it steps there
    s.inject("Step[2]", "search", True)
    s.run(1)
    steps, _, contact, x = leg2()
    assert steps == 2 and not contact and x < -25.0
    s.run(15)
    assert s.sensors["leg[2].contact"]
    s.inject("Step[2]", "trigger", True)
    s.run(1)
    steps, _, contact, x = leg2()
    assert steps == 3 and not contact and x > 20.0


def test_a_foothold_search_that_found_the_ground_does_not_lift_three_legs(run):
    """Abrupt ground of gait-speed seed 2: leg 2 is asked to step again (a foothold
    search or a retract) in a slice its foot is on the ground; the re-step is
    dropped.  (Before re-steps were dropped, posture 97, with the leg descent at 4
    a slice then, re-stepped leg 2 as its neighbours 1 and 4 stepped, and the robot
    fell at slice 355; with one descent speed posture 34 met the situation, and with
    the x balance forced at every step of the gait posture 29 does.)"""
    from pcbl.experiments.gait_speed import posture_seed

    seed = posture_seed(2, 29)
    s = run("genghis.pcbl", 360, seed, terrain="abrupt", hole_fraction=0.0)
    assert s.register("Step[2]", "dropped") >= 1
    assert s.summary()["falls"] == 0


def test_a_gait_step_of_an_unloaded_foot_waits_for_its_neighbours(run):
    """Abrupt ground of gait-speed seed 7, posture 19: at slice 186 leg 1's foot, on
    the ground, unloads as leg 3 lands (its contact reads false) while its neighbour
    2 is up; the token manager had triggered its step.  A gait step lifts a leg only
    with both neighbours down (Rule 3.1); the clause "a leg in the air steps at once"
    is for re-steps.  Before, leg 1 lifted at 187 and the robot fell at 188."""
    from pcbl.experiments.gait_speed import posture_seed

    s = run("genghis.pcbl", 200, posture_seed(7, 19), terrain="abrupt")
    assert s.summary()["falls"] == 0
    assert s.register("Step[1]", "held") >= 1


def test_a_translation_is_checked_again_on_the_support_that_executes_it(program):
    """LegPosition executes the body translation of gesture execution's moves only as
    far as the feet grounded in its own slice keep the stability margin: on the three
    feet of a tripod, 10 behind the reference, a translation of 45 (feet back) would
    bring the centre of gravity within 17 of the front edge; half of it keeps 37, so
    the feet move back 22.5, not to the end of the workspace."""
    s = program("tripod.pcbl", "legs").bind(seed=0, log=None, posture="neutral")
    s.run(2)
    for leg in gait.LEGS:
        s.inject(f"LegPosition[{leg}]", "position", Vec(-10.0, -80.0) if leg in (1, 4, 5)
                 else Vec(0.0, -40.0))
    s.run(3)
    assert contacts(s.sensors) == {1: True, 2: False, 3: False, 4: True, 5: True, 6: False}
    for leg in gait.LEGS:
        s.inject(f"LegPosition[{leg}]", "moves", [Vec(-45.0, 0.0)] * 6)
        s.inject(f"LegPosition[{leg}]", "translation", Vec(-45.0, 0.0))
    s.run(2)
    assert [s.sensors[f"leg[{leg}].x"] for leg in (1, 4, 5)] == [-32.5] * 3
    assert s.register("LegPosition[1]", "cuts") == 1 and s.summary()["falls"] == 0


def test_a_translation_checked_before_a_foot_unloaded_does_not_tip_the_tripod(run):
    """Abrupt ground of gait-speed seed 6, posture 14: with legs 2, 3 and 6 in the air,
    the x balance's translation was checked on feet 1, 3, 4 and 5 (leg 3 had just
    touched down, carrying 0.01), then leg 3 pressed in, leg 1 unloaded, and the
    translation, executed on feet 3, 4 and 5, tipped the robot over at slice 83.
    LegPosition checks it again on the feet grounded when it executes it: it cuts
    that translation, the first it cuts in this run, and the robot walks on."""
    from pcbl.experiments.gait_speed import posture_seed

    s = run("tripod.pcbl", 82, posture_seed(6, 14), terrain="abrupt")
    assert s.register("LegPosition[3]", "cuts") == 0
    s.run(1)
    assert s.register("LegPosition[3]", "cuts") == 1
    s.run(40)
    assert s.summary()["falls"] == 0


# -- heading control and scenarios --------------------------------------------------------

def test_a_direction_inversion_walks_back(program):
    """Legs in the air get both tokens and undo their step (Figure 3.26)."""
    s = program("genghis.pcbl").bind(seed=0, log=None)
    s.run(100)
    forward = s.summary()["distance"]
    s.inject("HeadingControl", "command", Vec(-1.0, -1.0))
    s.run(150)
    assert forward > 300
    assert s.summary()["distance"] < forward - 300
    assert s.summary()["falls"] == 0
    assert s.register("TokenAssignment", "assignments") == 2


def test_opposite_strokes_turn_in_place(program):
    s = program("genghis.pcbl").bind(seed=0, log=None)
    s.inject("HeadingControl", "command", Vec(1.0, -1.0))     # left forward, right back
    s.run(200)
    assert s.summary()["heading"] < -1.0                      # clockwise: to the right
    assert abs(s.summary()["distance"]) < 60 and s.summary()["falls"] == 0


@pytest.mark.parametrize("left, right", [(0.5, 1.0), (1.0, 0.0), (-1.0, -0.5)])
def test_an_arc_walks_the_radius_its_strokes_ask_for(program, left, right):
    """HeadingBalance yaws in the ratio of the strokes to the executed advance (the
    trajectory balance, section 3.6.2), so the walked radius is the strokes'
    (pcbl.genghis.scenarios.turning_radius), forward and backward; a constant yaw
    per slice walked 0.51 wider for (0.5, 1)."""
    from pcbl import trajectory
    from pcbl.genghis import scenarios

    s = program("genghis.pcbl").bind(seed=0, log=None, terrain="flat")
    s.inject("HeadingControl", "command", Vec(left, right))
    s.run(20)                                               # the transient
    poses = []
    for _ in range(300):
        s.step()
        poses.append(s.robot.pose)
    commanded = scenarios.turning_radius(left, right, scenarios.half_track(s.robot.options))
    walked = trajectory.circle_radius([p[0] for p in poses], [p[1] for p in poses])
    assert walked == pytest.approx(abs(commanded), rel=scenarios.RADIUS_TOLERANCE)
    # the left side strokes less (forward) or more (backward): a turn to the left
    turned = poses[-1][2] - poses[0][2]
    assert turned > 0.5 if left < right else turned < -0.5
    assert s.summary()["falls"] == 0


def test_strokes_of_opposite_signs_turn_without_an_advance_to_follow(program):
    """(1, -0.5) asks for too little advance to move the x balance: HeadingBalance
    yaws by a constant gesture there, as for turning in place, and the body turns."""
    s = program("genghis.pcbl").bind(seed=0, log=None, terrain="flat")
    s.inject("HeadingControl", "command", Vec(1.0, -0.5))
    s.run(300)
    assert s.summary()["heading"] < -1.0                      # clockwise: to the right
    assert s.summary()["falls"] == 0


def test_an_obstacle_at_the_left_makes_left_legs_retract(run):
    s = run("genghis.pcbl", 500, 0, terrain="obstacle")
    retracts = {l: s.register(f"Retract[{l}]", "count") for l in gait.LEGS}
    assert sum(retracts[l] for l in (1, 3, 5)) >= 2
    assert sum(retracts[l] for l in (2, 4, 6)) == 0
    assert s.summary()["collisions"] > 0 and s.summary()["distance"] > 400


def test_the_controllers_robot_constants_agree_with_the_simulator(program):
    """body.pcbl (and the 2-DOF posture layer) hold the robot's dimensions and leg
    stiffness as a controller of the real robot knows them; they must be those of
    the simulated robot (sim2d.genghis defaults)."""
    from sim2d import genghis
    from sim2d.legs import LEFT, hip_layout

    o = genghis.GenghisOptions()
    c = program("genghis.pcbl").linked.constants
    layout = hip_layout(o.hip_spacing, o.foot_offset)
    assert {leg: c["ROW"][leg] for leg in gait.LEGS} == {
        leg: layout[leg - 1][0] for leg in gait.LEGS}
    assert all((c["SIDE"][leg] > 0) == (leg in LEFT) for leg in gait.LEGS)
    assert c["FOOT_V"] == o.foot_offset and c["BODY_HALF"] == o.hip_spacing
    assert c["LEG_SPRING"] == o.compliance
    assert c["Z_REF"] == -o.height
    assert o.x_min <= -c["X_LIMIT"] < c["X_LIMIT"] <= o.x_max      # restricted workspace
    assert o.z_min <= c["Z_BOTTOM"] < c["Z_TOP"] <= o.z_max
    assert {leg: tuple(c["NEIGHBOURS"][leg]) for leg in gait.LEGS} == NEIGHBOURS


@pytest.mark.parametrize("command", [Vec(1.0, 0.3), Vec(-1.0, -1.0)])
def test_a_new_heading_never_doubles_a_token(command, program):
    """The token managers are the Argos's (controllers/shared/_token_circuit.pcbl): a
    token a step passes just before a new assignment arrives is one the assignment
    gives anew, so whatever the phase of the gait at the command the managers hold at
    most one of each of the six shared tokens (two would let both neighbours of a
    pair step together, against Rule 3.1)."""
    for at in range(100, 110):
        s = program("genghis.pcbl").bind(seed=0, log=None)
        s.run(at)
        s.inject("HeadingControl", "command", command)
        for _ in range(20):
            s.step()
            held = sum(s.register(f"TokenManager[{leg}]", side) for leg in gait.LEGS
                       for side in ("tp", "tn"))
            assert held <= 6, f"{held} tokens {s.slice - at} slices after a command at {at}"
