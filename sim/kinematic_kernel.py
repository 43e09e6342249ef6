"""Compiled step of kinematic motion: every moving body of a fleet, one tick, in one call.

:class:`sim.kinematic.KinematicFleet` keeps the fleet's state in arrays (one row a body)
and calls :func:`advance` once per tick. A body turns in place towards its leg's heading
at its turn-rate limit, then drives straight at its speed, and stops:

- at its target (``ARRIVED``, set exactly on it);
- short of the static obstacles and walls, where the leg's static allowance (worked out
  when the leg began, by :mod:`sim.kinematic_clearance`) runs out (``BLOCKED``);
- when a step would bring its front bumper within the stop distance of another robot's
  footprint in the lane ahead (``BLOCKED``, stopped exactly at the stop distance), or turn
  its footprint within the clearance of another robot's (``BLOCKED``, at the last free
  heading).

Bodies are moved in index order, each checked against the others' latest poses (those
moved this tick included), so two robots can never step into each other in one tick. Which
others a body is checked against is found by a sweep along x: the bodies are sorted by x
once a call, and each looks only at those whose x lies within its reach (widened by twice
the largest step any body can take in the call, as they move while the call goes on), so
a tick's work grows with the fleet's size, not with its square.

Status codes (:data:`STATUS_NAMES`) follow :class:`sim.controller.ControllerStatus`. The
plain-Python twins are ``advance.py_func`` and the helpers' ``.py_func``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

IDLE, TURNING, DRIVING, ARRIVED, STUCK, BLOCKED = range(6)
#: Name of each status code, as :class:`sim.controller.ControllerStatus` values.
STATUS_NAMES = ("idle", "turning", "driving", "arrived", "stuck", "blocked")

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _wrap(a):  # pragma: no cover - compiled
    w = (a + _PI) % _TWO_PI - _PI
    return w - _TWO_PI if w >= _PI else w


@numba.njit(cache=True)
def corners(x, y, yaw, hl, hw, out):  # pragma: no cover - compiled
    """The four corners ``(4, 2)`` of a footprint, in the order of
    :func:`sim.meshes.box_footprint`: body ``(+l, +w)``, ``(-l, +w)``, ``(-l, -w)``,
    ``(+l, -w)``."""
    c, s = math.cos(yaw), math.sin(yaw)
    for k in range(4):
        bx = hl if k == 0 or k == 3 else -hl
        by = hw if k < 2 else -hw
        out[k, 0] = x + c * bx - s * by
        out[k, 1] = y + s * bx + c * by


@numba.njit(cache=True)
def _segment_point(ax, ay, bx, by, px, py):  # pragma: no cover - compiled
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    f = 0.0 if dd == 0.0 else min(max(((px - ax) * dx + (py - ay) * dy) / dd, 0.0), 1.0)
    ex, ey = ax + f * dx - px, ay + f * dy - py
    return math.sqrt(ex * ex + ey * ey)


@numba.njit(cache=True)
def _inside(c, px, py):  # pragma: no cover - compiled
    """Whether ``(px, py)`` lies in the convex quadrilateral ``c`` (either winding)."""
    sign = 0.0
    for k in range(4):
        n = (k + 1) % 4
        cross = (c[n, 0] - c[k, 0]) * (py - c[k, 1]) - (c[n, 1] - c[k, 1]) * (px - c[k, 0])
        if cross != 0.0:
            if sign == 0.0:
                sign = cross
            elif (cross > 0.0) != (sign > 0.0):
                return False
    return True


@numba.njit(cache=True)
def rect_distance(a, b):  # pragma: no cover - compiled
    """Distance (m) between two convex quadrilaterals ``(4, 2)``; 0 when they overlap."""
    for k in range(4):
        if _inside(b, a[k, 0], a[k, 1]) or _inside(a, b[k, 0], b[k, 1]):
            return 0.0
    best = math.inf
    for k in range(4):
        n = (k + 1) % 4
        for m in range(4):
            best = min(best, _segment_point(a[k, 0], a[k, 1], a[n, 0], a[n, 1], b[m, 0], b[m, 1]),
                       _segment_point(b[k, 0], b[k, 1], b[n, 0], b[n, 1], a[m, 0], a[m, 1]))
    # two rectangles can cross without a corner inside the other (a plus sign): then edges cross
    for k in range(4):
        n = (k + 1) % 4
        for m in range(4):
            q = (m + 1) % 4
            d1 = (b[q, 0] - b[m, 0]) * (a[k, 1] - b[m, 1]) - (b[q, 1] - b[m, 1]) * (a[k, 0] - b[m, 0])
            d2 = (b[q, 0] - b[m, 0]) * (a[n, 1] - b[m, 1]) - (b[q, 1] - b[m, 1]) * (a[n, 0] - b[m, 0])
            d3 = (a[n, 0] - a[k, 0]) * (b[m, 1] - a[k, 1]) - (a[n, 1] - a[k, 1]) * (b[m, 0] - a[k, 0])
            d4 = (a[n, 0] - a[k, 0]) * (b[q, 1] - a[k, 1]) - (a[n, 1] - a[k, 1]) * (b[q, 0] - a[k, 0])
            if (d1 > 0.0) != (d2 > 0.0) and (d3 > 0.0) != (d4 > 0.0):
                return 0.0
    return best


@numba.njit(cache=True)
def lane_gap(x, y, yaw, hl, lane, reach, c):  # pragma: no cover - compiled
    """Distance (m) from a body's front bumper to quadrilateral ``c`` in the lane ahead.

    The lane is the band ``|lateral| <= lane`` from the bumper (``forward = hl``) to
    ``forward = hl + reach`` in the body frame of ``(x, y, yaw)``; the result is the least
    ``forward - hl`` over the part of ``c`` in it (0 when ``c`` reaches behind the
    bumper inside the band), ``inf`` when ``c`` misses the lane.
    """
    cs, sn = math.cos(yaw), math.sin(yaw)
    # body-frame polygon, clipped by the four half-planes of the lane (Sutherland-Hodgman)
    px = np.empty(16)
    py = np.empty(16)
    qx = np.empty(16)
    qy = np.empty(16)
    m = 4
    for k in range(4):
        dx, dy = c[k, 0] - x, c[k, 1] - y
        px[k] = dx * cs + dy * sn
        py[k] = -dx * sn + dy * cs
    for plane in range(4):
        out = 0
        for k in range(m):
            n = (k + 1) % m
            if plane == 0:
                fa, fb = lane - py[k], lane - py[n]
            elif plane == 1:
                fa, fb = py[k] + lane, py[n] + lane
            elif plane == 2:
                fa, fb = px[k] - hl, px[n] - hl
            else:
                fa, fb = hl + reach - px[k], hl + reach - px[n]
            if fa >= 0.0:
                qx[out], qy[out] = px[k], py[k]
                out += 1
            if (fa >= 0.0) != (fb >= 0.0):
                t = fa / (fa - fb)
                qx[out] = px[k] + t * (px[n] - px[k])
                qy[out] = py[k] + t * (py[n] - py[k])
                out += 1
        m = out
        if m == 0:
            return math.inf
        for k in range(m):
            px[k], py[k] = qx[k], qy[k]
    best = math.inf
    for k in range(m):
        best = min(best, px[k] - hl)
    return max(best, 0.0)


@numba.njit(cache=True)
def advance(dt, stop_m, clearance_m, pose, half, radius, collides, phase, status, goal_yaw,
            turn_stop, leg, allowed, travelled, target, speed, omega_max, lane, v_now, w_now,
            odometer, moved, blocker, scratch_a, scratch_b, order, xs):  # pragma: no cover - compiled
    """Move every body in motion by one tick of ``dt`` seconds; return how many still move.

    Parameters
    ----------
    dt : float, s
    stop_m : float, m
        Driving stops with the front bumper this far from another robot in the lane.
    clearance_m : float, m
        A turn stops before its footprint comes this close to another robot's.
    pose : (N, 3) float64, in/out
        ``(x, y, yaw)``, metres and radians.
    half : (N, 2) float64, m
        Half length and half width of each footprint (0 for a point body).
    radius : (N,) float64, m
        Circumscribed radius of each footprint.
    collides : (N,) bool
        Bodies that robots keep clear of (tanks; not points).
    phase, status : (N,) int64, in/out
        ``IDLE``, ``TURNING`` or ``DRIVING``; and the status code reported.
    goal_yaw : (N,) float64, rad
        The leg's heading.
    turn_stop : (N,) float64, rad
        Largest rotation (magnitude) the static obstacles allow for the turn.
    leg, allowed, travelled : (N,) float64, m
        Length of the drive to the target, the part of it the static obstacles allow, and
        how far the body has driven on it.
    target : (N, 2) float64, m
    speed, omega_max : (N,) float64
        Driving speed (m/s) and turn-rate limit (rad/s).
    lane : (N,) float64, m
        Half width of the lane checked ahead while driving.
    v_now, w_now : (N,) float64, out
        Forward speed (m/s) and yaw rate (rad/s) of this tick's motion.
    odometer : (N,) float64, m, in/out
        Distance driven so far.
    moved : (N,) bool, in/out
        Set for each body that moved.
    blocker : (N,) int64, out
        Robot that stopped a body (``-1``: static obstacles or walls).
    scratch_a, scratch_b : (4, 2) float64
    order, xs : (N,) int64, float64
        Scratch of the sweep.
    """
    n = pose.shape[0]
    busy = 0
    # the sweep: bodies that robots keep clear of, sorted by x at the start of the call
    rmax, slack, m = 0.0, 0.0, 0
    for i in range(n):
        if collides[i]:
            order[m] = i
            m += 1
            rmax = max(rmax, radius[i])
            if phase[i] != IDLE:
                slack = max(slack, speed[i] * dt, radius[i] * min(omega_max[i] * dt, _PI))
    xs_sorted = xs[:m]
    for k in range(m):
        xs_sorted[k] = pose[order[k], 0]
    rank = np.argsort(xs_sorted)
    keyed = order[:m][rank].copy()
    for k in range(m):
        order[k] = keyed[k]
        xs_sorted[k] = pose[keyed[k], 0]
    slack *= 2.0
    for i in range(n):
        ph = phase[i]
        if ph == IDLE:
            continue
        x, y, yaw = pose[i, 0], pose[i, 1], pose[i, 2]
        if ph == TURNING:
            err = _wrap(goal_yaw[i] - yaw)
            step = omega_max[i] * dt
            done = abs(err) <= step
            new = goal_yaw[i] if done else _wrap(yaw + math.copysign(step, err))
            # the static limit: the rotation the leg's start allowed
            turned = abs(_wrap(new - yaw))
            limited = turn_stop[i] <= turned
            if limited:
                new = _wrap(yaw + math.copysign(turn_stop[i], err))
            hit = -1
            if collides[i]:
                corners(x, y, new, half[i, 0], half[i, 1], scratch_a)
                w = radius[i] + rmax + clearance_m + slack
                for k in range(np.searchsorted(xs_sorted, x - w), np.searchsorted(xs_sorted, x + w, side="right")):
                    j = order[k]
                    if j == i:
                        continue
                    dx, dy = pose[j, 0] - x, pose[j, 1] - y
                    if math.sqrt(dx * dx + dy * dy) > radius[i] + radius[j] + clearance_m:
                        continue
                    corners(pose[j, 0], pose[j, 1], pose[j, 2], half[j, 0], half[j, 1], scratch_b)
                    if rect_distance(scratch_a, scratch_b) <= clearance_m:
                        hit = j
                        break
            if hit >= 0:
                phase[i], status[i], blocker[i] = IDLE, BLOCKED, hit
                v_now[i], w_now[i] = 0.0, 0.0
                continue
            turned = abs(_wrap(new - yaw))
            turn_stop[i] -= turned
            pose[i, 2] = new
            moved[i] = True
            v_now[i], w_now[i] = 0.0, math.copysign(turned / dt, err)
            if limited and not done:
                phase[i], status[i], blocker[i] = IDLE, BLOCKED, -1
                w_now[i] = 0.0
            elif done:
                if leg[i] > 0.0:
                    phase[i], status[i] = DRIVING, DRIVING
                    busy += 1
                else:
                    phase[i], status[i] = IDLE, ARRIVED
                    w_now[i] = 0.0
            else:
                busy += 1
            continue
        # driving
        step = speed[i] * dt
        left = leg[i] - travelled[i]
        room = allowed[i] - travelled[i]
        arrive = left <= step and room >= left
        go = min(step, left, room)
        hit = -1
        if collides[i] and go > 0.0:
            cs, sn = math.cos(yaw), math.sin(yaw)
            # Only what lies within stop + step of the bumper can shorten this step, and, as
            # for the controller, nothing beyond the target (plus the side margin) counts.
            reach = min(stop_m + go, left + lane[i] - half[i, 1])
            w = math.sqrt((half[i, 0] + reach) ** 2 + lane[i] ** 2) + rmax + slack
            for k in range(np.searchsorted(xs_sorted, x - w), np.searchsorted(xs_sorted, x + w, side="right")):
                j = order[k]
                if j == i:
                    continue
                dx, dy = pose[j, 0] - x, pose[j, 1] - y
                far = math.sqrt((half[i, 0] + reach) ** 2 + lane[i] ** 2) + radius[j]
                if dx * dx + dy * dy > far * far:  # the lane lies within that of the centre
                    continue
                if dx * cs + dy * sn + radius[j] < half[i, 0]:
                    continue  # wholly behind the bumper
                corners(pose[j, 0], pose[j, 1], pose[j, 2], half[j, 0], half[j, 1], scratch_b)
                gap = lane_gap(x, y, yaw, half[i, 0], lane[i], reach, scratch_b)
                if gap - stop_m < go:
                    go = max(0.0, gap - stop_m)
                    hit = j
                    arrive = False
        if arrive:
            pose[i, 0], pose[i, 1] = target[i, 0], target[i, 1]
            travelled[i] = leg[i]
        elif go > 0.0:
            pose[i, 0] = x + go * math.cos(yaw)
            pose[i, 1] = y + go * math.sin(yaw)
            travelled[i] += go
        odometer[i] += go if not arrive else left
        if go > 0.0 or arrive:
            moved[i] = True
        w_now[i] = 0.0
        if arrive:
            phase[i], status[i] = IDLE, ARRIVED
            v_now[i] = 0.0
        elif hit >= 0 or go < step:
            phase[i], status[i], blocker[i] = IDLE, BLOCKED, hit
            v_now[i] = 0.0
        else:
            v_now[i] = go / dt
            busy += 1
    return busy
