"""Ground profiles for the legged robots: heights over the horizontal plane.

The ground is a height field made of lateral *bands* (strips of the world's y axis),
each with its own :class:`Profile`: a piecewise-constant height along the world's x
axis.  A robot walking along x puts its left feet in one band and its right feet in
another, so each side of the robot sees its own track, as in the dissertation's 2D
Genghis simulation (section 3.7.2, Figure 3.27).  Terrains (all heights in the same
units as the robot, about 1 mm):

``flat``      height 0 everywhere.
``abrupt``    random heights per cell (seeded ``numpy.random.Generator``) and a
              fraction of the cells holes (the Genghis simulator's default: 5 %, out
              of the legs' reach), independent per band and periodic in x and y, so
              each foot needs a variable time to find ground (Figure 3.32).
``step``      a step up of ``step_height`` at ``at``, flat on top for ``length``,
              then back down (the climbing experiments of section 3.7.2).
``hole``      a hole of ``depth`` and ``length`` under the left (or right) track.
``obstacle``  a block of ``height`` at the left (or right) side only (Figure 3.25).

Geometry and queries.  Each band's profile is also pymunk 7 ``Space`` s of static
``Segment`` s (a face at each edge where the height changes), built lazily stretch
by stretch, and the question "does a swinging foot, moving horizontally at height z,
run into a step face?" is a ``Space.segment_query_first`` along the foot's path
(:meth:`Terrain.sweep`).  A foot runs into a face where the ground rises in its
way above both z and the ground it comes from: a foot below the surface of its cell
(pressed in by its leg's compliance) is at that surface, as its leg gives, so it
meets a face rising above the surface and nothing else.  So each face reaches down
to the bottom of the world, and is in the ``ShapeFilter`` category of the direction
in which the ground rises across it; a query sees only the faces rising its way.
The foot-below-ground question ("how high is the ground under this foot?") is
asked six times per slice and is answered analytically by a bisection over the
same breakpoints (``bisect.bisect_right``, ~0.2 us) instead of a vertical pymunk
ray (~5 us), to keep the simulator above 20,000 slices/s; tests check the faces
against a walk over the same breakpoints.  Turning robots cross bands; a sweep is
split where it crosses a band edge and meets the side of the new band's ground there
when that is higher.
"""
from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np
import pymunk

TERRAINS = ("flat", "abrupt", "step", "hole", "obstacle")

_FAR = 1.0e5
"""How far down the faces of the pymunk geometry reach (the bottom of the world)."""
_STRETCH = 480.0
"""Length of x laid out as one pymunk space, on first use (16 abrupt cells): a new
terrain pays only for the stretches its robot's feet sweep through."""
_SKIM = 1.0e-6
"""A sweep runs this far above the foot, so a foot resting on ground of its own height
does not run into it."""
_RISES_RIGHT = 0b01
"""Category of a face where the ground is higher on its +x side."""
_RISES_LEFT = 0b10
"""Category of a face where the ground is higher on its -x side."""
_FACE = {True: pymunk.ShapeFilter(categories=_RISES_RIGHT),
         False: pymunk.ShapeFilter(categories=_RISES_LEFT)}
"""The filter of a face rising in +x (True) or in -x."""
_AHEAD = {True: pymunk.ShapeFilter(mask=_RISES_RIGHT), False: pymunk.ShapeFilter(mask=_RISES_LEFT)}
"""The query filter of a sweep in +x (True) or -x: the faces it can run into."""


