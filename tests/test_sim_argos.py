"""Argos (and the spider) on the height map: invariants a walking controller relies on."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pcbl.core.values import Vec
from sim2d import argos, heightmap, hexapod, registry
from sim2d.legs import LEFT, LEGS, TRIPODS
from sim2d.options import OptionError
from sim2d.robot import Robot
from sim2d.specs import ARGOS
from sim2d.stability import NO_SUPPORT_MARGIN, equilibrium

ROBOTS = ("argos", "spider")


def target(leg: int) -> str:
    return f"leg[{leg}].target"


def legs(sensors, field):
    return [sensors[f"leg[{i}].{field}"] for i in LEGS]


def hold(sensors) -> dict[str, tuple[float, float, float]]:
    """Commands holding every foot where it is."""
    return {target(i): (sensors[f"leg[{i}].x"], sensors[f"leg[{i}].y"], sensors[f"leg[{i}].z"])
            for i in LEGS}


def tripod_script(stroke=10.0, lift=5.0, descent_slices=2):
    """One cycle of a tripod gait: a tripod lifts and swings to +stroke while the other
    strokes back to -stroke, then it descends; then the other tripod."""
    cycle = []
    for swing, stance in (TRIPODS, TRIPODS[::-1]):
        lifted = {target(i): (stroke, 0.0, lift) for i in swing}
        lifted.update({target(i): (-stroke, 0.0, 0.0) for i in stance})
        cycle.append(lifted)
        lowered = dict(lifted)
        lowered.update({target(i): (stroke, 0.0, 0.0) for i in swing})
        cycle.extend([lowered] * descent_slices)
    return cycle


def feet_world(robot):
    """The feet's world (x, y), flat: x1, y1, x2, ..."""
    us, vs = robot._body_uv()
    return [c for i in range(6) for c in robot._world(us[i], vs[i])]


# -- the interface ------------------------------------------------------------

def test_registry_spec_and_keys():
    robot = registry.create("argos")
    assert isinstance(robot, Robot) and "argos" in registry.names()
    assert registry.robot_spec("argos") is ARGOS is robot.spec
    assert set(robot.reset(0)) == set().union(*(s.keys() for s in ARGOS.sensors))
    assert set().union(*(s.keys() for s in ARGOS.motors)) == {target(i) for i in LEGS}


@pytest.mark.parametrize("name", ROBOTS)
def test_both_robots_reset_to_their_reference_posture_with_every_foot_down(name):
    robot = argos.create(robot=name)
    geometry = hexapod.ROBOTS[name]
    s = robot.reset(0)
    assert legs(s, "x") == legs(s, "y") == legs(s, "z") == [0.0] * 6
    assert all(legs(s, "contact")) and not any(legs(s, "collision"))
    assert legs(s, "load") == pytest.approx([1 / 6] * 6)
    assert s["pitch"] == s["roll"] == 0.0 and not s["fallen"]
    assert s["stability_margin"] == pytest.approx(hexapod.reference_margin(geometry))
    assert s["stability_margin"] > 0
    # the geometry's constants, read as sensors
    assert [(s[f"leg[{i}].ref_x"], s[f"leg[{i}].ref_y"], s[f"leg[{i}].ref_z"]) for i in LEGS] \
        == [leg.reference for leg in geometry.legs]
    assert (s["workspace_radius"], s["workspace_z_min"], s["workspace_z_max"]) \
        == (geometry.workspace_radius, geometry.z_down, geometry.z_up)
    # the underside at its clearance, less the springs' sag under the weight
    assert robot.plane[0] == pytest.approx(geometry.clearance - robot.options.compliance / 6)


def test_the_geometries_differ_as_their_figures_do():
    a, s = hexapod.ROBOTS["argos"], hexapod.ROBOTS["spider"]
    assert [leg.reference[:2] for leg in a.legs] == [(40.0, 35.0), (40.0, -35.0), (0.0, 35.0),
                                                     (0.0, -35.0), (-40.0, 35.0), (-40.0, -35.0)]
    assert a.clearance == 20.0 and a.z_up == 15.0 and a.length == 100.0
    assert [round(math.hypot(*leg.reference[:2]), 9) for leg in s.legs] == [50.0] * 6
    for leg in (*a.legs, *s.legs):
        assert (leg.reference[1] > 0) == (leg.number in LEFT)


