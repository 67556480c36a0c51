"""The heading error of a run (pcbl/trajectory.py, section 3.6, Figures 3.20-3.21):
the least-squares circle through a track, and the segments of a run cut at its
heading commands, on tracks made by hand."""
from __future__ import annotations

import json
import math

import pytest

from pcbl import trajectory
from pcbl.trajectory import STRAIGHT, TRANSIENT, circle_radius, heading_error, segments


def arc(cx: float, cy: float, radius: float, start: float, stop: float, n: int):
    angles = [start + (stop - start) * k / (n - 1) for k in range(n)]
    return ([cx + radius * math.cos(a) for a in angles],
            [cy + radius * math.sin(a) for a in angles])


@pytest.mark.parametrize("cx,cy,radius,span", [
    (0.0, 0.0, 150.0, 2 * math.pi), (-40.0, 250.0, 150.0, 0.7),
    (1e5, -3e4, 300.0, 0.5),                  # far from the origin: centred before the fit
    (12.0, 5.0, 0.5, math.pi)])
def test_circle_radius_of_points_on_a_circle(cx, cy, radius, span):
    xs, ys = arc(cx, cy, radius, 0.3, 0.3 + span, 40)
    assert circle_radius(xs, ys) == pytest.approx(radius, rel=1e-6)


@pytest.mark.parametrize("xs,ys", [
    ([0.0, 1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 0.0]),
    ([-5.0, 0.0, 5.0, 10.0], [10.0, 0.0, -10.0, -20.0]),
    ([1e5 + k for k in range(50)], [2.0 * k for k in range(50)]),
    ([1.0, 2.0], [1.0, 5.0]),                  # two points: no circle
    ([3.0, 3.0, 3.0], [4.0, 4.0, 4.0])])       # one point
def test_circle_radius_of_a_line_is_infinite(xs, ys):
    assert circle_radius(xs, ys) == math.inf


def synthetic_run():
    """Straight along x for 100 slices, a turn in place for 100 (0.02 rad a slice),
    then an arc of radius 200 about (100, 200), 0.01 rad a slice, to slice 400."""
    poses = [(float(k), 0.0, 0.0) for k in range(101)]
    poses += [(100.0, 0.0, 0.02 * (k - 100)) for k in range(101, 201)]
    turned = poses[-1][2]
    for k in range(201, 401):
        a = 0.01 * (k - 200)
        poses.append((100.0 + 200.0 * math.sin(a), 200.0 - 200.0 * math.cos(a), turned + a))
    commands = [(0, STRAIGHT, 0.0), (100, 0.0, 0.0), (200, 180.0, 0.0)]
    return poses, commands


def test_segments_of_a_synthetic_run():
    poses, commands = synthetic_run()
    straight, turn, arc_ = segments(poses, commands)
    assert [s.kind for s in (straight, turn, arc_)] == ["straight", "turn", "arc"]
    assert (straight.start, straight.end) == (1 + TRANSIENT, 100)
    assert (turn.start, turn.end) == (101 + TRANSIENT, 200)
    assert (arc_.start, arc_.end) == (201 + TRANSIENT, 400)
    assert straight.value == pytest.approx(0.0)                 # no heading drift
    assert turn.value == pytest.approx(0.0)                     # turned about its centre
    assert turn.turned == pytest.approx(0.02 * (200 - 101 - TRANSIENT))
    assert arc_.value == pytest.approx(200.0)                    # walked 200 for 180
    assert arc_.relative == pytest.approx(20.0 / 180.0)
    assert arc_.judged and not straight.judged and turn.relative is None


def test_heading_error_takes_the_worst_segment_and_is_strict_json():
    poses, commands = synthetic_run()
    poses[100] = (100.0, 0.0, 0.5)                               # drifted 0.5 rad going straight
    error = heading_error(segments(poses, commands))
    assert error["radius"] == pytest.approx(20.0 / 180.0, abs=1e-4)
    assert error["straight_drift"] == pytest.approx(0.5)
    assert error["turn_drift"] == pytest.approx(0.0)
    assert [s["kind"] for s in error["segments"]] == ["straight", "turn", "arc"]
    json.dumps(error, allow_nan=False)


def test_an_arc_too_short_or_walked_straight_is_not_judged():
    poses = [(float(k), 0.0, 0.0) for k in range(200)]
    short, straight = segments(poses, [(0, 150.0, 0.0), (TRANSIENT, 150.0, 0.0)])
    assert short.value is None and not short.judged                # shorter than the transient
    assert straight.value == math.inf and not straight.judged      # heading never turned
    error = heading_error([short, straight])
    assert error["radius"] is None
    assert error["segments"][1]["value"] == "inf"
    json.dumps(error, allow_nan=False)


def test_kinds_of_commands():
    assert trajectory.kind_of(STRAIGHT) == trajectory.kind_of(-2 * STRAIGHT) == "straight"
    assert trajectory.kind_of(0.0) == trajectory.kind_of(-0.001) == "turn"
    assert trajectory.kind_of(150.0) == trajectory.kind_of(-150.0) == "arc"
