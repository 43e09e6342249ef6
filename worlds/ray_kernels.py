"""Compiled kernel of the exact planar ray cast: a fan of rays against edges and circles.

A *fan* is a set of rays that all lie on half-lines from one apex point (a sensor): each ray
starts at its own point on its half-line (at the apex itself, or where a beam leaves the
sensor's own hull) and is tested only against the edges inside the angle the edge subtends
from the apex. The rays' *nominal* angles are given sorted, with a slack ``reach`` by which a
ray's true direction may differ from its nominal one (a lidar's angular jitter), so that an
edge is paired with the rays whose sorted angle lies within its interval widened by the
slack: found by binary search, the work grows with the ray-edge crossings and the edge
count, not with rays x edges.

The plain-Python twin of the kernel is ``fan_cast.py_func`` (tested against it).
"""

from __future__ import annotations

import math

import numba

#: Rays this close (rad) outside an edge's angular interval are still tested.
ANGLE_PAD = 1e-9
#: Relative slack on the edge parameter, so that a hit on an edge's end point is never lost.
PARAM_EPS = 1e-12

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _position(key, x, right, k0, inv):  # pragma: no cover - compiled
    """``np.searchsorted(key, x, side="right" if right else "left")``, by a guess from the
    mean spacing (``k0 = key[0]``, ``inv`` = 1 / spacing) and a galloping walk from it."""
    m = key.shape[0]
    g = (x - k0) * inv
    i = 0 if not g > 0.0 else (m if g >= m else int(g))
    # gallop down or up to bracket the place, then bisect the bracket
    step = 1
    if i > 0 and (key[i - 1] > x if right else key[i - 1] >= x):
        hi = i - 1
        lo = hi - 1
        while lo >= 0 and (key[lo] > x if right else key[lo] >= x):
            hi = lo
            step *= 2
            lo = hi - step
        lo = max(lo + 1, 0)
    elif i < m and (key[i] <= x if right else key[i] < x):
        lo = i + 1
        hi = lo
        while hi < m and (key[hi] <= x if right else key[hi] < x):
            lo = hi + 1
            step *= 2
            hi = lo + step - 1
        hi = min(hi, m)
    else:
        return i
    # the place is in [lo, hi]: the first index whose key is past x
    while lo < hi:
        mid = (lo + hi) >> 1
        if key[mid] > x if right else key[mid] >= x:
            hi = mid
        else:
            lo = mid + 1
    return lo