@pytest.mark.parametrize("name", ROBOTS)
def test_the_whole_restricted_workspace_is_reachable_within_the_joint_limits(name):
    geometry = hexapod.ROBOTS[name]
    assert geometry.workspace_radius <= hexapod.worst_case_radius(geometry)
    for leg in geometry.legs:
        for k in range(16):
            a = math.tau * k / 16
            for f in (0.0, 0.5, 1.0):
                for dz in (geometry.z_down, 0.0, geometry.z_up):
                    u, v, z = leg.reference
                    r = f * geometry.workspace_radius
                    foot = (u + r * math.cos(a), v + r * math.sin(a), z + dz)
                    angles = hexapod.inverse_kinematics(leg, foot)
                    assert angles is not None and hexapod.within_limits(leg, angles), (leg, foot)
                    assert hexapod.forward_kinematics(leg, angles) == pytest.approx(foot)


def test_figure_3_10_worst_case_keeps_the_cog_inside():
    """Leg 1 lifted, its neighbours' feet anywhere in their circles: the support edge
    between them never passes in front of the centre of gravity."""
    from sim2d.stability import stability_margin
    g = hexapod.ROBOTS["argos"]
    ref = {leg.number: leg.reference[:2] for leg in g.legs}
    worst = math.inf
    for a2 in np.linspace(0, math.tau, 24, endpoint=False):
        for a3 in np.linspace(0, math.tau, 24, endpoint=False):
            r = g.workspace_radius
            feet = [(ref[2][0] + r * math.cos(a2), ref[2][1] + r * math.sin(a2)),
                    (ref[3][0] + r * math.cos(a3), ref[3][1] + r * math.sin(a3)),
                    ref[4], ref[5], ref[6]]
            worst = min(worst, stability_margin(feet))
    assert 0.0 < worst < 1.0


# -- legs: workspace and speed limits -------------------------------------------

def test_workspace_clamping():
    robot = argos.create()
    g = robot.geometry
    s = robot.reset(0)
    # leg 1 up, then far out and far down: the circle's edge and the z range
    s = robot.step({**hold(s), target(1): (0.0, 0.0, 100.0)})
    assert not s["leg[1].contact"] and s["leg[1].z"] == g.z_up
    for _ in range(30):
        s = robot.step({**hold(s), target(1): Vec(300.0, 400.0, -100.0)})
    assert math.hypot(s["leg[1].x"], s["leg[1].y"]) == pytest.approx(g.workspace_radius)
    assert s["leg[1].x"] / s["leg[1].y"] == pytest.approx(0.75)
    assert s["leg[1].z"] >= g.z_down
    # inside the workspace a target is kept as given
    for _ in range(30):
        s = robot.step({**hold(s), target(1): (3.0, -4.0, 0.0)})
    assert (s["leg[1].x"], s["leg[1].y"], s["leg[1].z"]) == (3.0, -4.0, 0.0)
    assert s["leg[1].contact"] and not s["fallen"]


def test_speed_limits_and_workspace_under_random_commands():
    robot = argos.create()
    o, g = robot.options, robot.geometry
    rng = np.random.default_rng(1)
    s = robot.reset(0)
    for _ in range(200):
        before = s
        commands = {target(i): tuple(rng.uniform(-30, 30, 3)) for i in LEGS
                    if rng.random() < 0.5}
        s = robot.step(commands)
        if s["fallen"]:
            continue
        for i in LEGS:
            dx = s[f"leg[{i}].x"] - before[f"leg[{i}].x"]
            dy = s[f"leg[{i}].y"] - before[f"leg[{i}].y"]
            dz = s[f"leg[{i}].z"] - before[f"leg[{i}].z"]
            assert math.hypot(dx, dy) <= o.swing_speed + 1e-9
            assert -o.descent_speed - 1e-9 <= dz <= o.lift_speed + 1e-9
            assert math.hypot(s[f"leg[{i}].x"], s[f"leg[{i}].y"]) <= g.workspace_radius + 1e-9
            assert g.z_down <= s[f"leg[{i}].z"] <= g.z_up