@dataclass
class Profile:
    """Piecewise-constant ground height along world x in one lateral band.

    ``heights[k]`` holds on ``[edges[k-1], edges[k])`` (``heights[0]`` before the first
    edge, ``heights[-1]`` after the last).  With a ``period``, x is taken modulo the
    period and the edges lie inside ``(0, period)``.
    """

    edges: list[float]
    heights: list[float]
    period: float | None = None
    highest: float = field(init=False)
    _faces: list[tuple[float, float, float]] | None = field(default=None, init=False,
                                                             repr=False)
    _spaces: dict[int, pymunk.Space | None] = field(default_factory=dict, init=False,
                                                    repr=False)

    def __post_init__(self) -> None:
        if len(self.heights) != len(self.edges) + 1:
            raise ValueError("a profile needs one more height than edges")
        if any(b <= a for a, b in zip(self.edges, self.edges[1:])):
            raise ValueError("profile edges must be strictly increasing")
        self.highest = max(self.heights)

    def height(self, x: float) -> float:
        if self.period is not None:
            x %= self.period
        return self.heights[bisect_right(self.edges, x)]

    def faces(self) -> list[tuple[float, float, float]]:
        """(x, ground before, ground after) at each edge where the height changes, in
        order; a periodic profile laid out over two periods, so a sweep shifted into
        the first period may run on into the second."""
        if self._faces is None:
            edges, heights = self.edges, self.heights
            if self.period is not None:
                p = self.period
                edges, heights = edges + [p] + [e + p for e in edges], heights + heights
            self._faces = [(x, h, after) for x, (h, after) in zip(edges, pairwise(heights))
                           if after != h]
        return self._faces

    def space(self, stretch: int) -> pymunk.Space | None:
        """The faces on [stretch, stretch + 1) x :data:`_STRETCH` as static pymunk
        segments (built on first use), or None where there are none."""
        if stretch not in self._spaces:
            self._spaces[stretch] = _faces_space(self.faces(), stretch * _STRETCH,
                                                 (stretch + 1) * _STRETCH)
        return self._spaces[stretch]

    def sweep(self, x0: float, x1: float, z: float) -> float | None:
        """The first x on the way from ``x0`` to ``x1`` (at height ``z``) where the
        foot runs into a face (the ground rising in its way above ``z`` and above the
        ground before the face), or None when the path is clear."""
        if self.highest <= z or x0 == x1:
            return None
        level = z + _SKIM
        rightward = x1 > x0
        if not rightward and self._rises_at(x0, level, rightward):
            return x0       # on the edge, so in the cell after it, and against the face
        shift = 0.0
        if self.period is not None:
            shift = math.floor(min(x0, x1) / self.period) * self.period
        start, end = (x0 - shift, level), (x1 - shift, level)
        first, last = math.floor(start[0] / _STRETCH), math.floor(end[0] / _STRETCH)
        for stretch in range(first, last + 1) if rightward else range(first, last - 1, -1):
            space = self.space(stretch)
            if space is None:
                continue
            hit = space.segment_query_first(start, end, 0.0, _AHEAD[rightward])
            if hit is not None and hit.alpha == 0.0:     # a face at x0, decided above
                later = [hit for hit in space.segment_query(start, end, 0.0, _AHEAD[rightward])
                         if hit.alpha > 0.0]
                hit = min(later, key=lambda hit: hit.alpha) if later else None
            if hit is not None:
                return hit.point.x + shift
        return x1 if self._rises_at(x1, level, rightward) else None   # pymunk misses it

    def _rises_at(self, x: float, level: float, rightward: bool) -> bool:
        """Whether ``x`` is exactly an edge where the ground rises, in the direction of
        motion, above ``level`` and above the ground before the edge."""
        if self.period is not None:
            x %= self.period
        k = bisect_left(self.edges, x)
        if k < len(self.edges) and self.edges[k] == x:
            left, right = self.heights[k], self.heights[k + 1]
        elif self.period is not None and x == 0.0:
            left, right = self.heights[-1], self.heights[0]
        else:
            return False
        near, beyond = (left, right) if rightward else (right, left)
        return beyond > max(level, near)


def _faces_space(faces, lo: float, hi: float) -> pymunk.Space | None:
    """The ``faces`` (see :meth:`Profile.faces`) on [lo, hi) as segments on the static
    body of a new space, or None where there are none: each face from the bottom of the
    world up to the higher side (in two segments, the step itself and below it), in
    the category of the direction in which the ground rises across it.  No tops: no
    sweep can run into one."""
    xs = [x for x, _, _ in faces]
    chosen = faces[bisect_left(xs, lo):bisect_left(xs, hi)]
    if not chosen:
        return None
    space = pymunk.Space()
    body = space.static_body
    shapes = []
    for x, before, after in chosen:
        low, high = min(before, after), max(before, after)
        for face in (pymunk.Segment(body, (x, low), (x, high), 0.0),      # the step
                     pymunk.Segment(body, (x, -_FAR), (x, low), 0.0)):    # under it
            face.filter = _FACE[after > before]
            shapes.append(face)
    space.add(*shapes)
    return space


