"""Ground for the 3-DOF legged robots: a height map over the horizontal plane.

The Genghis simulator's ground (:mod:`sim2d.terrain`) is lateral bands of profiles
along x, because its 2-DOF legs walk straight tracks.  A robot that turns and walks
along any heading (section 3.6, heading control) needs heights over the whole X-Y
plane: a :class:`HeightMap` is a function ``height(x, y)`` (units: centimetres, as
the robot) plus the obstacles as polygons, which the simulator makes pymunk static
shapes so that they stop the body.  Terrains (the dissertation's simulated grounds,
section 3.7.2: "we can define different ground shapes"):

``flat``      height 0 everywhere.
``slope``     flat up to ``at``, then rising along x at ``angle`` (radians) for
              ``length``, then flat again at the top.
``step``      a step up of ``step_height`` at ``at``, flat on top for ``length``, then
              back down (Figure 3.19: the 20 cm step Argos climbs).
``hole``      a rectangular hole of ``depth`` from ``at`` for ``length`` along x, across
              y in [``y0``, ``y1``] (a foot above a hole must search for a foothold).
``rocks``     round flat-topped rocks (seeded): ``count`` of them with radii and
              heights drawn uniformly, scattered over x in [``at``, ``at + length``] and
              y in [-``width``/2, ``width``/2].
``abrupt``    random heights per square cell (seeded), uniform in [-``roughness``,
              ``roughness``], and a fraction of the cells holes ``depth`` deep;
              periodic with ``PERIOD_CELLS`` cells in x and y.
``obstacle``  a block ``height`` high from ``at`` for ``length``, across y in
              [``y0``, ``y1``]: a wall when it is higher than the body's clearance,
              and then also a pymunk polygon the body cannot pass.
``cliff``     the ground drops by ``depth`` at ``at``, across all y, and stays down
              for ``length`` (by default the rest of the world): a large descending
              step where no foothold can be found in the bottom part (section 3.7.1,
              path planning), when ``depth`` is out of the legs' reach.

Heights are answered analytically (a comparison or a table look-up, well under a
microsecond) because each slice asks for many of them.  Every generator that draws
takes a seeded ``numpy.random.Generator``: the same seed gives the same ground.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

TERRAINS = ("flat", "slope", "step", "hole", "rocks", "abrupt", "obstacle", "cliff")

PERIOD_CELLS = 64
"""Cells of abrupt terrain along each axis before it repeats."""
_ROCK_BUCKET = 20.0
"""Side of the square buckets rocks are filed in for look-ups."""

Polygon = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class HeightMap:
    """Ground heights over the plane and the obstacles on it."""

    name: str
    height: Callable[[float, float], float]
    """Ground height at world (x, y)."""
    highest: float
    """No ground is higher than this."""
    blocks: tuple[Polygon, ...] = field(default=())
    """Footprints of the obstacles (counter-clockwise): pymunk static shapes that stop
    the body (their heights are part of ``height``)."""


def flat() -> HeightMap:
    return HeightMap("flat", lambda x, y: 0.0, 0.0)


def slope(at: float, angle: float, length: float) -> HeightMap:
    grade = math.tan(angle)
    top = grade * length

    def height(x: float, y: float) -> float:
        if x <= at:
            return 0.0
        return top if x >= at + length else grade * (x - at)
    return HeightMap("slope", height, max(0.0, top))


def step(at: float, length: float, step_height: float) -> HeightMap:
    end = at + length

    def height(x: float, y: float) -> float:
        return step_height if at <= x < end else 0.0
    return HeightMap("step", height, max(0.0, step_height))


def hole(at: float, length: float, y0: float, y1: float, depth: float) -> HeightMap:
    end = at + length

    def height(x: float, y: float) -> float:
        return -depth if at <= x < end and y0 <= y < y1 else 0.0
    return HeightMap("hole", height, 0.0)


def obstacle(at: float, length: float, y0: float, y1: float, block_height: float,
             wall: bool) -> HeightMap:
    """A block; with ``wall`` its footprint also stops the body."""
    end = at + length

    def height(x: float, y: float) -> float:
        return block_height if at <= x < end and y0 <= y < y1 else 0.0
    footprint = ((at, y0), (end, y0), (end, y1), (at, y1))
    return HeightMap("obstacle", height, max(0.0, block_height),
                     (footprint,) if wall else ())


def cliff(at: float, depth: float, length: float = math.inf) -> HeightMap:
    """A drop of ``depth`` at x = ``at`` over all y, down for ``length`` along x."""
    end = at + length

    def height(x: float, y: float) -> float:
        return -depth if at <= x < end else 0.0
    return HeightMap("cliff", height, 0.0)


def rocks(rng: np.random.Generator, count: int, at: float, length: float, width: float,
          radius: tuple[float, float], rock_height: tuple[float, float]) -> HeightMap:
    """``count`` cylinders; where rocks overlap the higher one counts."""
    xs = rng.uniform(at, at + length, size=count)
    ys = rng.uniform(-width / 2, width / 2, size=count)
    rs = rng.uniform(radius[0], radius[1], size=count)
    hs = rng.uniform(rock_height[0], rock_height[1], size=count)
    buckets: dict[tuple[int, int], list[tuple[float, float, float, float]]] = {}
    for x, y, r, h in zip(xs.tolist(), ys.tolist(), rs.tolist(), hs.tolist()):
        for bx in range(math.floor((x - r) / _ROCK_BUCKET), math.floor((x + r) / _ROCK_BUCKET) + 1):
            for by in range(math.floor((y - r) / _ROCK_BUCKET),
                            math.floor((y + r) / _ROCK_BUCKET) + 1):
                buckets.setdefault((bx, by), []).append((x, y, r * r, h))
    empty: list = []

    def height(x: float, y: float) -> float:
        best = 0.0
        for cx, cy, r2, h in buckets.get((math.floor(x / _ROCK_BUCKET),
                                          math.floor(y / _ROCK_BUCKET)), empty):
            if h > best and (x - cx) ** 2 + (y - cy) ** 2 <= r2:
                best = h
        return best
    return HeightMap("rocks", height, max([0.0, *hs.tolist()]))


def abrupt(rng: np.random.Generator, roughness: float, cell: float,
           hole_fraction: float = 0.0, depth: float = 0.0) -> HeightMap:
    """Random cell heights (and holes), periodic; the cell under the robot's start
    (the origin) is as random as any other."""
    n = PERIOD_CELLS
    heights = rng.uniform(-roughness, roughness, size=(n, n))
    holes = rng.random((n, n)) < hole_fraction
    heights = np.where(holes, -depth, heights)
    table = heights.tolist()

    def height(x: float, y: float) -> float:
        return table[math.floor(x / cell) % n][math.floor(y / cell) % n]
    return HeightMap("abrupt", height, float(heights.max()))