def test_a_lifted_foot_descends_at_the_descent_speed():
    robot = argos.create()
    s = robot.reset(0)
    s = robot.step({**hold(s), target(1): (0.0, 0.0, 5.0)})
    assert s["leg[1].z"] == 5.0 and not s["leg[1].contact"]
    heights = []
    for _ in range(3):
        s = robot.step({**hold(s), target(1): (0.0, 0.0, 0.0)})
        heights.append((s["leg[1].z"], s["leg[1].contact"]))
    assert heights == [(2.5, False), (0.0, True), (0.0, True)]


@pytest.mark.parametrize("bad", [None, "fast", (1.0, 2.0), (math.nan, 0.0, 0.0), 3.0])
def test_bad_commands_are_ignored(bad):
    robot = argos.create()
    s = robot.reset(0)
    assert robot.step({target(1): bad}) == s


# -- the body: no slip -------------------------------------------------------------

@pytest.mark.parametrize("name", ROBOTS)
def test_a_stance_stroke_moves_the_body_the_opposite_way_by_the_stroke(name):
    robot = argos.create(robot=name)
    robot.reset(0)
    before = feet_world(robot)
    s = robot.step({target(i): (-8.0, 3.0, 0.0) for i in LEGS})
    assert (robot.pose[0], robot.pose[1]) == pytest.approx((8.0, -3.0))
    assert robot.pose[2] == pytest.approx(0.0, abs=1e-12)
    assert feet_world(robot) == pytest.approx(before)       # the feet did not slip
    assert s["odometry"] == pytest.approx(8.0) and robot.summary()["slip"] == 0.0
    assert (s["position_x"], s["position_y"]) == pytest.approx((8.0, -3.0))
    # a longer stroke takes more slices at the stance speed (10 per slice)
    robot.reset(0)
    xs = [robot.step({target(i): (-16.0, 0.0, 0.0) for i in LEGS})["position_x"]
          for _ in range(3)]
    assert xs == pytest.approx([10.0, 16.0, 16.0])


@pytest.mark.parametrize("name", ROBOTS)
def test_rotating_the_stance_feet_turns_the_body_the_other_way(name):
    robot = argos.create(robot=name)
    robot.reset(0)
    before = feet_world(robot)
    a = 0.1
    c, s_ = math.cos(-a), math.sin(-a)
    commands = {}
    for k, i in enumerate(LEGS):
        u, v = robot.ref_u[k], robot.ref_v[k]
        commands[target(i)] = (c * u - s_ * v - u, s_ * u + c * v - v, 0.0)
    s = robot.step(commands)
    assert s["heading"] == pytest.approx(a)
    assert (s["position_x"], s["position_y"]) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert feet_world(robot) == pytest.approx(before)


@pytest.mark.parametrize("name", ROBOTS)
def test_a_tripod_gait_walks_forward_without_a_fall(name):
    robot = argos.create(robot=name)
    s = robot.reset(0)
    script = tripod_script()
    for k in range(120):
        s = robot.step(script[k % len(script)])
        assert not s["fallen"] and s["stability_margin"] > 0
    summary = robot.summary()
    assert summary["falls"] == 0 and summary["slip"] == 0.0
    assert summary["distance"] == pytest.approx(10 + 20 * 39)   # 20 per tripod, 3 slices each
    assert summary["y"] == pytest.approx(0.0, abs=1e-9)


# -- support: contact, load, stability, falls ---------------------------------------

def test_contact_and_load_sum_to_one_over_the_stance_legs():
    for terrain in ("flat", "abrupt", "rocks"):
        robot = argos.create(terrain=terrain)
        s = robot.reset(3)
        script = tripod_script()
        for k in range(60):
            loads = legs(s, "load")
            contact = legs(s, "contact")
            assert sum(loads) == pytest.approx(1.0)
            assert all((f > 0) == c for f, c in zip(loads, contact))
            s = robot.step(script[k % len(script)])


