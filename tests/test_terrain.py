"""Ground profiles: heights, the pymunk geometry behind them, and swing sweeps."""
from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest

from sim2d import terrain as terrains
from sim2d.terrain import Profile, Terrain


def test_flat_is_zero_everywhere():
    ground = terrains.flat()
    assert all(ground.height(x, y) == 0.0 for x in (-1e4, 0, 3.5, 1e6) for y in (-500, 0, 90))
    assert ground.sweep(0, 0, 100, 0, 0.0) is None


def test_step_up_and_down():
    ground = terrains.step(at=600, length=400, height=80)
    assert ground.height(599.9, 0) == 0.0
    assert ground.height(600, 0) == 80.0
    assert ground.height(999, -130) == 80.0
    assert ground.height(1000, 130) == 0.0


def test_obstacle_only_on_the_left():
    ground = terrains.obstacle(at=600, length=300, height=70, side=40)
    assert ground.height(700, 130) == 70.0
    assert ground.height(700, -130) == 0.0
    assert ground.height(700, 39) == 0.0


def test_features_on_the_right_side():
    assert terrains.obstacle(at=600, left=False).height(700, -130) == 70.0
    assert terrains.obstacle(at=600, left=False).height(700, 130) == 0.0
    assert terrains.hole(at=600, left=False).height(630, -130) == -150.0
    assert terrains.hole(at=600, left=False).height(630, 130) == 0.0


def test_hole_under_left_track():
    ground = terrains.hole(at=600, length=60, depth=150)
    assert ground.height(630, 130) == -150.0
    assert ground.height(630, -130) == 0.0
    assert ground.height(661, 130) == 0.0


def test_abrupt_is_seeded_bounded_and_periodic():
    a = terrains.abrupt(np.random.default_rng(7), roughness=20, cell=30)
    b = terrains.abrupt(np.random.default_rng(7), roughness=20, cell=30)
    c = terrains.abrupt(np.random.default_rng(8), roughness=20, cell=30)
    points = [(x * 13.7, y * 41.0) for x in range(-50, 50) for y in range(-10, 10)]
    heights = [a.height(x, y) for x, y in points]
    assert heights == [b.height(x, y) for x, y in points]
    assert heights != [c.height(x, y) for x, y in points]
    assert all(-20 <= h <= 20 for h in heights)
    assert len(set(heights)) > 50
    assert a.height(10.0, 130.0) == a.height(10.0 + 6000.0, 130.0 + 32 * 60.0)


def test_abrupt_holes():
    ground = terrains.abrupt(np.random.default_rng(1), hole_fraction=0.2, hole_depth=150)
    heights = [ground.height(x * 30.0 + 1, 0.0) for x in range(200)]
    assert heights.count(-150.0) > 10


@pytest.mark.parametrize("ground", [
    terrains.step(), terrains.obstacle(), terrains.hole(),
    terrains.abrupt(np.random.default_rng(3)),
], ids=lambda t: t.name)
def test_pymunk_faces_are_where_the_analytic_heights_change(ground):
    for profile in ground.profiles:
        faces = profile.faces()
        changes = sum(a != b for a, b in pairwise(profile.heights))
        if profile.period is not None:     # laid out over two periods, the wrap between
            changes = 2 * changes + (profile.heights[-1] != profile.heights[0])
        assert len(faces) == changes
        for x, before, after in faces:
            assert (profile.height(x - 1e-6), profile.height(x)) == (before, after)
        stretches = {math.floor(x / terrains._STRETCH) for x, _, _ in faces}
        segments = [shape for k in stretches for shape in profile.space(k).shapes]
        assert len(segments) == 2 * len(faces)        # the step, and under it
        assert {(shape.a.x, shape.b.x) for shape in segments} == {(x, x) for x, _, _ in faces}


def test_sweep_hits_the_step_edge_from_either_side():
    ground = terrains.step(at=600, length=400, height=80)
    alpha = ground.sweep(500, 0, 700, 0, 40.0)
    assert alpha == pytest.approx(0.5)
    assert ground.sweep(500, 0, 700, 0, 90.0) is None          # high enough: clear
    assert ground.sweep(1100, 0, 900, 0, 40.0) == pytest.approx(0.5)   # coming back down
    assert ground.sweep(100, 0, 300, 0, 40.0) is None


def test_sweep_resting_on_a_top_is_clear():
    ground = terrains.step(at=600, length=400, height=80)
    assert ground.sweep(650, 0, 750, 0, 80.0) is None


def test_sweep_across_the_period_boundary():
    profile = Profile([100.0], [50.0, 0.0], period=200.0)   # high on [0, 100), low after
    ground = Terrain("test", [profile])
    assert ground.sweep(2150, 0, 2250, 0, 10.0) == pytest.approx(0.5)   # rises at 2200
    assert ground.sweep(2150, 0, 2250, 0, 60.0) is None
    assert ground.sweep(2110, 0, 2190, 0, 10.0) is None