@numba.njit(cache=True)
def fan_cast(ax, ay, rot, key, order, reach, far, s, u, tmax, p, q, d, chained, edge_on,
             entering, circles, best):  # pragma: no cover - compiled
    """Lower ``best`` to the nearest hit of each ray of one fan.

    Parameters
    ----------
    ax, ay : float
        The apex, metres: every ray lies on a half-line from it.
    rot : float
        Angle (rad) added to every nominal angle of ``key`` to give its world angle (a
        sensor's yaw; 0 when ``key`` holds world angles).
    key : (m,) float64, rad
        Nominal angles of the fan's rays, sorted ascending, within ``[-pi, pi)``.
    order : (m,) int64
        Index (into ``s``, ``u``, ``tmax``, ``best``) of the ray at each position of ``key``.
    reach : float
        Largest difference (rad, >= 0) between a ray's true direction and its nominal angle.
    far : float
        Edges and circles farther than this from the apex (metres) are skipped; ``inf``
        for none. Hits beyond ``far`` are the caller's to discard.
    s : (n, >= 2) float64, metres
        Start point of each ray (columns 0, 1), on its half-line from the apex.
    u : (n, 2) float64
        Unit direction of each ray.
    tmax : (n,) float64, metres
        Hits farther than this from the ray's start are ignored (``inf``: none).
    p, q, d : (e, 2) float64, metres
        Edge start points, end points and ``q - p``.
    chained : (e,) bool
        Whether edge ``e`` starts exactly where edge ``e - 1`` ends (consecutive edges of a
        ring): the angle of that shared vertex is then computed once.
    edge_on : (e,) bool
        Which edges take part.
    entering : bool
        Count only crossings into the solid, taking the edges for counter-clockwise rings
        (crossings with the edge's outward normal ``(dy, -dx)`` against the ray): a ray
        then passes out of a convex ring it starts inside, as pybullet's ray test passes
        out of a convex body. False: every crossing counts (a ray starting inside an
        obstacle stops where it leaves it).
    circles : (c, 3) float64, metres
        ``(cx, cy, r)``. A ray starting outside (or on) a circle stops at its near
        crossing, one starting inside at its far crossing.
    best : (n,) float64, metres, in/out
        Distance from each ray's start to its nearest hit so far (``inf``: none); only the
        fan's rays (``order``) are touched.

    Notes
    -----
    A hit is ``t >= 0`` along the ray with edge parameter in ``[-PARAM_EPS, 1 + PARAM_EPS]``,
    and rays parallel to an edge never hit it. The angular interval of an edge is the
    signed angle from its start to its end seen from the apex (wrapped to ``[-pi, pi)``),
    widened by :data:`ANGLE_PAD` and ``reach`` on both sides, split in two where it passes
    ``+pi``; that of a circle is its direction +- ``asin(r / distance)``, widened the same
    way (every ray, for an apex inside or on the circle).
    """
    m = key.shape[0]
    if m == 0:
        return
    # Where in ``key`` an angle falls: guessed from the mean spacing, then walked to the
    # exact place (a lidar's nominal angles are evenly spaced: one or two steps).
    k0 = key[0]
    inv = (m - 1) / (key[m - 1] - k0) if m > 1 and key[m - 1] > k0 else 0.0
    check_far = far < math.inf
    far2 = far * far
    a_end = 0.0  # the end-vertex angle of the last edge handled
    have_end = False  # whether a_end is that of edge e - 1
    for e in range(p.shape[0]):
        follows = have_end and chained[e]
        have_end = False
        if not edge_on[e]:
            continue
        px, py = p[e, 0] - ax, p[e, 1] - ay
        ex, ey = d[e, 0], d[e, 1]
        if check_far:
            # distance from the apex to the segment
            dd = ex * ex + ey * ey
            f = 0.0 if dd == 0.0 else min(max(-(px * ex + py * ey) / dd, 0.0), 1.0)
            cx, cy = px + f * ex, py + f * ey
            if cx * cx + cy * cy > far2:
                continue
        if follows:
            a0 = a_end
        else:
            a0 = math.atan2(py, px)
            if rot != 0.0:
                a0 = (a0 - rot + _PI) % _TWO_PI - _PI
        a1 = math.atan2(q[e, 1] - ay, q[e, 0] - ax)
        if rot != 0.0:
            a1 = (a1 - rot + _PI) % _TWO_PI - _PI
        a_end = a1
        have_end = True
        span = (a1 - a0 + _PI) % _TWO_PI - _PI
        lo = (a0 if span >= 0.0 else a0 + span) - ANGLE_PAD - reach
        hi = lo + abs(span) + 2.0 * ANGLE_PAD + 2.0 * reach
        if lo < -_PI:
            lo += _TWO_PI
        if hi < lo:
            hi += _TWO_PI
        first = _position(key, lo, False, k0, inv)
        last = _position(key, min(hi, _PI), True, k0, inv)
        wrapped = 0
        if hi > _PI:
            wrapped = _position(key, hi - _TWO_PI, True, k0, inv)
        for k in range(first, last + wrapped):
            if k >= last:
                k -= last  # the part of the interval past +pi: key positions 0 .. wrapped
            r = order[k]
            rx, ry = u[r, 0], u[r, 1]
            denom = rx * ey - ry * ex
            if denom == 0.0 or (entering and denom > 0.0):
                continue
            wx, wy = p[e, 0] - s[r, 0], p[e, 1] - s[r, 1]
            t = (wx * ey - wy * ex) / denom
            v = (wx * ry - wy * rx) / denom
            if t >= 0.0 and -PARAM_EPS <= v <= 1.0 + PARAM_EPS and t < best[r] and t <= tmax[r]:
                best[r] = t
    for c in range(circles.shape[0]):
        ccx, ccy, rad = circles[c, 0], circles[c, 1], circles[c, 2]
        dist = math.hypot(ccx - ax, ccy - ay)
        if check_far and dist - rad > far:
            continue
        if dist > rad:
            # the rays inside the angle the circle subtends from the apex
            half = math.asin(rad / dist) + ANGLE_PAD + reach
            mid = math.atan2(ccy - ay, ccx - ax) - rot
            lo = (mid - half + _PI) % _TWO_PI - _PI
            hi = lo + 2.0 * half
            first = _position(key, lo, False, k0, inv)
            last = _position(key, min(hi, _PI), True, k0, inv)
            wrapped = _position(key, hi - _TWO_PI, True, k0, inv) if hi > _PI else 0
        else:
            first, last, wrapped = 0, m, 0
        for k in range(first, last + wrapped):
            if k >= last:
                k -= last
            r = order[k]
            cx, cy = ccx - s[r, 0], ccy - s[r, 1]
            b = u[r, 0] * cx + u[r, 1] * cy
            cc = cx * cx + cy * cy - rad * rad
            disc = b * b - cc
            if disc < 0.0:
                continue
            root = math.sqrt(disc)
            t = b - root if cc >= 0.0 else b + root
            if t >= 0.0 and t < best[r] and t <= tmax[r]:
                best[r] = t