class Terrain:
    """A height field made of lateral bands, each with its own :class:`Profile`.

    ``band_edges`` split the y axis (band k lies on ``[band_edges[k-1],
    band_edges[k])``); with a ``band_period`` y is taken modulo it first.
    """

    def __init__(self, name: str, profiles: list[Profile], band_edges: list[float] = (),
                 band_period: float | None = None) -> None:
        if len(profiles) != len(band_edges) + 1:
            raise ValueError("a terrain needs one more profile than band edges")
        self.name = name
        self.profiles = list(profiles)
        self.band_edges = list(band_edges)
        self.band_period = band_period
        self._band_starts = [0.0, *self.band_edges]
        self.highest = max(p.highest for p in self.profiles)

    def band(self, y: float) -> Profile:
        if self.band_period is not None:
            y %= self.band_period
        return self.profiles[bisect_right(self.band_edges, y)]

    def height(self, x: float, y: float) -> float:
        """Ground height at world point (x, y)."""
        return self.band(y).height(x)

    def sweep(self, x0: float, y0: float, x1: float, y1: float, z: float) -> float | None:
        """Where a foot moving from (x0, y0) to (x1, y1) at height ``z`` first runs
        into a face, as a fraction of the path in [0, 1]; None if clear.  A face is
        where the ground rises in its way above ``z`` and above the ground it comes
        from (see the module docstring): a foot that starts below the surface of its
        cell is not stopped by that cell.  A path that crosses from one band into
        another (a turned robot's foot) meets the side of the new band's ground where
        it crosses, if that is higher in the same way."""
        if self.highest <= z:
            return None
        level = z + _SKIM
        cuts = [0.0, *self._band_crossings(y0, y1), 1.0]
        band = None
        for a, b in pairwise(cuts):
            xa, xb = x0 + a * (x1 - x0), x0 + b * (x1 - x0)
            before, band = band, self.band(y0 + 0.5 * (a + b) * (y1 - y0))
            if before is not None and band.height(xa) > max(level, before.height(xa)):
                return a
            hit = band.sweep(xa, xb, z) if abs(xb - xa) >= 1e-12 else None
            if hit is not None:
                return min(b, max(a, a + (b - a) * (hit - xa) / (xb - xa)))
        return None

    def _band_crossings(self, y0: float, y1: float) -> list[float]:
        """Fractions of the way from y0 to y1 where a band edge is crossed, in order."""
        if not self.band_edges or y0 == y1:
            return []
        lo, hi = min(y0, y1), max(y0, y1)
        edges = []
        if self.band_period is None:
            k = bisect_right(self.band_edges, lo)
            while k < len(self.band_edges) and self.band_edges[k] < hi:
                edges.append(self.band_edges[k])
                k += 1
        else:           # the edges of each period the path touches, from a bisection
            period, starts = self.band_period, self._band_starts
            for n in range(math.floor(lo / period), math.floor(hi / period) + 1):
                offset = n * period
                k = bisect_right(starts, lo, key=offset.__add__)   # key: the world y
                while k < len(starts) and offset + starts[k] < hi:
                    edges.append(offset + starts[k])
                    k += 1
        return sorted((e - y0) / (y1 - y0) for e in edges) if edges else edges


def flat() -> Terrain:
    return Terrain("flat", [Profile([], [0.0])])


def step(at: float = 600.0, length: float = 400.0, height: float = 80.0) -> Terrain:
    """A step up of ``height`` at x = ``at`` and back down ``length`` later."""
    return Terrain("step", [Profile([at, at + length], [0.0, height, 0.0])])


def _one_side(name: str, feature: Profile, side: float, left: bool) -> Terrain:
    """``feature`` for y >= ``side`` (left) or y < -``side`` (right), flat elsewhere."""
    if left:
        return Terrain(name, [Profile([], [0.0]), feature], [side])
    return Terrain(name, [feature, Profile([], [0.0])], [-side])


def hole(at: float = 600.0, length: float = 60.0, depth: float = 150.0,
         side: float = 0.0, left: bool = True) -> Terrain:
    """A hole of ``depth`` on ``[at, at + length)`` under the left track (y >= ``side``),
    or the right one."""
    return _one_side("hole", Profile([at, at + length], [0.0, -depth, 0.0]), side, left)


def obstacle(at: float = 600.0, length: float = 300.0, height: float = 70.0,
             side: float = 40.0, left: bool = True) -> Terrain:
    """A block of ``height`` on ``[at, at + length)`` at the left side (y >= ``side``)
    only, or at the right side."""
    return _one_side("obstacle", Profile([at, at + length], [0.0, height, 0.0]), side, left)


def abrupt(rng: np.random.Generator, roughness: float = 20.0, cell: float = 30.0,
           band_width: float = 60.0, bands: int = 32, period: float = 6000.0,
           hole_fraction: float = 0.0, hole_depth: float = 150.0) -> Terrain:
    """Random heights uniform in [-roughness, +roughness] on cells ``cell`` long and
    ``band_width`` wide; a fraction ``hole_fraction`` of cells are holes ``hole_depth``
    deep.  Periodic (``period`` in x, ``bands * band_width`` in y)."""
    cells = max(1, round(period / cell))
    period = cells * cell
    heights = rng.uniform(-roughness, roughness, size=(bands, cells))
    if hole_fraction > 0:
        heights[rng.random(size=(bands, cells)) < hole_fraction] = -hole_depth
    edges = [k * cell for k in range(1, cells)]
    profiles = [Profile(edges, [float(h) for h in row], period) for row in heights]
    band_edges = [k * band_width for k in range(1, bands)]
    return Terrain("abrupt", profiles, band_edges, bands * band_width)
