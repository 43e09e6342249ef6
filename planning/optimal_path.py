"""The known-environment optimal path to see a target (the comparison of Fig. 9).

Given the *true* map as an occupancy grid (the caller rasterises it; planning never imports
the world), the shortest collision-free path from ``start`` to any point from which
``target`` is visible:

1. the target's visibility region by grid ray marching (:mod:`planning.grid_visibility`;
   visibility is symmetric, so these are the cells that see the target);
2. Dijkstra on the 16-connected grid of cells at least ``clearance_m`` from every occupied
   cell, to the nearest such visible cell;
3. line-of-sight shortcutting, which only shortens the path.

Error bound: the 16-connected chain is at most ``GRID_LENGTH_FACTOR[16] = 1.0275`` times the
length of the optimal path through the same cell corridor, plus one cell diagonal for
snapping each end to a cell centre; rasterisation moves obstacle boundaries by up to half a
cell diagonal. So ``length <= 1.0275 L* + 2 sqrt(2) res`` for a map resolved to ``res``
(before shortcutting, which only reduces it). Reference [4] of the paper solves the same
problem by a variational level-set method; this is the graph-search equivalent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from planning.explored_map import check_bounds
from planning.grid_path import GRID_LENGTH_FACTOR, distances_from, polyline_length, shortcut, walk_back
from planning.grid_visibility import check_occupancy, segment_clear, visible_mask


@dataclass(frozen=True)
class SightPath:
    """Result of :func:`optimal_sight_path`.

    Attributes
    ----------
    path : (k, 2) float64, metres
        From ``start`` to the first point that sees the target.
    length_m : float
    error_bound_m : float
        ``(GRID_LENGTH_FACTOR - 1) length + 2 sqrt(2) res``: how much longer than optimal
        the path may be (see the module docstring).
    """

    path: np.ndarray
    length_m: float
    error_bound_m: float


def optimal_sight_path(
    occupancy: np.ndarray,
    bounds: tuple[float, float, float, float],
    resolution_m: float,
    start: np.ndarray,
    target: np.ndarray,
    *,
    clearance_m: float = 0.0,
    n_rays: int = 1440,
    connectivity: int = 16,
) -> SightPath:
    """Shortest path from ``start`` to the visibility region of ``target`` on a known map.

    Parameters
    ----------
    occupancy : (ny, nx) bool
        True where an obstacle is; cell ``(i, j)`` spans
        ``[xmin + j res, xmin + (j+1) res) x [ymin + i res, ymin + (i+1) res)``.
    bounds : (xmin, ymin, xmax, ymax), metres
    resolution_m : float
    start, target : (2,) float64, metres
    clearance_m : float
        Least distance of the path to obstacles (0 for a point observer).

    Raises
    ------
    ValueError
        When the start lies in an obstacle or no path exists.
    """
    occ = check_occupancy(occupancy)
    bounds = check_bounds(bounds, "optimal_sight_path bounds")
    start = np.asarray(start, dtype=float)
    target = np.asarray(target, dtype=float)
    sees = visible_mask(occ, bounds, resolution_m, target, n_rays)
    free = ~occ
    if clearance_m > 0:
        free &= ndimage.distance_transform_edt(~occ) * resolution_m >= clearance_m + 0.5 * resolution_m
    xmin, ymin = bounds[0], bounds[1]
    cell = (int((start[1] - ymin) // resolution_m), int((start[0] - xmin) // resolution_m))
    if not (0 <= cell[0] < occ.shape[0] and 0 <= cell[1] < occ.shape[1]) or occ[cell]:
        raise ValueError(f"start {start.tolist()} lies outside the grid or in an obstacle")
    if segment_clear(occ, bounds, resolution_m, start, target):
        return SightPath(start[None, :].copy(), 0.0, 0.0)
    dist, pred = distances_from(free, cell, resolution_m, connectivity)
    goal_d = np.where(sees & free, dist, np.inf)
    if not np.isfinite(goal_d).any():
        raise ValueError(f"no collision-free path from {start.tolist()} sees the target {target.tolist()}")
    goal = np.unravel_index(int(np.argmin(goal_d)), goal_d.shape)
    cells = walk_back(pred, goal)
    pts = np.column_stack((xmin + (cells[:, 1] + 0.5) * resolution_m, ymin + (cells[:, 0] + 0.5) * resolution_m))
    pts[0] = start

    def clear(a: np.ndarray, b: np.ndarray) -> bool:
        if not segment_clear(occ, bounds, resolution_m, a, b):
            return False
        if clearance_m <= 0:
            return True
        n = max(2, int(math.ceil(float(np.hypot(*(b - a))) / (0.25 * resolution_m))) + 1)
        s = a + np.linspace(0, 1, n)[:, None] * (b - a)
        col = np.clip(((s[:, 0] - xmin) // resolution_m).astype(int), 0, occ.shape[1] - 1)
        row = np.clip(((s[:, 1] - ymin) // resolution_m).astype(int), 0, occ.shape[0] - 1)
        return bool(free[row, col].all())

    path = shortcut(pts, clear)
    length = polyline_length(path)
    bound = (GRID_LENGTH_FACTOR[connectivity] - 1.0) * length + 2.0 * math.sqrt(2.0) * resolution_m
    return SightPath(path, length, bound)