def test_stability_margin_of_a_known_support_polygon():
    """Tripod (2, 3, 6) up: the support is the triangle of feet 1, 4, 5 at their
    reference positions, the margin the distance from the centre to its nearest edge."""
    robot = argos.create()
    s = robot.reset(0)
    s = robot.step({**hold(s), **{target(i): (0.0, 0.0, 5.0) for i in TRIPODS[1]}})
    assert legs(s, "contact") == [True, False, False, True, True, False]
    triangle = [(40.0, 35.0), (0.0, -35.0), (-40.0, 35.0)]
    distances = []
    for (ax, ay), (bx, by) in zip(triangle, triangle[1:] + triangle[:1]):
        distances.append(abs(ax * by - ay * bx) / math.hypot(bx - ax, by - ay))
    assert s["stability_margin"] == pytest.approx(min(distances)) and min(distances) > 0
    assert legs(s, "load")[0] + legs(s, "load")[3] + legs(s, "load")[4] == pytest.approx(1.0)


@pytest.mark.parametrize("name", ROBOTS)
def test_lifting_one_side_is_a_fall_and_the_robot_is_set_down(name):
    robot = argos.create(robot=name)
    s = robot.reset(0)
    s = robot.step({**hold(s), **{target(i): (0.0, 0.0, 10.0) for i in LEFT}})
    assert s["fallen"] and robot.summary()["falls"] == 1
    assert all(legs(s, "contact"))            # set down again on every foot
    s = robot.step(hold(s))
    assert not s["fallen"] and robot.summary()["falls"] == 1


def test_tipping_is_coming_down_onto_a_foot_not_a_foot_pressing_the_body_up():
    """A tilt past tip_limit onto a foot that did not carry is a fall when the body came
    down onto it, not when the foot landed on higher ground and raised its corner."""
    robot = argos.create()
    robot.reset(0)
    us, vs = robot._body_uv()
    level, others = (20.0, 0.0, 0.0), [1, 2, 3, 4, 5]     # leg 1 (the front left) lands
    raised = (20.0, 0.1, 0.0)        # pitch 0.1 rad, the plane higher at the front feet
    lowered = (20.0, -0.1, 0.0)
    assert us[0] > 0.0
    assert not robot._tipped((raised, [0, *others]), level, others, us, vs)
    assert robot._tipped((lowered, [0, *others]), level, others, us, vs)
    assert not robot._tipped((lowered, others), level, others, us, vs)   # the same feet


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("terrain", ["step", "hole", "cliff"])
def test_after_a_fall_the_robot_is_set_down_where_it_can_stand(name, terrain):
    """With the body over a step's edge, the feet beside a hole, at a cliff: the
    robot is put down (at reset, and after a fall: one side lifted) at rest, near
    where it was, the underside clear of the ground and a positive margin, and held
    still it does not fall again (a set-down on a step edge with the underside in
    the step's top used to fall at every slice)."""
    places = np.arange(-40.0, 60.0, 5.0)
    falls = 0
    for at in places:
        robot = argos.create(robot=name, terrain=terrain, feature_at=float(at))
        s = robot.reset(0)
        for fall in (False, True):
            if fall:       # (feet already high on a step's top may not leave it)
                s = robot.step({**hold(s), **{target(i): (0.0, 0.0, 15.0) for i in LEFT}})
                if not s["fallen"]:
                    continue
                falls += 1
            x, y, heading = robot.pose
            assert abs(x) <= robot.geometry.length and y == 0.0 and heading == 0.0
            assert not robot._on_ground(robot.plane), (at, fall)
            assert s["stability_margin"] > 0.0, (at, fall)
            for _ in range(5):
                s = robot.step(hold(s))
                assert not s["fallen"] and s["stability_margin"] > 0.0, (at, fall)
    assert falls >= len(places) // 4


