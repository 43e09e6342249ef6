"""Exact distance from points to a set of segments, through a uniform grid of buckets.

What :func:`shapely.distance` gives from points to a line geometry, without testing every
point against every segment: each segment is put in the buckets of the square cells its
bounding box covers, and a point tests the segments of the rings of cells around its own,
ring by ring, until the next ring cannot hold anything nearer than what it has found.

The distance of one point to one segment is computed as GEOS computes it
(``Distance::pointToSegment``: the projection's parameter, then the end point's distance or
the perpendicular one), so that the minimum over the same segments is the same number,
bit for bit (the tests compare the two on the library's worlds). Why: the map error of a
run (:func:`fleet.metrics.map_error`) asked shapely for the distance of some thousands of
boundary points to a boundary of some thousands of segments, 25-30 ms of a 0.5 s run of
Fig. 5; the grid answers in a few.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    """Distance (m) from ``(px, py)`` to segment ``a b``, in GEOS's arithmetic."""
    if ax == bx and ay == by:
        dx, dy = px - ax, py - ay
        return math.sqrt(dx * dx + dy * dy)
    len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / len2
    if r <= 0.0:
        dx, dy = px - ax, py - ay
        return math.sqrt(dx * dx + dy * dy)
    if r >= 1.0:
        dx, dy = px - bx, py - by
        return math.sqrt(dx * dx + dy * dy)
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / len2
    return abs(s) * math.sqrt(len2)


@numba.njit(cache=True)
def bucket_segments(a, b, x0, y0, cell, nx, ny):  # pragma: no cover - compiled
    """``(start, ids)``: segment ``k``'s index in ``ids[start[c]:start[c + 1]]`` of every
    cell ``c = iy * nx + ix`` its bounding box touches (cells of side ``cell`` m from
    ``(x0, y0)``, clipped to the ``nx x ny`` grid)."""
    n = a.shape[0]
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    box = np.empty((n, 4), dtype=np.int64)
    for k in range(n):
        ix0 = min(max(int(math.floor((min(a[k, 0], b[k, 0]) - x0) / cell)), 0), nx - 1)
        ix1 = min(max(int(math.floor((max(a[k, 0], b[k, 0]) - x0) / cell)), 0), nx - 1)
        iy0 = min(max(int(math.floor((min(a[k, 1], b[k, 1]) - y0) / cell)), 0), ny - 1)
        iy1 = min(max(int(math.floor((max(a[k, 1], b[k, 1]) - y0) / cell)), 0), ny - 1)
        box[k, 0], box[k, 1], box[k, 2], box[k, 3] = ix0, ix1, iy0, iy1
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                count[iy * nx + ix + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    ids = np.empty(start[-1], dtype=np.int64)
    for k in range(n):
        for iy in range(box[k, 2], box[k, 3] + 1):
            for ix in range(box[k, 0], box[k, 1] + 1):
                c = iy * nx + ix
                ids[fill[c]] = k
                fill[c] += 1
    return start, ids


@numba.njit(cache=True)
def nearest_distances(points, a, b, start, ids, x0, y0, cell, nx, ny, out):  # pragma: no cover - compiled
    """``out[i]``: the distance (m) of ``points[i]`` to the nearest of the segments
    ``a[k] b[k]`` bucketed by :func:`bucket_segments`.

    Rings of cells (Chebyshev distance ``r`` from the point's cell, the point clamped into
    the grid) are searched outwards; a segment first met in ring ``r + 1`` or later lies in
    no cell of rings ``0 .. r``, so it is at least ``r * cell`` from a point inside the grid,
    and ``sqrt(o^2 + (r cell)^2)`` from one at distance ``o`` outside it (the grid is convex:
    the way in passes its nearest point at a right angle or more); the search stops once
    the best found is no more than that."""
    for i in range(points.shape[0]):
        px, py = points[i, 0], points[i, 1]
        fx, fy = (px - x0) / cell, (py - y0) / cell
        cx = min(max(int(math.floor(fx)), 0), nx - 1)
        cy = min(max(int(math.floor(fy)), 0), ny - 1)
        # how far the point lies outside the grid (0 inside)
        ox = max(0.0, -fx, fx - nx) * cell
        oy = max(0.0, -fy, fy - ny) * cell
        outside2 = ox * ox + oy * oy
        best = math.inf
        r = 0
        while True:
            for iy in range(cy - r, cy + r + 1):
                if iy < 0 or iy >= ny:
                    continue
                edge_row = iy == cy - r or iy == cy + r
                step = 1 if edge_row else 2 * r
                ix = cx - r
                while ix <= cx + r:
                    if 0 <= ix < nx:
                        c = iy * nx + ix
                        for j in range(start[c], start[c + 1]):
                            k = ids[j]
                            d = _point_segment(px, py, a[k, 0], a[k, 1], b[k, 0], b[k, 1])
                            if d < best:
                                best = d
                    ix += step
            # nothing unseen is nearer than this (less a margin for the cells' round-off)
            ring = (r - 1e-9) * cell if r > 0 else 0.0
            if best <= math.sqrt(outside2 + ring * ring):
                break
            if cx - r <= 0 and cy - r <= 0 and cx + r >= nx - 1 and cy + r >= ny - 1:
                break  # every cell searched
            r += 1
        out[i] = best


class SegmentDistance:
    """The buckets of one set of segments, queried with :meth:`__call__`.

    Parameters
    ----------
    a, b : (k, 2) float64, metres
        Segment end points.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray) -> None:
        self.a = np.ascontiguousarray(a, dtype=float).reshape(-1, 2)
        self.b = np.ascontiguousarray(b, dtype=float).reshape(-1, 2)
        if self.a.shape != self.b.shape:
            raise ValueError(f"segment ends differ in shape: {self.a.shape} and {self.b.shape}")
        pts = np.vstack([self.a, self.b])
        lo = pts.min(axis=0) if len(pts) else np.zeros(2)
        hi = pts.max(axis=0) if len(pts) else np.ones(2)
        span = np.maximum(hi - lo, 1e-9)
        # about one segment per cell, the grid at most 1024 cells a side
        self.cell = max(math.sqrt(float(span[0] * span[1]) / max(len(self.a), 1)),
                        float(span.max()) / 1024.0, 1e-9)
        self.origin = lo
        self.nx = int(span[0] // self.cell) + 1
        self.ny = int(span[1] // self.cell) + 1
        self.start, self.ids = bucket_segments(self.a, self.b, float(lo[0]), float(lo[1]),
                                               self.cell, self.nx, self.ny)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """``(n,)`` distance in metres of each of ``points`` (n, 2) to the nearest segment
        (``inf`` without segments)."""
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
        out = np.full(pts.shape[0], math.inf)
        if len(self.a) and len(pts):
            nearest_distances(pts, self.a, self.b, self.start, self.ids, float(self.origin[0]),
                              float(self.origin[1]), self.cell, self.nx, self.ny, out)
        return out
