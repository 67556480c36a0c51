"""Static stability of a legged robot: support polygon, centre of gravity, margin.

The support polygon is the convex hull of the grounded feet projected on the
horizontal plane (section 3.6.1, Rule 3.1 and Figure 3.10); a posture is statically
stable when the vertical projection of the centre of gravity (COG) lies inside it.
The stability margin is the signed distance of the COG to the polygon's boundary:
positive inside, negative outside.  With fewer than three feet, or feet on one
line, there is no polygon: the margin is minus the distance of the COG to the
feet's hull (a segment or a point, so never positive) and the support is unstable
whatever the margin; with no foot at all it is :data:`NO_SUPPORT_MARGIN`.

Which feet carry the body, and how much, is the spring equilibrium of
:func:`equilibrium`: each foot is a stiff spring between the ground and the body's
underside; the underside is a plane ``h + p*u + q*v`` over body-frame points
(u along the body, v to the left), and the feet that carry weight are those the
plane presses into the ground.  Its solution holds the COG inside the polygon of
the loaded feet (their loads are a convex combination), so no solution is a fall.
"""
from __future__ import annotations

import math

Point = tuple[float, float]

NO_SUPPORT_MARGIN = -1000.0
"""The margin with no foot on the ground (more negative than any real distance)."""


def convex_hull(points: list[Point]) -> list[Point]:
    """The hull's vertices counter-clockwise, collinear points dropped
    (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    return _chain(pts)[:-1] + _chain(reversed(pts))[:-1]


def _chain(pts) -> list[Point]:
    """One half of the monotone chain: the points that turn left (counter-clockwise)."""
    chain: list[Point] = []
    for p in pts:
        px, py = p
        while len(chain) >= 2:
            (ox, oy), (ax, ay) = chain[-2], chain[-1]
            if (ax - ox) * (py - oy) - (ay - oy) * (px - ox) > 0:
                break
            chain.pop()
        chain.append(p)
    return chain


def _segment_distance(p: Point, a: Point, b: Point) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy)
                                               / length2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def stability_margin(feet: list[Point], cog: Point = (0.0, 0.0)) -> float:
    """Signed distance of ``cog`` to the boundary of the support polygon of ``feet``."""
    hull = convex_hull(feet)
    if not hull:
        return NO_SUPPORT_MARGIN
    if len(hull) == 1:
        return -math.hypot(cog[0] - hull[0][0], cog[1] - hull[0][1])
    if len(hull) == 2:
        return -_segment_distance(cog, hull[0], hull[1])
    cx, cy = cog
    edges = list(zip(hull, hull[1:] + hull[:1]))
    sides = [(bx - ax) * (cy - ay) - (by - ay) * (cx - ax) for (ax, ay), (bx, by) in edges]
    if min(sides) >= 0:     # the COG is left of (inside) every edge
        return min(side / math.hypot(bx - ax, by - ay)
                   for side, ((ax, ay), (bx, by)) in zip(sides, edges))
    return -min(_segment_distance(cog, a, b) for a, b in edges)


def is_stable(feet: list[Point], cog: Point = (0.0, 0.0), minimum: float = 0.0) -> bool:
    """True when at least three non-collinear feet hold the COG at least ``minimum``
    inside their support polygon."""
    return len(convex_hull(feet)) >= 3 and stability_margin(feet, cog) >= minimum


NEWTON_STEPS = 12
"""Iterations of :func:`equilibrium` before it falls back to enumeration."""
MAX_SLOPE = 1.0
"""Steeper than this (45 degrees) the small-angle plane means the body is on its side."""


def support_plane(active, us, vs, rs, sag):
    """The body underside (h, p, q) -- height h + p*u + q*v at body-frame point
    (u, v) -- where the springs of ``active`` feet carry the weight with the COG at
    the body centre: the normal equations of the least-squares fit to the required
    heights ``rs`` with the sag ``sag`` (= compliance).  ``us``, ``vs`` are the
    feet's body-frame positions and ``rs[i]`` the height the underside would have at
    foot i if the foot just touched the ground (ground height minus the leg's z);
    the load on foot i is ``(rs[i] - plane at i) / sag``.  None when singular
    (fewer than three feet, or feet on a line)."""
    su = sv = suu = suv = svv = sr = sru = srv = 0.0
    for i in active:
        u = us[i]
        v = vs[i]
        r = rs[i]
        su += u
        sv += v
        suu += u * u
        suv += u * v
        svv += v * v
        sr += r
        sru += r * u
        srv += r * v
    return _solve_plane(len(active), (su, sv, suu, suv, svv, sr, sru, srv), sag)


def _solve_plane(n, sums, sag):
    """:func:`support_plane` from the ``sums`` over its ``n`` feet of u, v, u*u, u*v,
    v*v, r, r*u and r*v (Cramer's rule on the 3x3 normal equations)."""
    su, sv, suu, suv, svv, sr, sru, srv = sums
    sr -= sag
    c00 = suu * svv - suv * suv
    c01 = sv * suv - su * svv
    c02 = su * suv - suu * sv
    det = n * c00 + su * c01 + sv * c02
    if det <= 1e-9 * n * suu * svv or n < 3:
        return None
    c11 = n * svv - sv * sv
    c12 = su * sv - n * suv
    c22 = n * suu - su * su
    return ((c00 * sr + c01 * sru + c02 * srv) / det,
            (c01 * sr + c11 * sru + c12 * srv) / det,
            (c02 * sr + c12 * sru + c22 * srv) / det)


def _pressed(candidates, plane, us, vs, rs) -> list[int]:
    h, p, q = plane
    return [i for i in candidates if rs[i] - h - p * us[i] - q * vs[i] > 0.0]


def _energy(candidates, plane, us, vs, rs, sag) -> float:
    """The springs' energy plus the weight's potential energy, in units of the
    compliance: the equilibrium is its minimum (convex in the plane)."""
    h, p, q = plane
    energy = sag * h
    for i in candidates:
        d = rs[i] - h - p * us[i] - q * vs[i]
        if d > 0.0:
            energy += 0.5 * d * d
    return energy


def equilibrium(candidates, active, us, vs, rs, sag):
    """Spring equilibrium: the feet that carry weight are the feet pressed into the
    ground by the plane they support (see :func:`support_plane` for the arguments;
    ``candidates`` are the feet that may touch, ``active`` a first guess).  Returns
    (plane, active) or None when no support holds the body (a fall), counting a
    slope over :data:`MAX_SLOPE` as none."""
    found = _newton(candidates, active, us, vs, rs, sag)
    if found is None or abs(found[0][1]) > MAX_SLOPE or abs(found[0][2]) > MAX_SLOPE:
        return None
    return found


def _newton(candidates, active, us, vs, rs, sag):
    """A semismooth Newton iteration from the support ``active``, damped by an
    Armijo line search on :func:`_energy` so it cannot cycle."""
    plane = support_plane(active, us, vs, rs, sag)
    for _ in range(NEWTON_STEPS):
        if plane is None:
            return None
        pressed = _pressed(candidates, plane, us, vs, rs)
        if pressed == active:
            return plane, active
        newton = support_plane(pressed, us, vs, rs, sag)
        if newton is None:       # too few pressed for a Newton step
            return _enumerate(candidates, us, vs, rs, sag)
        if _pressed(candidates, newton, us, vs, rs) == pressed:
            return newton, pressed          # the minimum of its own piece: the minimum
        e0 = _energy(candidates, plane, us, vs, rs, sag)
        step = 1.0
        while step > 1e-4:
            trial = tuple(a + step * (b - a) for a, b in zip(plane, newton))
            if _energy(candidates, trial, us, vs, rs, sag) < e0:
                break
            step *= 0.5
        plane, active = trial, None
    return _enumerate(candidates, us, vs, rs, sag)


def _enumerate(candidates, us, vs, rs, sag):
    """The equilibrium by trying every support of three or more candidates, for the
    rare cases the Newton iteration cannot finish: by convexity at most one support
    is consistent (its plane presses exactly its own feet).

    Supports are tried in the order of their bit masks over ``candidates``; the sums
    of a mask are those of the mask without its highest bit plus that foot's terms,
    the very additions :func:`support_plane` makes in the same order, so each plane
    is its plane bit for bit, at about half the cost (a search that finds no support,
    a fall, tries them all)."""
    candidates = list(candidates)
    n = len(candidates)
    if n > 12:
        return None
    feet = [(us[i], vs[i], rs[i]) for i in candidates]
    sums = [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]
    counts = [0]
    for mask in range(1, 1 << n):
        top = mask.bit_length() - 1
        rest = mask ^ (1 << top)
        u, v, r = feet[top]
        su, sv, suu, suv, svv, sr, sru, srv = sums[rest]
        s = (su + u, sv + v, suu + u * u, suv + u * v, svv + v * v, sr + r, sru + r * u,
             srv + r * v)
        sums.append(s)
        count = counts[rest] + 1
        counts.append(count)
        if count < 3:
            continue
        plane = _solve_plane(count, s, sag)
        if plane is None:
            continue
        h, p, q = plane
        bit = 1
        for u, v, r in feet:        # does it press exactly its own feet?
            if (r - h - p * u - q * v > 0.0) != (mask & bit != 0):
                break
            bit <<= 1
        else:
            return plane, [candidates[k] for k in range(n) if mask >> k & 1]
    return None
