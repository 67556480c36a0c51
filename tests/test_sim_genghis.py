"""Genghis II on the 2D ground: invariants a walking controller relies on."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from pcbl.core.values import Vec
from sim2d import genghis, registry
from sim2d.legs import LEFT, LEGS, RIGHT, TRIPODS, neighbours
from sim2d.options import OptionError
from sim2d.robot import Robot


def target(leg: int) -> str:
    return f"leg[{leg}].target"


def legs(sensors, field):
    return [sensors[f"leg[{i}].{field}"] for i in LEGS]


def run_script(robot, script, slices):
    trajectory = []
    for k in range(slices):
        trajectory.append(robot.step(script[k % len(script)]))
    return trajectory


def adaptive_tripod(robot, slices, stroke=25.0, lift=40.0):
    """The dissertation's tripod controller with its leg descent behaviour: wait
    until all legs touch, lift a tripod and advance it while the other strokes back;
    any leg not touching the ground descends a little each slice.  Returns the
    sensors and the descent times (slices from lift to first touch) of every step."""
    sensors = robot.reset(0)
    tripod, lifted_at, descents, trajectory = 0, {}, [], []
    for k in range(slices):
        commands = {}
        for i in [i for i in lifted_at if sensors[f"leg[{i}].contact"]]:
            descents.append(k - lifted_at.pop(i) - 1)
        if all(legs(sensors, "contact")):
            swing, stance = TRIPODS[tripod], TRIPODS[1 - tripod]
            tripod = 1 - tripod
            for i in swing:
                commands[target(i)] = Vec(stroke, sensors[f"leg[{i}].z"] + lift)
                lifted_at[i] = k
            for i in stance:
                commands[target(i)] = Vec(-stroke, sensors[f"leg[{i}].z"])
        else:
            for i in LEGS:
                x, z = sensors[f"leg[{i}].x"], sensors[f"leg[{i}].z"]
                if sensors[f"leg[{i}].contact"]:
                    commands[target(i)] = Vec(x, z)
                else:
                    commands[target(i)] = Vec(x, z - robot.options.descent_speed)
        sensors = robot.step(commands)
        trajectory.append(sensors)
    return trajectory, descents


# -- the interface ----------------------------------------------------------------

def test_registry_spec_and_keys():
    spec = registry.robot_spec("genghis")
    assert spec is genghis.SPEC and spec.name == "genghis"
    assert spec.find("motor", "leg", "target").type == "vec2"
    assert spec.find("sensor", "leg", "contact").keys()[0] == "leg[1].contact"
    robot = registry.create("genghis")
    assert isinstance(robot, Robot)
    keys = {k for s in spec.sensors for k in s.keys()}  # noqa: SIM118 (a Signal, not a dict)
    assert set(robot.reset(0)) == keys
    assert set(robot.step({})) == keys
    assert all(s.doc for s in spec.sensors + spec.motors)


@pytest.mark.parametrize("terrain", ["flat", "abrupt", "step", "hole", "obstacle"])
@pytest.mark.parametrize("posture", ["random", "neutral"])
def test_reset_puts_every_foot_on_the_ground(terrain, posture):
    # (abrupt holes, out of the legs' reach, are left out: a foot over one hangs)
    robot = genghis.create(terrain=terrain, posture=posture, hole_fraction=0.0)
    sensors = robot.reset(5)
    assert all(legs(sensors, "contact"))
    assert sum(legs(sensors, "load")) == pytest.approx(1.0)
    assert all(load > 0 for load in legs(sensors, "load"))
    assert sensors["stability_margin"] > 0 and not sensors["fallen"]
    assert all(-50 <= x <= 50 for x in legs(sensors, "x"))
    if posture == "neutral":
        assert legs(sensors, "x") == [0.0] * 6
    else:
        assert len(set(legs(sensors, "x"))) == 6


def test_a_random_posture_on_ground_with_holes_stands_on_every_foot():
    """"Initialized with all legs in contact with the ground but in a random advance
    position" (section 3.7.2): where a foot of the first draw is over a hole (a
    quarter of the seeds with 5 % holes), the posture is drawn anew, from the same
    seed; where none is, the first draw stays."""
    holes = genghis.create(terrain="abrupt", hole_fraction=0.05)
    heights = genghis.create(terrain="abrupt", hole_fraction=0.0)
    redrawn = 0
    for seed in range(40):
        sensors = holes.reset(seed)
        assert all(legs(sensors, "contact")) and sensors["stability_margin"] > 0
        assert legs(holes.reset(seed), "x") == legs(sensors, "x")
        redrawn += legs(sensors, "x") != legs(heights.reset(seed), "x")
    assert 0 < redrawn < 20


def test_random_postures_differ_by_seed():
    robot = genghis.create()
    assert legs(robot.reset(1), "x") != legs(robot.reset(2), "x")
    assert legs(robot.reset(1), "x") == legs(robot.reset(1), "x")


def test_at_rest_without_commands():
    robot = genghis.create()
    first = robot.reset(0)
    for _ in range(10):
        sensors = robot.step({})
    assert sensors == first | {"odometry": 0.0}
    assert robot.summary()["slices"] == 10


# -- limits ---------------------------------------------------------------------

def test_workspace_and_speed_limits_under_random_commands():
    robot = genghis.create(terrain="abrupt")
    o = robot.options
    before = robot.reset(0)
    rng = np.random.default_rng(1)
    for _ in range(400):
        commands = {target(i): Vec(*rng.uniform([-300, -300], [300, 200]))
                    for i in LEGS if rng.random() < 0.5}
        after = robot.step(commands)
        for i in LEGS:
            x0, x1 = before[f"leg[{i}].x"], after[f"leg[{i}].x"]
            z0, z1 = before[f"leg[{i}].z"], after[f"leg[{i}].z"]
            assert o.x_min <= x1 <= o.x_max and o.z_min <= z1 <= o.z_max
            if not after["fallen"]:
                assert abs(x1 - x0) <= max(o.swing_speed, o.stance_speed) + 1e-9
                assert z1 - z0 <= o.lift_speed + 1e-9
                assert z0 - z1 <= o.descent_speed + 1e-9
        assert all(math.isfinite(v) for v in after.values() if isinstance(v, float))
        before = after


@pytest.mark.parametrize("bad", [math.nan, math.inf, "x", None, (1.0,), (1, 2, 3), 5.0])
def test_bad_commands_are_ignored(bad):
    robot = genghis.create()
    first = robot.reset(0)
    sensors = robot.step({target(1): bad, target(2): (math.nan, 0.0)})
    assert legs(sensors, "x") == legs(first, "x")
    assert all(not isinstance(v, float) or math.isfinite(v) for v in sensors.values())


def test_a_list_command_mutated_in_place_is_read_again():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    command = [10.0, -80.0]
    assert robot.step({target(2): command})["leg[2].x"] == 10.0
    command[0] = 20.0
    assert robot.step({target(2): command})["leg[2].x"] == 20.0


def test_tuple_and_vec_commands_agree():
    a, b = genghis.create(), genghis.create()
    a.reset(0), b.reset(0)
    assert a.step({target(3): Vec(10, -60)}) == b.step({target(3): (10, -60)})


# -- stepping, timing and the tripod gait ---------------------------------------------

def test_a_step_takes_one_slice_up_and_five_down():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    sensors = robot.step({target(1): Vec(25, -40)})
    assert sensors["leg[1].x"] == 25.0 and sensors["leg[1].z"] == -40.0
    assert not sensors["leg[1].contact"] and sensors["leg[1].load"] == 0.0
    touched = []
    for k in range(1, 8):
        sensors = robot.step({target(1): Vec(25, -80)})
        touched.append(sensors["leg[1].contact"])
    assert touched.index(True) + 1 == 5
    assert robot.summary()["steps_per_leg"] == {1: 1, 2: 0, 3: 0, 4: 0, 5: 0, 6: 0}


def test_tripod_gait_advances_fifty_units_per_tripod():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    script = genghis.tripod_script()
    trajectory = run_script(robot, script, 6 * 21)
    at_tripod = [s["odometry"] for s in trajectory[5::6]]
    gains = [b - a for a, b in itertools.pairwise(at_tripod)]
    assert gains == pytest.approx([50.0] * len(gains))
    assert robot.summary()["falls"] == 0
    assert robot.summary()["steps_per_leg"] == {i: 11 if i in TRIPODS[0] else 10 for i in LEGS}


def test_tripod_from_random_postures_averages_about_eight_per_slice():
    speeds = []
    for seed in range(10):
        robot = genghis.create()
        robot.reset(seed)
        run_script(robot, genghis.tripod_script(), 500)
        summary = robot.summary()
        assert summary["falls"] == 0
        speeds.append(summary["distance"] / 500)
    assert 8.0 < np.mean(speeds) < 8.5


def test_tripod_never_has_two_neighbours_up():
    robot = genghis.create()
    robot.reset(3)
    for sensors in run_script(robot, genghis.tripod_script(), 200):
        up = {i for i in LEGS if not sensors[f"leg[{i}].contact"]}
        assert not any(n in up for leg in up for n in neighbours(leg))
        assert sensors["stability_margin"] > 0


def test_grounded_feet_stay_put_in_the_world():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    script = genghis.tripod_script()
    for k in range(60):
        before = dict(zip(LEGS, robot.anchor)), dict(zip(LEGS, robot.contact))
        robot.step(script[k % len(script)])
        for i in LEGS:
            if before[1][i] and robot.contact[i - 1]:
                assert robot.anchor[i - 1] == pytest.approx(before[0][i], abs=1e-9)
    assert robot.summary()["slip"] == pytest.approx(0.0, abs=1e-6)


def test_body_moves_only_through_grounded_feet():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    robot.step({target(i): Vec(40, -40) for i in TRIPODS[0]})   # swinging legs: no motion
    assert robot.summary()["distance"] == 0.0
    robot.step({target(i): Vec(-30, -80) for i in TRIPODS[1]})  # stance stroke back 30
    assert robot.summary()["distance"] == pytest.approx(30.0)


def test_opposite_strokes_turn_in_place():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    for _ in range(3):
        sensors = robot.step({**{target(i): Vec(-20, -80) for i in LEFT},
                              **{target(i): Vec(20, -80) for i in RIGHT}})
    assert sensors["heading"] < -0.05              # left side pushed forward: turns right
    assert abs(sensors["odometry"]) < 1e-9
    assert robot.summary()["slip"] > 0             # 2-DOF legs only approximate a turn


def test_longer_strokes_on_one_side_turn_while_walking():
    def walk(left_stroke):
        robot = genghis.create(posture="neutral")
        robot.reset(0)
        cycle = []
        for swing, stance in (TRIPODS, TRIPODS[::-1]):
            def x(i, sign):
                return sign * (left_stroke if i in LEFT else 25.0)
            up = {target(i): Vec(x(i, 1), -40) for i in swing}
            up |= {target(i): Vec(x(i, -1), -80) for i in stance}
            down = up | {target(i): Vec(x(i, 1), -80) for i in swing}
            cycle += [up] + [down] * 5
        run_script(robot, cycle, 120)
        return robot.summary()
    assert walk(35.0)["heading"] < -0.05 < 0.05 < walk(15.0)["heading"]


def test_a_tripod_gait_with_opposite_strokes_turns_in_place():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    cycle = []
    for swing, stance in (TRIPODS, TRIPODS[::-1]):
        def x(i, sign):
            return sign * (25.0 if i in RIGHT else -25.0)    # left legs step backward
        up = {target(i): Vec(x(i, 1), -40) for i in swing}
        up |= {target(i): Vec(x(i, -1), -80) for i in stance}
        cycle += [up] + [up | {target(i): Vec(x(i, 1), -80) for i in swing}] * 5
    headings = [s["heading"] for s in run_script(robot, cycle, 120)[5::6]]
    turns = [b - a for a, b in itertools.pairwise(headings)]
    assert all(t > 0.1 for t in turns)                       # left turn, every tripod
    assert turns[-1] == pytest.approx(turns[-2], rel=0.05)
    assert abs(robot.summary()["distance"]) < 5 and robot.summary()["falls"] == 0


# -- stability and falls --------------------------------------------------------

def test_lifting_one_side_falls_and_recovers():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    sensors = robot.step({target(i): Vec(0, -40) for i in LEFT})
    assert sensors["fallen"] and sensors["stability_margin"] < 0
    assert robot.summary()["falls"] == 1
    assert robot.summary()["min_stability_margin"] < 0
    assert all(legs(sensors, "contact"))               # recovery: all feet down, level
    assert sensors["pitch"] == 0.0 and sensors["roll"] == 0.0
    sensors = robot.step({target(i): Vec(0, -80) for i in LEFT})
    assert not sensors["fallen"] and all(legs(sensors, "contact"))
    assert robot.summary()["falls"] == 1


def test_lowering_one_side_slowly_rolls_the_body_instead():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    for k in range(1, 4):
        sensors = robot.step({target(i): Vec(0, -80 + 5 * k) for i in LEFT})
    assert not sensors["fallen"] and all(legs(sensors, "contact"))
    assert sensors["roll"] < -0.05


@pytest.mark.parametrize("x2_x5, falls", [(-40.0, True), (40.0, False)])
def test_two_neighbours_up_falls_when_the_cog_leaves_the_support(x2_x5, falls):
    """Legs 1 and 3 up: legs 2, 4, 5, 6 hold the COG only if x2 + x5 > 0."""
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    robot.step({target(2): Vec(x2_x5, -80), target(5): Vec(x2_x5, -80)})
    sensors = robot.step({target(1): Vec(0, -40), target(3): Vec(0, -40)})
    assert sensors["fallen"] is falls
    assert (sensors["stability_margin"] < 0) is falls


def test_pitch_follows_front_and_rear_feet():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    for _ in range(3):
        sensors = robot.step({target(1): Vec(0, -100), target(2): Vec(0, -100)})
    assert sensors["pitch"] > 0.05 and not sensors["fallen"]
    loads = legs(sensors, "load")
    assert sum(loads) == pytest.approx(1.0)


# -- terrain -----------------------------------------------------------------------

def test_abrupt_terrain_gives_variable_descent_times():
    _, flat = adaptive_tripod(genghis.create(terrain="flat"), 200)
    assert set(flat) == {5}
    trajectory, rough = adaptive_tripod(genghis.create(terrain="abrupt", roughness=25), 300)
    assert len(set(rough)) >= 4
    assert trajectory[-1]["odometry"] > 100   # without a height balance it stalls later


def test_stiff_legs_on_rough_ground_ratchet_the_body_up():
    """Section 3.5.2 and 3.7.2: with stiff legs the support is indeterminate, a
    foot unloads whenever another presses, the leg descent lowers it, and without
    a height balance the body ratchets up until legs reach the bottom of their
    workspace.  The default, softer legs walk on; so do stiff legs whose servos
    stop at touchdown."""
    heights = {"terrain": "abrupt", "roughness": 20, "hole_fraction": 0.0}   # (no holes)
    stiff = genghis.create(compliance=6, **heights)
    stalled, _ = adaptive_tripod(stiff, 500)
    assert stiff.plane[0] > 90
    for options in ({}, {"compliance": 6, "touchdown_stop": "true"}):
        robot = genghis.create(**heights, **options)
        trajectory, descents = adaptive_tripod(robot, 500)
        assert len(set(descents)) >= 6
        assert trajectory[-1]["odometry"] > 5 * stalled[-1]["odometry"]
        assert robot.summary()["falls"] <= 3


@pytest.mark.parametrize("side", ["left", "right"])
def test_an_obstacle_at_one_side_collides_with_that_sides_legs_only(side):
    robot = genghis.create(terrain="obstacle", posture="neutral", feature_side=side)
    robot.reset(0)
    script = genghis.tripod_script()
    hit, whiskers = set(), set()
    for k in range(150):
        sensors = robot.step(script[k % len(script)])
        if abs(sensors["heading"]) > 0.1:    # a blocked leg shortens its stroke: it veers
            break
        hit |= {i for i in LEGS if sensors[f"leg[{i}].collision"]}
        whiskers |= {i for i in (1, 2) if sensors[f"whisker[{i}]"]}
    assert hit and hit <= set(LEFT if side == "left" else RIGHT)
    assert whiskers == {1 if side == "left" else 2}
    assert robot.summary()["collisions"] > 0


def test_a_blocked_leg_never_enters_the_obstacle_and_holds_the_body_back():
    """A swinging foot the body carries into the block gives way back to the end of
    its workspace, then holds the body back (the grounded feet slip instead)."""
    robot = genghis.create(terrain="obstacle", posture="neutral")    # block at 600
    robot.reset(0)
    script = genghis.tripod_script()
    held = 0
    for k in range(120):
        sensors = robot.step(script[k % len(script)])
        for i in LEFT:
            fx, fy = robot._foot_world(i - 1, sensors[f"leg[{i}].x"], robot.pose)
            if not sensors[f"leg[{i}].contact"]:
                z = robot.plane[0] + sensors[f"leg[{i}].z"]
                assert robot.terrain.height(fx, fy) <= z + 1e-6     # never inside
            if sensors[f"leg[{i}].collision"] and sensors[f"leg[{i}].x"] == -50.0:
                held += 1
    assert held > 0 and robot.summary()["slip"] > 0


def test_a_collision_stops_the_foot_at_the_edge():
    robot = genghis.create(terrain="step", posture="neutral", feature_at=180.0,
                           step_height=60.0)
    robot.reset(0)          # leg 1's foot at x = 150: the step edge is 30 ahead
    sensors = robot.step({target(1): Vec(50, -40)})
    assert sensors["leg[1].collision"]
    assert sensors["leg[1].x"] == pytest.approx(180 - 150 - 0.5)
    sensors = robot.step({target(1): Vec(50, -40)})
    assert sensors["leg[1].collision"]         # still pushing into it: still blocked
    assert sensors["leg[1].x"] == pytest.approx(180 - 150 - 0.5)
    sensors = robot.step({target(1): Vec(0, -40)})
    assert not sensors["leg[1].collision"]     # retracting is free
    sensors = robot.step({target(1): Vec(50, 0)})
    assert not sensors["leg[1].collision"]     # high enough to clear the step (80)
    assert sensors["leg[1].x"] == 50.0


def test_step_is_felt_by_whiskers_before_the_feet():
    robot = genghis.create(terrain="step", posture="neutral")
    robot.reset(0)
    script = genghis.tripod_script()
    for k in range(100):
        sensors = robot.step(script[k % len(script)])
        if sensors["whisker[1]"]:
            break
    assert sensors["whisker[1]"] and sensors["whisker[2]"]
    assert robot.pose[0] + 150 + 50 < 600       # front feet not yet at the step


def test_the_body_rests_on_its_belly_not_below_the_ground():
    robot = genghis.create(posture="neutral")
    robot.reset(0)
    for k in range(1, 11):                                       # all legs pulled up
        sensors = robot.step({target(i): Vec(0, -80 + 8 * k) for i in LEGS})
        assert not sensors["fallen"]
    assert sensors["belly"]
    assert robot.plane[0] > -3.0                                 # about on the ground
    assert sum(legs(sensors, "load")) < 1.0                      # the belly carries
    sensors = robot.step({target(i): Vec(0, -80) for i in LEGS})  # stand up again
    for _ in range(10):
        sensors = robot.step({})
    assert not sensors["belly"] and all(legs(sensors, "contact"))
    assert robot.plane[0] == pytest.approx(80.0 - robot.options.compliance / 6)


def test_the_body_bumps_into_a_step_it_does_not_climb():
    robot = genghis.create(terrain="step", posture="neutral")       # 80 high at 600
    robot.reset(0)
    trajectory = run_script(robot, genghis.tripod_script(), 120)
    assert any(s["belly"] for s in trajectory)
    assert robot.pose[0] + 200 <= 600.0 + 1e-9                  # front edge at the face
    assert robot.summary()["slip"] > 0                           # the feet slid instead


def test_a_foot_over_the_hole_finds_no_ground():
    robot = genghis.create(terrain="hole", posture="neutral", feature_at=160.0)
    robot.reset(0)       # leg 1 at x = 150 world; the hole is 160..220 on the left
    robot.step({target(1): Vec(40, -40)})
    for _ in range(12):
        sensors = robot.step({target(1): Vec(40, -120)})
    assert sensors["leg[1].z"] == -120.0 and not sensors["leg[1].contact"]
    assert not sensors["fallen"]


def test_missed_contacts_are_seeded_sensor_noise():
    def run(seed, miss):
        robot = genghis.create(contact_miss=miss)
        robot.reset(seed)
        return robot, run_script(robot, genghis.tripod_script(), 60)
    _, truth = run(1, 0.0)
    robot, noisy = run(1, 0.2)
    assert [legs(s, "x") for s in noisy] == [legs(s, "x") for s in truth]   # same physics
    sensed = [c for s in noisy for c in legs(s, "contact")]
    real = [c for s in truth for c in legs(s, "contact")]
    assert all(r or not c for c, r in zip(sensed, real))     # only contacts are missed
    assert sensed != real and robot.summary()["falls"] == 0
    assert all(s[f"leg[{i}].load"] == 0.0 for s in noisy for i in LEGS
               if not s[f"leg[{i}].contact"])
    assert run(1, 0.2)[1] == noisy and run(2, 0.2)[1] != noisy


# -- determinism, summary, options ------------------------------------------------

@pytest.mark.parametrize("terrain", ["flat", "abrupt", "obstacle"])
def test_same_seed_same_trajectory(terrain):
    def trajectory(seed):
        robot = genghis.create(terrain=terrain)
        return [robot.reset(seed)] + run_script(robot, genghis.tripod_script(), 150)
    a, b = trajectory(4), trajectory(4)
    assert a == b
    assert [repr(s) for s in a] == [repr(s) for s in b]     # bit for bit
    assert trajectory(5) != a


def test_summary_fields():
    robot = genghis.create()
    robot.reset(0)
    run_script(robot, genghis.tripod_script(), 24)
    summary = robot.summary()
    assert {"distance", "falls", "steps_per_leg", "min_stability_margin", "slices"} <= set(summary)
    assert summary["slices"] == 24 and summary["falls"] == 0
    assert summary["distance"] == pytest.approx(robot.odometry)
    assert sum(summary["steps_per_leg"].values()) == 12


def test_options_from_strings_and_errors():
    robot = registry.create("genghis", terrain="step", step_height="60", seed="3")
    assert robot.options.step_height == 60.0 and robot.options.seed == 3
    with pytest.raises(ValueError, match="unknown genghis option"):
        genghis.create(terain="flat")
    with pytest.raises(OptionError, match="'terrain' must be one of flat, abrupt, step, hole, "
                       "obstacle, got 'lava'"):
        genghis.create(terrain="lava")
    with pytest.raises(OptionError, match="'height' must be a number > 0 and <= 10000, got 'tall'"):
        genghis.create(height="tall")
    with pytest.raises(ValueError, match="posture"):
        genghis.create(posture="sitting")
    assert genghis.create(touchdown_stop="yes").options.touchdown_stop is True
    with pytest.raises(OptionError, match="must be true or false"):
        genghis.create(touchdown_stop="maybe")


def test_replay_repeats_a_run_from_its_commands():
    """Replaying the commands of a run on the same options and seed gives the same
    sensors slice by slice; another seed (another posture and ground) does not."""
    robot = genghis.create(terrain="abrupt", seed=4)
    robot.reset(4)
    script = genghis.tripod_script()
    commands = [script[k % len(script)] for k in range(120)]
    sensors = [robot.step(c) for c in commands]
    rate, replayed = genghis.replay(commands, terrain="abrupt", seed=4)
    assert rate > 0 and replayed == sensors
    assert genghis.replay(commands, terrain="abrupt", seed=5)[1] != sensors


TRIPOD_PCBL = """
robot genghis
const LEGS = 1..6
const TRIPOD = {1: 0, 2: 1, 3: 1, 4: 0, 5: 0, 6: 1}