def test_a_foot_set_down_exactly_onto_the_ground_is_no_fall():
    """An exact tie, met turning the spider in place on flat ground: legs 2, 3 and 6
    carry, legs 1, 4 and 5 come down exactly onto the ground (to rounding).  The
    spring equilibrium then has no consistent support (each landing foot reads as
    pressed by 1e-14 cm or not), which read as a fall; the landing feet carry
    nothing instead."""
    us = [32.576389329497886, 45.82534029037186, -4.920485806748146, 16.561221520165716,
          -49.1376108496636, -40.9048544836237]
    vs = [37.93123855416505, -20.77558494221283, 50.073701299635, -47.177600000000005,
          9.24636144583495, -29.29811635742217]
    rs = [14.899999999999993, 15.299999999999992, 15.299999999999992, 14.899999999999993,
          14.899999999999993, 15.299999999999992]
    robot = argos.create(robot="spider")
    assert equilibrium(list(range(6)), list(range(6)), us, vs, rs, robot.options.compliance) is None
    found = robot._equilibrium(list(range(6)), list(range(6)), us, vs, rs, [1, 2, 5])
    assert found is not None and found[1] == [1, 2, 5]
    assert found[0][0] == pytest.approx(15.3 - robot.options.compliance / 3)


def test_too_few_legs_support_is_a_fall():
    robot = argos.create()
    s = robot.reset(0)
    s = robot.step({**hold(s), **{target(i): (0.0, 0.0, 10.0) for i in (1, 2, 3, 4)}})
    assert s["fallen"] and robot.summary()["falls"] == 1
    assert robot.summary()["min_stability_margin"] <= s["stability_margin"]


def test_the_underside_on_the_ground_is_a_fall():
    robot = argos.create()
    s = robot.reset(0)
    # every foot pulled up as far as it goes: the body sinks onto its underside
    for _ in range(3):
        s = robot.step({target(i): (0.0, 0.0, 15.0) for i in LEGS})
        if s["fallen"]:
            break
    assert s["fallen"] and robot.summary()["falls"] == 1


# -- the ground ---------------------------------------------------------------------

def test_each_terrain_gives_the_heights_it_should():
    assert heightmap.flat().height(123.0, -4.0) == 0.0
    slope = heightmap.slope(10.0, 0.2, 50.0)
    assert slope.height(5.0, 0.0) == 0.0
    assert slope.height(30.0, 7.0) == pytest.approx(20 * math.tan(0.2))
    assert slope.height(100.0, 0.0) == pytest.approx(50 * math.tan(0.2))
    assert slope.height(100.0, 0.0) == slope.highest
    step = heightmap.step(80.0, 60.0, 20.0)
    assert [step.height(x, 0.0) for x in (79.9, 80.0, 139.9, 140.0)] == [0.0, 20.0, 20.0, 0.0]
    hole = heightmap.hole(80.0, 60.0, 20.0, 50.0, 50.0)
    assert [hole.height(100.0, y) for y in (10.0, 20.0, 49.0, 50.0)] == [0.0, -50.0, -50.0, 0.0]
    block = heightmap.obstacle(80.0, 20.0, -60.0, 60.0, 60.0, wall=True)
    assert block.height(90.0, 0.0) == 60.0 and block.height(110.0, 0.0) == 0.0
    assert block.blocks == (((80.0, -60.0), (100.0, -60.0), (100.0, 60.0), (80.0, 60.0)),)
    assert heightmap.obstacle(80.0, 20.0, -60.0, 60.0, 10.0, wall=False).blocks == ()
    cliff = heightmap.cliff(80.0, 50.0)
    assert [cliff.height(x, 33.0) for x in (79.9, 80.0, 1e6)] == [0.0, -50.0, -50.0]
    assert heightmap.cliff(80.0, 50.0, length=10.0).height(90.0, 0.0) == 0.0
    assert cliff.highest == 0.0


