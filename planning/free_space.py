"""Moves that stay in known free space, and paths through it.

A straight move ``a -> b`` is *safe* on an explored map when every sample along it (spaced
at most a quarter cell) lies in the arena, is seen (joint ``Xi >= 0``), and keeps a
clearance to every reconstructed boundary point of at least ``min(lambda, c(a))``, where
``c(a)`` is the clearance at the start (a robot that starts, or arrives, closer than
``lambda`` may still move away). The end point itself must keep the full ``lambda``. So no
move crosses a boundary the map has seen, and no vantage point is closer than ``lambda``
to one. Samples are tested against ``need + s^2 / (8 need)`` for sample spacing ``s``:
between two samples at least that far from a boundary point, the segment stays at least
``need`` from it (the sag of a chord), so the guarantee holds along the whole segment, not
only at the samples.
"""

from __future__ import annotations

import math

import numpy as np

from planning.explored_map import ExploredMap
from planning.grid_path import distances_from, shortcut, walk_back

_EPS = 1e-9


def _with_sag(need: float, spacing: float) -> float:
    """The sample clearance that keeps a chord between samples ``need`` away (minus eps)."""
    if need <= 0:
        return -_EPS
    return need + spacing * spacing / (8.0 * need) - _EPS


def segment_samples(a: np.ndarray, b: np.ndarray, spacing_m: float) -> np.ndarray:
    """``(k, 2)`` points from ``a`` to ``b`` inclusive, at most ``spacing_m`` apart."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(2, int(math.ceil(float(np.hypot(*(b - a))) / spacing_m)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a + t * (b - a)


def point_is_safe(emap: ExploredMap, p: np.ndarray, lam: float) -> bool:
    """The point is in the arena, seen, and at least ``lam`` from every seen boundary."""
    p = np.atleast_2d(np.asarray(p, dtype=float))
    return bool(
        emap.in_bounds(p).all()
        and emap.is_seen(p).all()
        and (emap.clearance(p) >= lam - _EPS).all()
    )


def segment_is_safe(emap: ExploredMap, a: np.ndarray, b: np.ndarray, lam: float,
                    end_clearance_m: float | None = None) -> bool:
    """See the module docstring; ``b`` must also be a safe end point.

    ``end_clearance_m`` (default ``lam``) is the clearance asked of ``b`` itself, for a goal
    known to lie closer than ``lam`` to a boundary (a vantage point taken before that
    boundary was seen); samples within ``lam - end_clearance_m`` of ``b`` may then come as
    close as ``end_clearance_m`` plus their distance to ``b``.
    """
    spacing = 0.25 * emap.resolution_m
    s = segment_samples(a, b, spacing)
    c = emap.clearance(s)
    end = lam if end_clearance_m is None else min(lam, float(end_clearance_m))
    need = _with_sag(min(lam, float(c[0])), spacing)
    if end < lam:
        need = np.minimum(need, end + np.hypot(*(s - s[-1]).T) - _EPS)[1:]
    if np.any(c[1:] < need) or c[-1] < end - _EPS:
        return False
    if not emap.in_bounds(s).all():
        return False
    return bool(emap.is_seen(s[1:]).all())


def longest_safe_move(
    emap: ExploredMap, start: np.ndarray, unit: np.ndarray, length: float, lam: float
) -> float:
    """The longest ``r <= length`` such that ``start -> start + r unit`` is safe, metres.

    Samples the ray every quarter cell; returns 0 when not even the first sample is safe.
    """
    start = np.asarray(start, dtype=float)
    if not (length > 0):
        return 0.0
    spacing = 0.25 * emap.resolution_m
    n = max(2, int(math.ceil(length / spacing)) + 1)
    r = np.linspace(0.0, length, n)
    s = start + r[:, None] * np.asarray(unit, dtype=float)
    c = emap.clearance(s)
    need = _with_sag(min(lam, float(c[0])), spacing)
    ok = (c >= need) & emap.in_bounds(s)
    ok[1:] &= emap.is_seen(s[1:])
    ok[0] = True
    bad = np.flatnonzero(~ok)
    last = (bad[0] - 1) if bad.size else n - 1
    # the end point needs the full buffer
    good_end = np.flatnonzero(c[: last + 1] >= lam - _EPS)
    good_end = good_end[good_end > 0]
    if good_end.size == 0:
        return 0.0
    return float(r[good_end[-1]])


def path_clearance(lam: float, resolution_m: float) -> float:
    """The clearance of the cells grid paths run through, metres: ``sqrt(lam^2 + res^2 /
    2)``, so that the straight leg between two neighbouring cell centres (diagonal ones
    included) keeps ``lam`` all along."""
    return math.sqrt(lam * lam + 0.5 * resolution_m ** 2)


def free_path(
    emap: ExploredMap, start: np.ndarray, goal: np.ndarray, lam: float, connectivity: int = 8,
    end_clearance_m: float | None = None,
) -> np.ndarray | None:
    """``(k, 2)`` waypoints from ``start`` (excluded) to ``goal`` through known free space.

    Dijkstra over the cells that are free and at least :func:`path_clearance` from every
    reconstructed boundary point; where those leave no way (a passage between ``2 lam``
    and ``2 path_clearance`` wide, which the robot may have come in by), over the cells
    ``lam`` from them, keeping the path only when every leg passes :func:`segment_is_safe`
    (the reachability of :mod:`planning.work_left` is judged on those cells); then line-of-sight
    shortcutting with :func:`segment_is_safe`. ``None`` when the goal cannot be reached.
    ``end_clearance_m``: as in :func:`segment_is_safe`, for the goal.
    """
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    end = lam if end_clearance_m is None else min(lam, float(end_clearance_m))
    if segment_is_safe(emap, start, goal, lam, end):
        return goal[None, :].copy()

    def clear(a: np.ndarray, b: np.ndarray) -> bool:
        return segment_is_safe(emap, a, b, lam, end if np.array_equal(b, goal) else None)

    s_cell = tuple(emap.cell_of(start)[0])
    g_cell = tuple(emap.cell_of(goal)[0])
    for tight in (False, True):
        mask = emap.traversable_mask(lam if tight else path_clearance(lam, emap.resolution_m))
        mask[g_cell] = mask[g_cell] or point_is_safe(emap, goal, end)
        dist, pred = distances_from(mask, s_cell, emap.resolution_m, connectivity)
        if not math.isfinite(dist[g_cell]):
            continue
        pts = emap.centre_of(walk_back(pred, g_cell))
        pts[0] = start
        pts[-1] = goal
        pulled = shortcut(pts, clear)
        if not tight or all(clear(a, b) for a, b in zip(pulled[:-1], pulled[1:])):
            return pulled[1:]
    return None
