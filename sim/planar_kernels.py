"""Compiled loop of a planar scan: every lidar's fan against the world and the robots.

One call casts the beam segments of every due lidar (the layout of
:class:`sim.beams.BeamPlan`) with :func:`worlds.ray_kernels.fan_cast`: first against the
world's obstacle edges and circles, then against the chassis rectangles of the robots that
block that lidar's scan plane (its own body excepted), and writes the fraction of each
segment travelled to its first hit, as pybullet's ray test does. A robot's rectangle stops
only beams that enter it: a beam starting inside another robot's chassis (a point
observer there: points meet no robot) passes out of it unseen, as pybullet's ray test
passes out of a convex body it starts in. The plain-Python twin is
``planar_fractions.py_func``.
"""

from __future__ import annotations

import math

import numba

from worlds.ray_kernels import fan_cast


@numba.njit(cache=True)
def robot_edges(robots, half, p, q, d, chained):  # pragma: no cover - compiled
    """Fill the four edges of each robot's footprint rectangle.

    The corners are those of :func:`sim.meshes.box_footprint`: body ``(+l, +w)``,
    ``(-l, +w)``, ``(-l, -w)``, ``(+l, -w)`` turned by the yaw (counter-clockwise), edge
    ``4 b + i`` from corner ``i`` to corner ``i + 1`` of robot ``b``.

    Parameters
    ----------
    robots : (R, 3) float64
        ``(x, y, yaw)`` of each robot, metres and radians.
    half : (R, 2) float64, metres
        Half length and half width of each footprint.
    p, q, d : (4 R, 2) float64, out
        Edge start points, end points and ``q - p``, metres.
    chained : (4 R,) bool, out
        Whether each edge starts where the one before ends.
    """
    for b in range(robots.shape[0]):
        cx, cy, yaw = robots[b, 0], robots[b, 1], robots[b, 2]
        c, s = math.cos(yaw), math.sin(yaw)
        hl, hw = half[b, 0], half[b, 1]
        for i in range(4):
            e = 4 * b + i
            x = hl if i == 0 or i == 3 else -hl
            y = hw if i < 2 else -hw
            p[e, 0] = cx + c * x - s * y
            p[e, 1] = cy + s * x + c * y
            chained[e] = i > 0
        for i in range(4):
            e = 4 * b + i
            n = 4 * b + (i + 1) % 4
            q[e, 0] = p[n, 0]
            q[e, 1] = p[n, 1]
            d[e, 0] = q[e, 0] - p[e, 0]
            d[e, 1] = q[e, 1] - p[e, 1]


@numba.njit(cache=True)
def planar_fractions(offsets, poses, angles, reach, far, height, owner, starts, dirs, d0, d1,
                     wp, wq, wd, wchained, won, circles, robots, zspan, rp, rq, rd, rchained,
                     ron, order, tmax, best, out):  # pragma: no cover - compiled
    """Hit fractions of the beam segments of ``k`` lidars.

    Parameters
    ----------
    offsets : (k + 1,) int64
        Beams ``offsets[j]:offsets[j + 1]`` are lidar ``j``'s.
    poses : (k, 3) float64
        Sensor ``(x, y, yaw)`` per lidar: the apex of its fan.
    angles : (N,) float64, rad
        Nominal sensor-frame angle of each beam, ascending within each lidar, in
        ``[-pi, pi)``.
    reach, far, height : (k,) float64
        Per lidar: the largest angular jitter (rad), the farthest a hit can be from the
        sensor (metres) and the scan plane's height (metres).
    owner : (k,) int64
        Index (into ``robots``) of each lidar's own body; -1 for a body that is not there
        (a point).
    starts : (N, >= 2) float64, metres
        Segment start points.
    dirs : (N, 2) float64
        Unit direction of each beam.
    d0, d1 : (N,) float64, metres
        Distance of each segment's start and end from its sensor.
    wp, wq, wd, wchained, won, circles
        The world's obstacle edges and circles (:class:`worlds.RayCaster` layout).
    robots : (R, 3) float64
        Pose of each robot that may block beams; its rectangle is edges ``4 b .. 4 b + 3``
        of ``rp, rq, rd, rchained`` (:func:`robot_edges`).
    zspan : (R, 2) float64, metres
        Lowest and highest height of each robot's chassis: it blocks a scan plane between.
    ron : (4 R,) bool
        Scratch: which robot edges the current lidar sees.
    order, tmax, best : (N,) int64, float64, float64
        Scratch.
    out : (N,) float64, out
        Fraction of each segment travelled to its first hit; exactly 1.0 where it hit
        nothing.
    """
    n_robots = robots.shape[0]
    no_circles = circles[:0]
    for j in range(offsets.shape[0] - 1):
        lo, hi = offsets[j], offsets[j + 1]
        ax, ay, yaw = poses[j, 0], poses[j, 1], poses[j, 2]
        for i in range(lo, hi):
            order[i] = i
            best[i] = math.inf
            tmax[i] = d1[i] - d0[i]
        key, fan = angles[lo:hi], order[lo:hi]
        fan_cast(ax, ay, yaw, key, fan, reach[j], far[j], starts, dirs, tmax, wp, wq, wd,
                 wchained, won, False, circles, best)
        seen = False
        for b in range(n_robots):
            on = b != owner[j] and zspan[b, 0] <= height[j] <= zspan[b, 1]
            seen = seen or on
            for e in range(4 * b, 4 * b + 4):
                ron[e] = on
        if seen:
            fan_cast(ax, ay, yaw, key, fan, reach[j], far[j], starts, dirs, tmax, rp, rq, rd,
                     rchained, ron, True, no_circles, best)
        for i in range(lo, hi):
            out[i] = best[i] / tmax[i] if best[i] < tmax[i] else 1.0
