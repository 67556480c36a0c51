"""Support polygon, centre of gravity and stability margin."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sim2d.legs import CIRCUIT, TRIPODS, hip_layout, neighbours
from sim2d.stability import (NO_SUPPORT_MARGIN, convex_hull, equilibrium, is_stable,
                             stability_margin)

SQUARE = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]


def test_hull_drops_inner_and_collinear_points():
    hull = convex_hull(SQUARE + [(0.0, 0.0), (0.0, -1.0), (1.0, 0.5)])
    assert sorted(hull) == sorted(SQUARE)


def test_hull_is_counter_clockwise():
    hull = convex_hull(SQUARE)
    area = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, hull[1:] + hull[:1]))
    assert area > 0


def test_margin_inside_is_distance_to_nearest_edge():
    assert stability_margin(SQUARE, (0.0, 0.0)) == pytest.approx(1.0)
    assert stability_margin(SQUARE, (0.5, 0.0)) == pytest.approx(0.5)


def test_margin_outside_is_negative_distance():
    assert stability_margin(SQUARE, (3.0, 0.0)) == pytest.approx(-2.0)
    assert stability_margin(SQUARE, (2.0, 2.0)) == pytest.approx(-math.sqrt(2))


def test_margin_on_the_boundary_is_zero():
    assert stability_margin(SQUARE, (1.0, 0.0)) == pytest.approx(0.0)


def test_fewer_than_three_feet():
    assert stability_margin([(0.0, -1.0), (0.0, 1.0)], (0.0, 0.0)) == 0.0
    assert stability_margin([(0.0, -1.0), (0.0, 1.0)], (3.0, 0.0)) == pytest.approx(-3.0)
    assert stability_margin([(4.0, 0.0)], (0.0, 3.0)) == pytest.approx(-5.0)
    assert stability_margin([], (0.0, 0.0)) == NO_SUPPORT_MARGIN
    assert not is_stable([(0.0, -1.0), (0.0, 1.0)], (0.0, 0.0))
    assert not is_stable([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)], (1.0, 0.0))


def test_is_stable():
    assert is_stable(SQUARE)
    assert not is_stable(SQUARE, (2.0, 0.0))
    assert not is_stable(SQUARE, (0.0, 0.0), minimum=1.5)


def test_circuit_and_neighbours():
    assert CIRCUIT == (1, 2, 4, 6, 5, 3)
    assert set(neighbours(1)) == {2, 3}
    assert set(neighbours(4)) == {2, 6}
    for tripod in TRIPODS:      # a tripod never holds two neighbours
        assert not any(n in tripod for leg in tripod for n in neighbours(leg))


def test_rule_3_1_suffices_for_genghis_tripods():
    """Any tripod posture within the workspace holds the centre of gravity."""
    layout = hip_layout(150.0, 130.0)
    rng = np.random.default_rng(0)
    for xs in rng.uniform(-50, 50, size=(500, 6)):
        for tripod in TRIPODS:
            feet = [(layout[i - 1][0] + xs[i - 1], layout[i - 1][1]) for i in tripod]
            assert stability_margin(feet) > 20.0


# -- the spring equilibrium -----------------------------------------------------------

US = [150.0, 150.0, 0.0, 0.0, -150.0, -150.0]
VS = [130.0, -130.0, 130.0, -130.0, 130.0, -130.0]


def loads(found, rs, sag=6.0):
    (h, p, q), active = found
    return {i: (rs[i] - h - p * US[i] - q * VS[i]) / sag for i in active}


def test_six_feet_on_flat_ground_share_the_weight():
    rs = [80.0] * 6
    found = equilibrium(range(6), list(range(6)), US, VS, rs, 6.0)
    assert found[0] == pytest.approx((79.0, 0.0, 0.0))
    assert list(loads(found, rs).values()) == pytest.approx([1 / 6] * 6)


def test_a_raised_tripod_leaves_the_other_tripod_carrying():
    rs = [40.0, 80.0, 80.0, 40.0, 40.0, 80.0]        # legs 1, 4, 5 raised by 40
    found = equilibrium(range(6), list(range(6)), US, VS, rs, 6.0)
    assert found[1] == [1, 2, 5]
    assert sum(loads(found, rs).values()) == pytest.approx(1.0)
    assert all(f > 0 for f in loads(found, rs).values())


def test_loads_balance_the_weight_and_its_moments():
    rs = [83.0, 80.0, 81.0, 79.0, 77.0, 80.5]
    found = equilibrium(range(6), list(range(6)), US, VS, rs, 6.0)
    f = loads(found, rs)
    assert sum(f.values()) == pytest.approx(1.0)
    assert sum(f[i] * US[i] for i in f) == pytest.approx(0.0, abs=1e-9)
    assert sum(f[i] * VS[i] for i in f) == pytest.approx(0.0, abs=1e-9)


def test_no_support_when_the_cog_is_outside():
    rs = [80.0, 80.0, -1e3, -1e3, -1e3, -1e3]         # only the front feet can touch
    assert equilibrium(range(6), list(range(6)), US, VS, rs, 6.0) is None
    rs = [80.0, 80.0, 0.0, 0.0, 0.0, 0.0]             # short rear legs: it tips back
    (_, p, _), active = equilibrium(range(6), list(range(6)), US, VS, rs, 6.0)
    assert p > 0.2 and {0, 1} <= set(active)
    assert equilibrium([0, 2, 4], [0, 2, 4], US, VS, [80.0] * 6, 6.0) is None   # a line


def test_a_case_where_plain_newton_steps_cycle():
    """Regression: a low, pitched body where undamped active-set steps fail."""
    us = [125.0, 127.34655897362002, 25.0, -25.0, -175.00000000000006, -125.0]
    rs = [13.0818611591467, 7.897969851670126, 20.077003207757812, 17.732981537617224,
          45.7506609435455, 23.83363408387033]
    found = equilibrium(range(6), list(range(6)), us, VS, rs, 6.0)
    assert found is not None
    (h, p, q), active = found
    f = [(rs[i] - h - p * us[i] - q * VS[i]) / 6.0 for i in range(6)]
    assert all(f[i] > 0 for i in active) and all(f[i] <= 0 for i in set(range(6)) - set(active))
    assert sum(f[i] for i in active) == pytest.approx(1.0)