behavior Leg[leg in LEGS] {
  output target: vec2
  whenever true {
    let phase = 0 if slice % 12 < 6 else 1
    if TRIPOD[leg] == phase {
      if slice % 6 == 0 { target <- vec(25.0, -40.0) } else { target <- vec(25.0, -80.0) }
    } else {
      target <- vec(-25.0, -80.0)
    }
  }
}

connect Leg[leg].target -> motor.leg[leg].target for leg in LEGS
"""


def test_a_pcbl_tripod_controller_walks_it():
    import pcbl

    session = pcbl.loads(TRIPOD_PCBL).bind("genghis", posture="neutral")
    session.run(120)
    summary = session.robot.summary()
    assert not session.faults and summary["falls"] == 0
    assert summary["distance"] == pytest.approx(25 + 50 * 19)


# -- regressions: the foot's world position, the support, the recovery ----------

def _still(robot) -> dict[str, Vec]:
    """Commands holding every leg where it is."""
    return {target(i): Vec(robot.x[i - 1], robot.z[i - 1]) for i in LEGS}


def test_a_foot_held_at_a_step_face_that_unloads_stays_on_its_side():
    # Leg 1's foot stood 1 unit short of a 30-high step while its leg moved 2.5
    # forward (a slip "across the edge" the fit refused), so its position under the
    # body lies inside the step.  Unloaded, 5 units above the ground, it must stay
    # where it stood, against the step face, not be put inside the step (the next
    # equilibrium would throw the body up).
    robot = genghis.create(terrain="step", posture="neutral", step_height=30.0,
                           feature_at=600.0)
    robot.pose = (449.0, 0.0, 0.0)
    robot._set_down()
    assert robot.anchor[0][0] == pytest.approx(599.0)
    robot.x[0] = robot.tx[0] = 2.5
    robot.z[0] = robot.tz[0] = robot.z[0] + 5.0
    robot.contact[0], robot.load[0] = False, 0.0
    height = robot.plane[0]
    sensors = robot.step(_still(robot))
    assert not sensors["fallen"] and not sensors["leg[1].contact"]
    assert robot.anchor[0][0] < 600.0 and robot.ground[0] == 0.0
    assert sensors["leg[1].collision"] and sensors["leg[1].x"] < 2.5
    assert abs(robot.plane[0] - height) < 2.0


def test_the_body_settles_onto_a_foot_hovering_just_above_the_ground():
    # Legs 4, 5 and 6 alone cannot hold the body (the centre of gravity is in front
    # of their triangle), but leg 1 hovers 1 unit above the ground: lifting legs 2
    # and 3 rocks the body onto it, a settling, not a fall.
    robot = genghis.create(terrain="flat", posture="neutral")
    robot.z[0] = robot.tz[0] = robot.z[0] + 1.0
    robot.contact[0], robot.load[0] = False, 0.0
    commands = _still(robot)
    for leg in (2, 3):
        commands[target(leg)] = Vec(0.0, robot.z[leg - 1] + 40.0)
    sensors = robot.step(commands)
    assert not sensors["fallen"]
    assert sensors["leg[1].contact"] and not sensors["leg[2].contact"]


def test_a_foot_over_a_hole_does_not_lower_the_body_at_reset():
    # The body stands at its nominal height over the feet that reach the ground,
    # the foot over the hole hangs at the bottom of its workspace, and the robot
    # stands still without falling.
    robot = genghis.create(terrain="hole", posture="neutral", feature_at=-30.0,
                           hole_length=60.0, hole_depth=150.0)
    assert robot.plane[0] == pytest.approx(robot.options.height, abs=3.0)
    assert robot.z[2] == robot.options.z_min and not robot.contact[2]
    for _ in range(10):
        assert not robot.step(_still(robot))["fallen"]


def test_set_down_where_the_feet_that_reach_cannot_hold_it_rests_on_the_belly():
    # Legs 2, 3 and 5 over holes out of reach: legs 1, 4 and 6 alone do not hold
    # the centre of gravity, so the robot rests on its underside instead of falling
    # again at every slice.
    from sim2d import terrain as terrains
    robot = genghis.create(terrain="flat", posture="neutral")
    left = terrains.Profile([-170.0, -130.0, -20.0, 20.0], [0.0, -150.0, 0.0, -150.0, 0.0])
    right = terrains.Profile([130.0, 170.0], [0.0, -150.0, 0.0])
    robot.terrain = terrains.Terrain("holes", [right, terrains.Profile([], [0.0]), left],
                                     [-100.0, 100.0])
    robot.reset(robot.options.seed)
    assert [robot.ground[i] for i in (1, 2, 4)] == [-150.0] * 3
    for _ in range(10):
        assert not robot.step(_still(robot))["fallen"]
    assert robot.summary()["falls"] == 0


def test_the_weight_shifting_among_feet_that_stay_down_is_no_fall():
    # Uneven ground and legs of different lengths (a twisted support): when leg 5
    # lifts, the other four feet stay down and take its weight, and the springs
    # giving tilt the body by more than tip_limit in that slice: a settling, no
    # tipping over (no foot that was not carrying had to catch the body).
    from sim2d import terrain as terrains
    robot = genghis.create(terrain="flat", posture="neutral")
    robot.terrain = terrains.Terrain("twisted", [
        terrains.Profile([-70.0, 80.0], [11.0, 16.8, 4.9]),
        terrains.Profile([-50.0, 80.0], [-19.8, -5.9, -3.8])], [0.0])
    x = [-20.4, 28.3, 29.3, -19.6, -19.6, 29.3]
    robot.x, robot.tx = list(x), list(x)
    robot._set_down()
    commands = {target(i): Vec(x[i - 1], z) for i, z in
                zip(LEGS, (-86.2, -33.9, -87.3, -82.9, -106.7, -85.5))}
    for _ in range(4):
        robot.step(commands)
    assert robot.contact == [True, False, True, True, True, True]
    before = robot.plane
    commands[target(5)] = Vec(27.8, -66.7)
    sensors = robot.step(commands)
    tilt = math.hypot(robot.plane[1] - before[1], robot.plane[2] - before[2])
    assert tilt > robot.options.tip_limit
    assert not sensors["fallen"] and robot.contact == [True, False, True, True, False, True]
