"""How well the walked trajectory follows the heading commands (section 3.6, Figures
3.20 and 3.21): the *heading error* of a run, segment by segment.

A heading command (r, alpha) (controllers/argos/heading.pcbl) holds from the slice it
is given to the next one.  The first ``TRANSIENT`` slices of each segment are left
out: the command reaches the token managers, the feet in the air are re-targeted and
the turn builds up.  Over the rest of the segment:

* **straight** (|r| >= ``STRAIGHT``): the *heading drift*, |change of the body's
  heading| in radians (the body should keep its heading; with a crab angle too);
* **turn in place** (r = 0 or |r| below ``IN_PLACE``): the *position drift*, the
  largest distance of the body centre from where it was (cm; it should turn about
  it);
* **arc**: the *walked turning radius*, the radius of the least-squares circle through
  the body centre's positions (Kasa's algebraic fit), against the commanded |r|:
  ``relative = |walked - |r|| / |r|``.  The body centre goes round the turning centre
  (equation 3.6) at distance |r| whatever alpha, so this holds for crab arcs too.
  An arc whose heading turned less than ``MIN_ARC`` is too short for a fit (the
  circle is then ill-determined): its radius is reported but not judged.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pcbl.core.values import to_json

STRAIGHT = 1_000_000.0
"""|r| from which a command is straight ahead (the controller's STRAIGHT, gait.pcbl)."""
IN_PLACE = 1.0
"""|r| below which a command turns in place (cm)."""
TRANSIENT = 20
"""Slices (2 s) at the start of a segment that are not measured."""
MIN_ARC = 0.5
"""Least turn of the heading (radians, about 30 degrees) over which an arc's radius
is judged."""


@dataclass(frozen=True)
class Segment:
    """One heading command and what was measured while it held."""

    kind: str
    """straight, turn or arc."""
    r: float
    alpha: float
    start: int
    """First slice measured (after the transient)."""
    end: int
    """Last slice measured."""
    value: float | None
    """straight: heading drift (rad); turn: position drift (cm); arc: walked radius
    (cm); None when the segment is shorter than the transient."""
    turned: float = 0.0
    """|change of heading| over the measured slices (rad)."""

    @property
    def relative(self) -> float | None:
        """An arc's relative radius error (None for the others, or an unmeasured arc)."""
        if self.kind != "arc" or self.value is None:
            return None
        return abs(self.value - abs(self.r)) / abs(self.r)

    @property
    def judged(self) -> bool:
        """Whether an arc is long enough for its radius to be judged."""
        return self.relative is not None and self.turned >= MIN_ARC

    def to_json(self) -> dict[str, Any]:
        out = {"kind": self.kind, "r": self.r, "alpha": round(self.alpha, 4),
               "from": self.start, "to": self.end, "value": _number(self.value)}
        if self.kind == "arc":
            out["relative"] = _number(self.relative)
            out["judged"] = self.judged
        return out


def _number(value: float | None) -> float | str | None:
    """``value`` for strict JSON: rounded, an infinite radius (a straight walk under an
    arc's command) as ``"inf"`` (:func:`pcbl.core.values.to_json`)."""
    return None if value is None else to_json(round(value, 4))


def kind_of(r: float) -> str:
    if abs(r) >= STRAIGHT:
        return "straight"
    return "turn" if abs(r) < IN_PLACE else "arc"


def circle_radius(xs: list[float], ys: list[float]) -> float:
    """The radius of the least-squares circle through the points (Kasa): solves
    x^2 + y^2 = 2 a x + 2 b y + c; infinite for points on a line (and for fewer
    than three distinct points)."""
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    # centred first, so that the fit does not lose digits far from the origin
    mx, my = x.mean(), y.mean()
    x, y = x - mx, y - my
    A = np.column_stack([2.0 * x, 2.0 * y, np.ones_like(x)])
    (a, b, c), _, rank, _ = np.linalg.lstsq(A, x * x + y * y, rcond=None)
    # points exactly on a line leave the system rank 2, and its least-norm solution
    # a circle of finite radius; nearly on a line, a centre very far away
    if rank < 3:
        return math.inf
    square = c + a * a + b * b
    if not math.isfinite(square) or square <= 0.0 or math.hypot(a, b) > 1e9:
        return math.inf
    return math.sqrt(square)


def segments(poses: list[tuple[float, float, float]],
             commands: list[tuple[int, float, float]]) -> list[Segment]:
    """The segments of a run: ``poses`` (x, y, heading) of the body at each frame
    (frame k is after k slices), ``commands`` (slice, r, alpha) in order, each given
    after that many slices (delivered in the next)."""
    out = []
    ends = [k for k, _, _ in commands[1:]] + [len(poses) - 1]
    for (k, r, alpha), end in zip(commands, ends):
        start = k + 1 + TRANSIENT
        kind = kind_of(r)
        if end - start < 2:
            out.append(Segment(kind, r, alpha, start, end, None))
            continue
        part = poses[start:end + 1]
        turned = abs(part[-1][2] - part[0][2])
        if kind == "straight":
            value = turned
        elif kind == "turn":
            x0, y0 = part[0][0], part[0][1]
            value = max(math.hypot(x - x0, y - y0) for x, y, _ in part)
        else:
            value = circle_radius([p[0] for p in part], [p[1] for p in part])
        out.append(Segment(kind, r, alpha, start, end, value, turned))
    return out


def heading_error(found: list[Segment]) -> dict[str, Any]:
    """The run's heading error: the largest relative radius error of the judged arcs,
    the largest heading drift of the straight segments and position drift of the
    turns in place (None where there is no such segment), and every segment; ready
    for strict JSON."""
    def largest(values):
        values = [v for v in values if v is not None]
        return _number(max(values)) if values else None
    return {"radius": largest(s.relative for s in found if s.judged),
            "straight_drift": largest(s.value for s in found if s.kind == "straight"),
            "turn_drift": largest(s.value for s in found if s.kind == "turn"),
            "segments": [s.to_json() for s in found]}