def test_obstacle_sweep_only_on_its_side():
    ground = terrains.obstacle(at=600, height=70)
    assert ground.sweep(550, 130, 650, 130, 40.0) == pytest.approx(0.5)
    assert ground.sweep(550, -130, 650, -130, 40.0) is None


def test_profile_validation():
    with pytest.raises(ValueError):
        Profile([1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError):
        Profile([1.0], [0.0])
    with pytest.raises(ValueError):
        Terrain("bad", [Profile([], [0.0])], [0.0])


# -- a foot below the surface of its cell (pressed in by its leg's compliance) ----------

def test_a_pressed_in_foot_swings_off_without_a_collision():
    """Regression: a foot starting below the surface of its own cell was reported as
    colliding at once (alpha 0) whatever lay ahead."""
    ground = terrains.step(at=600, length=400, height=80)
    assert ground.sweep(500, 0, 550, 0, -1.0) is None            # on along the flat
    assert ground.sweep(550, 0, 450, 0, -1.0) is None            # and back
    assert ground.sweep(700, 0, 750, 0, 79.0) is None            # along the top of the step
    assert ground.sweep(950, 0, 1050, 0, 79.0) is None           # and off its far edge, down


def test_a_pressed_in_foot_still_runs_into_a_higher_face():
    ground = terrains.step(at=600, length=400, height=80)
    assert ground.sweep(500, 0, 650, 0, -1.0) == pytest.approx(100 / 150)
    assert ground.sweep(1100, 0, 900, 0, -1.0) == pytest.approx(0.5)


def test_faces_exactly_at_the_ends_of_a_path():
    ground = terrains.step(at=600, length=400, height=80)
    assert ground.sweep(500, 0, 600, 0, 40.0) == 1.0             # ends against the face
    assert ground.sweep(1100, 0, 1000, 0, 40.0) == 1.0
    assert ground.sweep(1000, 0, 900, 0, 40.0) == 0.0            # starts against it
    assert ground.sweep(1000, 0, 900, 0, -5.0) == 0.0            # pressed in, against it
    assert ground.sweep(600, 0, 700, 0, 40.0) is None            # x = 600 is on the step


def walked(profile: Profile, x0: float, x1: float, z: float) -> float | None:
    """Reference for :meth:`Profile.sweep`: walk the cells from x0 to x1; the foot is
    at max(z, ground) and runs into the first edge whose ground beyond is higher."""
    period = profile.period
    lo, hi = min(x0, x1), max(x0, x1)
    edges = [e + n * period for n in range(int(lo // period) - 1, int(hi // period) + 2)
             for e in [0.0, *profile.edges]] if period else list(profile.edges)
    edges = sorted(e for e in edges if lo < e < hi)
    level = z + 1e-6
    for e in (edges if x1 > x0 else edges[::-1]):
        near = profile.height(e - 1e-7 if x1 > x0 else e + 1e-7)
        beyond = profile.height(e + 1e-7 if x1 > x0 else e - 1e-7)
        if beyond > max(level, near):
            return e
    return None


def test_sweeps_agree_with_a_walk_over_the_cells():
    ground = terrains.abrupt(np.random.default_rng(4), hole_fraction=0.1)
    rng = np.random.default_rng(1)
    embedded = hits = 0
    for _ in range(2000):
        x0, y = rng.uniform(-7000, 13000), rng.uniform(-2000, 2000)
        x1 = x0 + rng.uniform(-120, 120)
        z = ground.height(x0, y) + rng.uniform(-8, 25)
        profile = ground.band(y)
        expected = walked(profile, x0, x1, z)
        assert profile.sweep(x0, x1, z) == pytest.approx(expected, abs=1e-6)
        alpha = ground.sweep(x0, y, x1, y, z)
        assert alpha == (None if expected is None
                         else pytest.approx((expected - x0) / (x1 - x0), abs=1e-9))
        embedded += ground.height(x0, y) > z + 1e-6
        hits += alpha is not None
    assert embedded > 300 and hits > 300          # both kinds of start, and both outcomes


def test_a_turned_foot_meets_the_side_of_a_higher_band():
    ground = terrains.obstacle(at=600, length=300, height=70, side=40)
    assert ground.sweep(700, 0, 700, 80, 30.0) == pytest.approx(0.5)   # across y = 40
    assert ground.sweep(700, 80, 700, 0, 30.0) is None                  # off it: down
    assert ground.sweep(700, 0, 700, 80, 80.0) is None                  # above it
    assert ground.sweep(700, 60, 700, 100, 60.0) is None                # pressed into it
