"""Compiled kernels of :mod:`planning.boundary_store`: the buckets that answer point
clearances, and the incremental update of the cell-centre clearance grid.

The plain-Python twins are each kernel's ``py_func`` (tested against it).
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def link_points(head, nxt, cells, rows):  # pragma: no cover - compiled
    """Put row ``rows[i]`` at the front of bucket ``cells[i]``'s list: ``head (b,)`` holds
    each bucket's first row (-1: empty), ``nxt (n,)`` each row's next in its bucket."""
    for i in range(rows.shape[0]):
        r = rows[i]
        c = cells[i]
        nxt[r] = head[c]
        head[c] = r


@numba.njit(cache=True)
def nearest_kernel(points, pts, alive, head, nxt, outside, xmin, ymin, cell, nx, ny, out):  # pragma: no cover - compiled
    """``out[i]``: the distance (m) from ``points[i]`` to the nearest live row of ``pts``
    (``alive``), ``inf`` for none.

    The rows are linked into square buckets of side ``cell`` m from ``(xmin, ymin)``,
    ``nx x ny`` of them (:func:`link_points`; ``head`` flat ``iy * nx + ix``); rows lying
    off the buckets are listed in ``outside`` and tested by every query. Rings of buckets
    (Chebyshev distance ``r`` from the query's bucket, a query off the grid clamped onto
    it) are searched outwards: a row first met in ring ``r + 1`` or later is at least
    ``r * cell`` from a query on the grid, and ``sqrt(o^2 + (r cell)^2)`` from one at
    distance ``o`` off it (the grid is convex), so the search stops once the best found is
    no farther. The distance is ``sqrt(dx^2 + dy^2)`` of the nearest row, the arithmetic
    of scipy's k-d tree, so the two give the same numbers.
    """
    for i in range(points.shape[0]):
        px, py = points[i, 0], points[i, 1]
        fx, fy = (px - xmin) / cell, (py - ymin) / cell
        cx = min(max(int(math.floor(fx)), 0), nx - 1)
        cy = min(max(int(math.floor(fy)), 0), ny - 1)
        ox = max(0.0, -fx, fx - nx) * cell
        oy = max(0.0, -fy, fy - ny) * cell
        off2 = ox * ox + oy * oy
        best = math.inf  # squared
        for k in range(outside.shape[0]):
            j = outside[k]
            if alive[j]:
                dx, dy = px - pts[j, 0], py - pts[j, 1]
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
        r = 0
        while True:
            for iy in range(max(cy - r, 0), min(cy + r, ny - 1) + 1):
                step = 1 if (iy == cy - r or iy == cy + r) else 2 * r
                ix = cx - r
                while ix <= cx + r:
                    if 0 <= ix < nx:
                        j = head[iy * nx + ix]
                        while j >= 0:
                            if alive[j]:
                                dx, dy = px - pts[j, 0], py - pts[j, 1]
                                d2 = dx * dx + dy * dy
                                if d2 < best:
                                    best = d2
                            j = nxt[j]
                    ix += step
            ring = (r - 1e-9) * cell if r > 0 else 0.0  # less a margin for round-off
            if best <= off2 + ring * ring:
                break
            if cx - r <= 0 and cy - r <= 0 and cx + r >= nx - 1 and cy + r >= ny - 1:
                break  # every bucket searched
            r += 1
        out[i] = math.sqrt(best)


@numba.njit(cache=True)
def _push(found, n, j):  # pragma: no cover - compiled
    """``found`` with ``j`` at position ``n`` (grown when full)."""
    if n == found.shape[0]:
        grown = np.empty(2 * n, dtype=np.int64)
        grown[:n] = found
        found = grown
    found[n] = j
    return found


@numba.njit(cache=True)
def ball_kernel(px, py, radius, pts, alive, head, nxt, outside, xmin, ymin, cell, nx, ny):  # pragma: no cover - compiled
    """``(j,)`` int64: the live rows of ``pts`` within ``radius`` m of ``(px, py)``
    (``dx^2 + dy^2 <= radius^2``), from the buckets of :func:`nearest_kernel` that the
    disc's bounding square touches and the rows off them; in no particular order."""
    r2 = radius * radius
    found = np.empty(16, dtype=np.int64)
    n = 0
    ix0 = min(max(int(math.floor((px - radius - xmin) / cell)), 0), nx - 1)
    ix1 = min(max(int(math.floor((px + radius - xmin) / cell)), 0), nx - 1)
    iy0 = min(max(int(math.floor((py - radius - ymin) / cell)), 0), ny - 1)
    iy1 = min(max(int(math.floor((py + radius - ymin) / cell)), 0), ny - 1)
    for iy in range(iy0, iy1 + 1):
        for ix in range(ix0, ix1 + 1):
            j = head[iy * nx + ix]
            while j >= 0:
                dx, dy = px - pts[j, 0], py - pts[j, 1]
                if alive[j] and dx * dx + dy * dy <= r2:
                    found = _push(found, n, j)
                    n += 1
                j = nxt[j]
    for k in range(outside.shape[0]):
        j = outside[k]
        dx, dy = px - pts[j, 0], py - pts[j, 1]
        if alive[j] and dx * dx + dy * dy <= r2:
            found = _push(found, n, j)
            n += 1
    return found[:n]


@numba.njit(cache=True)
def lower_clearance_kernel(grid, centres, pts, xmin, ymin, res, cap):  # pragma: no cover - compiled
    """Lower ``grid (ny, nx)`` to the distance from each cell centre (``centres (ny, nx,
    2)``, metres) to each of ``pts (k, 2)`` that comes within ``cap`` metres: every cell of
    the window that holds the disc of radius ``cap`` about the point (one cell of margin
    for round-off); cells farther than ``cap`` are left alone."""
    ny, nx = grid.shape
    for i in range(pts.shape[0]):
        px, py = pts[i, 0], pts[i, 1]
        c0 = max(0, int(math.floor((px - cap - xmin) / res)) - 1)
        c1 = min(nx, int(math.floor((px + cap - xmin) / res)) + 2)
        r0 = max(0, int(math.floor((py - cap - ymin) / res)) - 1)
        r1 = min(ny, int(math.floor((py + cap - ymin) / res)) + 2)
        for r in range(r0, r1):
            for c in range(c0, c1):
                dx = centres[r, c, 0] - px
                dy = centres[r, c, 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                if d < cap and d < grid[r, c]:
                    grid[r, c] = d