def test_rocks_are_seeded_cylinders():
    rocks = heightmap.rocks(np.random.default_rng(2), 20, 0.0, 200.0, 100.0, (3.0, 6.0),
                            (2.0, 8.0))
    again = heightmap.rocks(np.random.default_rng(2), 20, 0.0, 200.0, 100.0, (3.0, 6.0),
                            (2.0, 8.0))
    xs, ys = np.meshgrid(np.arange(-10.0, 210.0, 1.5), np.arange(-60.0, 60.0, 1.5))
    heights = [rocks.height(x, y) for x, y in zip(xs.ravel().tolist(), ys.ravel().tolist())]
    assert heights == [again.height(x, y) for x, y in zip(xs.ravel().tolist(), ys.ravel().tolist())]
    assert 0 < sum(h > 0 for h in heights) < len(heights) / 2
    assert max(heights) <= rocks.highest <= 8.0 and min(heights) == 0.0
    assert set(heights) - {0.0} and all(h == 0.0 or 2.0 <= h <= 8.0 for h in heights)
    assert rocks.height(-50.0, 0.0) == rocks.height(300.0, 0.0) == 0.0


def test_abrupt_terrain_is_random_periodic_and_has_holes_when_asked():
    ground = heightmap.abrupt(np.random.default_rng(0), 4.0, 10.0)
    samples = [ground.height(x + 5.0, y + 5.0)
               for x in range(0, 640, 10) for y in range(0, 640, 10)]
    assert all(-4.0 <= h <= 4.0 for h in samples) and len(set(samples)) > 1000
    assert ground.height(3.0, 7.0) == ground.height(3.0 + 640.0, 7.0 - 640.0)
    assert ground.height(3.0, 7.0) == ground.height(9.9, 0.1)       # one cell
    holes = heightmap.abrupt(np.random.default_rng(0), 4.0, 10.0, hole_fraction=1.0, depth=50.0)
    assert holes.height(1.0, 1.0) == -50.0


def test_the_simulator_builds_each_terrain_from_its_options():
    for terrain in heightmap.TERRAINS:
        robot = argos.create(terrain=terrain, feature_at=80.0)
        assert robot.terrain.name == terrain
        assert robot.terrain.height(0.0, 0.0) == 0.0 or terrain == "abrupt"
    assert argos.create(terrain="step", step_height=12.0).terrain.height(100.0, 0.0) == 12.0
    wall = argos.create(terrain="obstacle")
    assert len(wall._walls) == 1         # higher than the clearance: a pymunk shape
    assert argos.create(terrain="obstacle", obstacle_height=10.0)._walls == []


@pytest.mark.parametrize("name", ROBOTS)
def test_an_obstacle_stops_the_body_and_the_detectors_see_it(name):
    robot = argos.create(robot=name, terrain="obstacle", feature_at=120.0)
    s = robot.reset(0)
    script = tripod_script()
    seen = False
    for k in range(200):
        s = robot.step(script[k % len(script)])
        seen = seen or (s["whisker[1]"] and s["whisker[2]"])
        assert not s["fallen"]
    summary = robot.summary()
    front = max(u for u, _ in robot.geometry.outline)
    assert seen and summary["x"] + front <= 120.0 + 1e-6
    assert summary["x"] > 120.0 - front - 60.0          # it walked up to the wall
    assert summary["slip"] > 0                          # the feet slipped, not the body through
    assert summary["bumps"] + summary["collisions"] > 0


def test_a_swinging_foot_stops_at_a_step_face():
    robot = argos.create(terrain="step", feature_at=52.0, step_height=12.0)
    s = robot.reset(0)
    s = robot.step({**hold(s), target(1): (-5.0, 0.0, 5.0)})      # foot 1 up and back
    s = robot.step({**hold(s), target(1): (15.0, 0.0, 5.0)})      # then forward into the step
    assert s["leg[1].collision"] and robot.summary()["collisions"] == 1
    foot_x = robot.pose[0] + robot.ref_u[0] + s["leg[1].x"]
    assert 51.7 < foot_x < 52.0
    s = robot.step(hold(s))
    assert not s["leg[1].collision"]


# -- determinism and options ----------------------------------------------------------

