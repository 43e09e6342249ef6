"""Shortest paths on an occupancy grid: Dijkstra over 8- or 16-connected cells.

The graph joins each traversable cell to its neighbours at the offsets below, weighted by
the Euclidean length of the offset. A 16-connected ("knight") move is allowed only when the
two cells it passes beside are traversable too, so no move cuts a blocked corner.

Error bound (documented for the known-environment optimal path): a grid path is a chain of
moves whose directions are restricted to the 8 (resp. 16) offsets. Between two neighbouring
allowed directions the widest angular gap is 45 deg (resp. ``atan(1/2) = 26.57 deg``), so the
length of the best grid chain over an obstacle-free straight segment exceeds the segment by at
most a factor ``1 / cos(gap / 2)``: 8.24 % for 8-connected, 2.75 % for 16-connected, plus at
most one cell diagonal at each end for snapping the endpoints to cell centres. Shortcutting
the chain by line of sight (:func:`shortcut`) only ever shortens it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

_OFFSETS_8 = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]
_OFFSETS_16 = _OFFSETS_8 + [
    (-2, -1), (-2, 1), (-1, -2), (-1, 2), (1, -2), (1, 2), (2, -1), (2, 1),
]

#: worst-case ratio of grid-chain length to straight length, by connectivity
GRID_LENGTH_FACTOR = {8: 1.0 / math.cos(math.pi / 8), 16: 1.0 / math.cos(math.atan(0.5) / 2)}


def _shift(mask: np.ndarray, di: int, dj: int) -> np.ndarray:
    """``out[i, j] = mask[i + di, j + dj]`` (False outside)."""
    ny, nx = mask.shape
    out = np.zeros_like(mask)
    i0, i1 = max(0, -di), min(ny, ny - di)
    j0, j1 = max(0, -dj), min(nx, nx - dj)
    if i1 > i0 and j1 > j0:
        out[i0:i1, j0:j1] = mask[i0 + di : i1 + di, j0 + dj : j1 + dj]
    return out


def grid_graph(mask: np.ndarray, resolution_m: float, connectivity: int = 8) -> csr_matrix:
    """Sparse graph over the cells of ``mask`` (``(ny, nx)`` bool, True = traversable)."""
    if connectivity not in (8, 16):
        raise ValueError(f"connectivity must be 8 or 16, got {connectivity!r}")
    mask = np.asarray(mask, dtype=bool)
    ny, nx = mask.shape
    index = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for di, dj in _OFFSETS_8 if connectivity == 8 else _OFFSETS_16:
        ok = mask & _shift(mask, di, dj)
        if abs(di) + abs(dj) == 3:  # knight move: both cells it passes beside
            si, sj = int(np.sign(di)), int(np.sign(dj))
            if abs(di) == 2:
                ok &= _shift(mask, si, 0) & _shift(mask, si, sj)
            else:
                ok &= _shift(mask, 0, sj) & _shift(mask, si, sj)
        elif abs(di) + abs(dj) == 2:  # diagonal: no corner cutting
            ok &= _shift(mask, di, 0) & _shift(mask, 0, dj)
        src = index[ok]
        rows.append(src)
        cols.append(src + di * nx + dj)
        weights.append(np.full(src.size, resolution_m * math.hypot(di, dj)))
    r = np.concatenate(rows) if rows else np.zeros(0, int)
    c = np.concatenate(cols) if cols else np.zeros(0, int)
    w = np.concatenate(weights) if weights else np.zeros(0)
    return csr_matrix((w, (r, c)), shape=(ny * nx, ny * nx))


def distances_from(
    mask: np.ndarray, start: tuple[int, int], resolution_m: float, connectivity: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """Dijkstra from one cell.

    Returns
    -------
    dist : (ny, nx) float64, metres; inf where unreachable
    pred : (ny, nx) int; predecessor flat index, -9999 at the start / unreachable
    """
    mask = np.asarray(mask, dtype=bool).copy()
    ny, nx = mask.shape
    si, sj = int(start[0]), int(start[1])
    if not (0 <= si < ny and 0 <= sj < nx):
        raise ValueError(f"start cell {start} lies outside the grid of shape {mask.shape}")
    mask[si, sj] = True
    graph = grid_graph(mask, resolution_m, connectivity)
    dist, pred = dijkstra(graph, indices=si * nx + sj, return_predecessors=True)
    return dist.reshape(ny, nx), pred.reshape(ny, nx)


def walk_back(pred: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """``(k, 2)`` int cells from the start to ``goal`` following ``pred``."""
    ny, nx = pred.shape
    flat = pred.reshape(-1)
    node = int(goal[0]) * nx + int(goal[1])
    chain = [node]
    while flat[node] >= 0:
        node = int(flat[node])
        chain.append(node)
    chain.reverse()
    arr = np.array(chain)
    return np.column_stack((arr // nx, arr % nx))


def shortcut(points: np.ndarray, clear: Callable[[np.ndarray, np.ndarray], bool]) -> np.ndarray:
    """Greedy line-of-sight shortcutting ("string pulling") of a polyline.

    From each kept point, jump to the farthest later point that ``clear(a, b)`` accepts.
    The first and last points are kept; the result is never longer than the input.
    """
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] <= 2:
        return pts.copy()
    out = [pts[0]]
    i = 0
    while i < pts.shape[0] - 1:
        j = pts.shape[0] - 1
        while j > i + 1 and not clear(pts[i], pts[j]):
            j -= 1
        out.append(pts[j])
        i = j
    return np.array(out)


def polyline_length(points: np.ndarray) -> float:
    """Total length of a ``(k, 2)`` polyline, metres."""
    pts = np.asarray(points, dtype=float)
    if pts.shape[0] < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
