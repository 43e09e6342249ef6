"""Compiled static checks of kinematic motion: a lane's gap and a turn's free disc.

The loops of :class:`sim.kinematic_clearance.StaticClearance` over a world's obstacle
edges (each tagged with its obstacle) and exact circles, so that starting a leg costs
microseconds however many robots start one. The shapely versions they replace are kept
as the reference of the tests (``StaticClearance.drive_gap_shapely``).

- :func:`lane_gap_static`: the least distance ahead of the bumper of what lies in the
  lane: edges clipped to the lane rectangle (Liang-Barsky), circles met exactly, the two
  lane corners at the bumper tested for lying inside an obstacle (crossing parity per
  obstacle), and the domain walls, which the lane's front edge meets first at one of its
  two ends (the domain is a convex rectangle).
- :func:`disc_clear`: whether a disc keeps a distance from every edge, circle and wall.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def wall_ray(px, py, ux, uy, x0, y0, x1, y1):  # pragma: no cover - compiled
    """Distance (m) from a point to the domain's boundary along a unit direction (0 when
    the point is outside the domain)."""
    if not (x0 <= px <= x1 and y0 <= py <= y1):
        return 0.0
    t = math.inf
    if ux > 0.0:
        t = min(t, (x1 - px) / ux)
    elif ux < 0.0:
        t = min(t, (x0 - px) / ux)
    if uy > 0.0:
        t = min(t, (y1 - py) / uy)
    elif uy < 0.0:
        t = min(t, (y0 - py) / uy)
    return max(t, 0.0)


@numba.njit(cache=True)
def lane_gap_static(x, y, yaw, hl, lane, reach, p, q, owner, n_owners, circles, domain,
                    parity):  # pragma: no cover - compiled
    """Distance (m) from the bumper to the nearest obstacle or wall in the lane, or inf.

    Parameters
    ----------
    x, y, yaw : float
        Body pose, metres and radians.
    hl, lane, reach : float, metres
        Centre to bumper; the lane's half width; its length ahead of the bumper (nothing
        beyond counts).
    p, q : (E, 2) float64, metres
        Obstacle edges (closed rings).
    owner : (E,) int64
        Obstacle of each edge, in ``0 .. n_owners - 1``.
    circles : (C, 3) float64, metres
        ``(cx, cy, r)`` of exact circles.
    domain : (4,) float64, metres
        ``(xmin, ymin, xmax, ymax)``.
    parity : (n_owners, 2) bool
        Scratch.

    Returns
    -------
    float
        ``min(forward) - hl`` over the obstacles and walls in the lane (0 when one reaches
        the bumper line), ``inf`` when nothing lies within ``reach``.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    best = math.inf
    for side in (-1.0, 1.0):
        px = x + c * hl - s * side * lane
        py = y + s * hl + c * side * lane
        best = min(best, wall_ray(px, py, c, s, domain[0], domain[1], domain[2], domain[3]))
    lo, hi = hl, hl + min(reach, best)
    for k in range(n_owners):
        parity[k, 0] = False
        parity[k, 1] = False
    # the lane's bumper corners in the world, for the inside test
    ax = x + c * hl + s * lane
    ay = y + s * hl - c * lane
    bx = x + c * hl - s * lane
    by = y + s * hl + c * lane
    for e in range(p.shape[0]):
        # inside test: a ray towards +x from each corner crosses the edge
        y0, y1 = p[e, 1], q[e, 1]
        for k in range(2):
            cy = ay if k == 0 else by
            cx = ax if k == 0 else bx
            if (y0 > cy) != (y1 > cy):
                xc = p[e, 0] + (cy - y0) * (q[e, 0] - p[e, 0]) / (y1 - y0)
                if xc > cx:
                    parity[owner[e], k] = not parity[owner[e], k]
        # the edge in the body frame, clipped to the lane rectangle
        dx0, dy0 = p[e, 0] - x, p[e, 1] - y
        dx1, dy1 = q[e, 0] - x, q[e, 1] - y
        f0, l0 = dx0 * c + dy0 * s, -dx0 * s + dy0 * c
        f1, l1 = dx1 * c + dy1 * s, -dx1 * s + dy1 * c
        t0, t1 = 0.0, 1.0
        df = f1 - f0
        ok = True
        for bound in range(4):  # g(t) = g0 + t (g1 - g0) >= 0 inside each side of the lane
            if bound == 0:
                g0, g1 = f0 - lo, f1 - lo
            elif bound == 1:
                g0, g1 = hi - f0, hi - f1
            elif bound == 2:
                g0, g1 = l0 + lane, l1 + lane
            else:
                g0, g1 = lane - l0, lane - l1
            if g0 < 0.0 and g1 < 0.0:
                ok = False
                break
            if g0 < 0.0:
                t0 = max(t0, g0 / (g0 - g1))
            elif g1 < 0.0:
                t1 = min(t1, g0 / (g0 - g1))
            if t0 > t1:
                ok = False
                break
        if ok:
            best = min(best, min(f0 + t0 * df, f0 + t1 * df) - hl)
    for k in range(n_owners):
        if parity[k, 0] or parity[k, 1]:
            return 0.0
    for k in range(circles.shape[0]):
        dx, dy = circles[k, 0] - x, circles[k, 1] - y
        cf, cl, r = dx * c + dy * s, -dx * s + dy * c, circles[k, 2]
        d = 0.0 if abs(cl) <= lane else abs(cl) - lane
        if d > r:
            continue
        half = math.sqrt(r * r - d * d)
        if cf + half < lo or cf - half > hi:
            continue
        best = min(best, max(cf - half, lo) - hl)
    return best if best <= reach else math.inf


@numba.njit(cache=True)
def disc_clear(x, y, radius, keep, p, q, circles, domain):  # pragma: no cover - compiled
    """Whether the disc of ``radius`` at ``(x, y)`` keeps more than ``keep`` metres from
    every edge and circle, and lies ``keep`` inside the domain."""
    if (x - radius - keep < domain[0] or x + radius + keep > domain[2]
            or y - radius - keep < domain[1] or y + radius + keep > domain[3]):
        return False
    need = radius + keep
    for e in range(p.shape[0]):
        ex, ey = q[e, 0] - p[e, 0], q[e, 1] - p[e, 1]
        dd = ex * ex + ey * ey
        wx, wy = x - p[e, 0], y - p[e, 1]
        f = 0.0 if dd == 0.0 else min(max((wx * ex + wy * ey) / dd, 0.0), 1.0)
        ux, uy = wx - f * ex, wy - f * ey
        if ux * ux + uy * uy <= need * need:
            return False
    for k in range(circles.shape[0]):
        if math.hypot(circles[k, 0] - x, circles[k, 1] - y) - circles[k, 2] <= need:
            return False
    return True