@pytest.mark.parametrize("terrain", ["abrupt", "rocks"])
def test_same_seed_gives_identical_sensors(terrain):
    def run(seed):
        robot = argos.create(terrain=terrain, posture="random")
        out = [robot.reset(seed)]
        rng = np.random.default_rng(9)
        script = tripod_script()
        for k in range(200):
            commands = dict(script[k % len(script)])
            if rng.random() < 0.2:
                commands[target(int(rng.integers(1, 7)))] = tuple(rng.uniform(-20, 20, 3))
            out.append(robot.step(commands))
        return out
    first = run(5)
    assert first == run(5)
    assert first != run(6)


def test_options_from_strings_and_errors():
    robot = argos.create(robot="spider", terrain="step", step_height="15", rock_count="3")
    assert robot.geometry.name == "spider" and robot.options.step_height == 15.0
    with pytest.raises(OptionError, match=r"argos option 'robot' must be one of argos, spider"):
        argos.create(robot="tripod")
    with pytest.raises(OptionError, match=r"'terrain' must be one of flat, slope, step, hole"):
        argos.create(terrain="lava")
    with pytest.raises(OptionError, match=r"'swing_speed' must be a number > 0"):
        argos.create(swing_speed=0)
    with pytest.raises(OptionError, match=r"'slope_angle' must be a number in -0.6..0.6"):
        argos.create(slope_angle="1")
    with pytest.raises(OptionError, match=r"'rock_count' must be a whole number in 0..1000"):
        argos.create(rock_count=2.5)
    with pytest.raises(OptionError, match=r"unknown argos option 'legs'"):
        argos.create(legs=8)


def test_summary_fields():
    summary = argos.create().summary()
    assert {"distance", "falls", "min_stability_margin", "slices", "x", "y", "heading",
            "slip", "collisions", "bumps", "robot", "terrain"} <= set(summary)
    assert summary["falls"] == 0 and summary["min_stability_margin"] > 0
    assert NO_SUPPORT_MARGIN < summary["min_stability_margin"]


# -- a PCBL controller ------------------------------------------------------------------

TRIPOD_PCBL = """
robot argos
const LEGS = 1..6
const TRIPOD = {1: 0, 2: 1, 3: 1, 4: 0, 5: 0, 6: 1}

behavior Leg[leg in LEGS] {
  output target: vec3
  whenever true {
    let phase = 0 if slice % 6 < 3 else 1
    if TRIPOD[leg] == phase {
      if slice % 3 == 0 { target <- vec(10.0, 0.0, 5.0) } else { target <- vec(10.0, 0.0, 0.0) }
    } else {
      target <- vec(-10.0, 0.0, 0.0)
    }
  }
}

connect Leg[leg].target -> motor.leg[leg].target for leg in LEGS
"""


@pytest.mark.parametrize("name", ROBOTS)
def test_a_pcbl_tripod_controller_walks_both_robots(name):
    import pcbl

    program = pcbl.loads(TRIPOD_PCBL)
    # ``bind``'s own first parameter is called robot: the geometry goes to the factory
    session = program.bind("argos", sim_options={"robot": name})
    session.run(120)
    summary = session.robot.summary()
    assert not session.faults and summary["falls"] == 0
    assert summary["distance"] == pytest.approx(10 + 20 * 39)
    assert summary["min_stability_margin"] > 0


# -- the reference in docs/robots.md ----------------------------------------------------

def test_robots_doc_lists_every_argos_signal_option_and_summary_figure():
    import dataclasses

    from conftest import ROOT

    doc = (ROOT / "docs" / "robots.md").read_text(encoding="utf-8")
    section = doc[doc.index("## `argos`"):]
    for kind, signals in (("sensor", ARGOS.sensors), ("motor", ARGOS.motors)):
        for s in signals:
            index = "[i]" if s.indices else ""
            field = f".{s.field}" if s.field else ""
            assert f"| `{kind}.{s.name}{index}{field}` | {s.type} |" in section, s
    for f in dataclasses.fields(argos.ArgosOptions):
        assert f"| `{f.name}` | {f.default} |" in section, f.name
    summary = section[section.index("Summary:"):]
    for key in argos.create().summary():
        assert f"`{key}`" in summary, key
