"""Visibility on an occupancy grid by ray marching, for the known-map computations.

Planning never sees the true world; where it needs the visibility of an arbitrary point on a
*known* map -- the explored map's occupancy for path post-processing (Section 4), or a true
occupancy grid handed in by the caller for the known-environment optimal path (Fig. 9) -- it
marches rays through the grid:

* ``polar_ranges``: ``n_rays`` rays from the origin, sampled every ``step`` (a quarter cell
  by default); the range is the first sample that falls in an occupied cell or leaves the
  grid. Error: at most one step plus the cell's half diagonal short of the true surface of
  the rasterised obstacles.
* ``visible_mask``: a cell centre is visible when its distance to the origin does not
  exceed the range of the rays on both sides of its bearing (the smaller of the two, so thin
  obstacles between rays still hide).
* ``signed_visibility``: the level-set function ``phi`` of eq. (8) as a signed distance to
  the shadow boundary, ``edt(visible) - edt(~visible)`` in metres (Section 2.2.2 builds it by
  redistancing; the Euclidean distance transform of the grid is that signed distance up to
  half a cell). Positive visible, negative invisible.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy import ndimage


def _grid_index(points: np.ndarray, bounds, res: float, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    xmin, ymin, _, _ = bounds
    col = np.floor((points[..., 0] - xmin) / res).astype(np.int64)
    row = np.floor((points[..., 1] - ymin) / res).astype(np.int64)
    inside = (row >= 0) & (row < shape[0]) & (col >= 0) & (col < shape[1])
    return np.clip(row, 0, shape[0] - 1), np.clip(col, 0, shape[1] - 1), inside


def check_occupancy(occupancy: np.ndarray, name: str = "occupancy") -> np.ndarray:
    occ = np.asarray(occupancy)
    if occ.ndim != 2 or occ.shape[0] < 1 or occ.shape[1] < 1:
        raise ValueError(f"{name} must be a (ny, nx) boolean grid, got shape {occ.shape}")
    return occ.astype(bool)


@numba.njit(cache=True)
def march_kernel(occ, xmin, ymin, res, ox, oy, angles, step, reach):
    """``(n,)`` first-blocked range along each angle (plain loops; see ``march_ranges``)."""
    ny, nx = occ.shape
    n = angles.shape[0]
    out = np.empty(n)
    n_steps = int(math.ceil(reach / step))
    for i in range(n):
        c = math.cos(angles[i])
        s = math.sin(angles[i])
        r_hit = reach
        for k in range(1, n_steps + 1):
            r = k * step
            col = int(math.floor((ox + r * c - xmin) / res))
            row = int(math.floor((oy + r * s - ymin) / res))
            if row < 0 or row >= ny or col < 0 or col >= nx or occ[row, col]:
                r_hit = r - step
                break
        out[i] = max(r_hit, 0.0)
    return out


def march_ranges(
    occupancy: np.ndarray,
    bounds: tuple[float, float, float, float],
    resolution_m: float,
    origin: np.ndarray,
    angles: np.ndarray,
    *,
    step_m: float | None = None,
) -> np.ndarray:
    """``(n,)`` ranges (metres) along world ``angles`` from ``origin`` to the first occupied cell.

    The last free sample before the first blocked one (occupied or outside the grid);
    the arena diagonal when nothing blocks.
    """
    occ = check_occupancy(occupancy)
    o = np.asarray(origin, dtype=float)
    step = 0.25 * resolution_m if step_m is None else float(step_m)
    xmin, ymin, xmax, ymax = bounds
    reach = math.hypot(xmax - xmin, ymax - ymin)
    a = np.ascontiguousarray(np.asarray(angles, dtype=float).reshape(-1))
    return march_kernel(np.ascontiguousarray(occ), float(xmin), float(ymin), float(resolution_m),
                        float(o[0]), float(o[1]), a, step, reach)


def polar_ranges(occupancy, bounds, resolution_m, origin, n_rays: int = 720) -> tuple[np.ndarray, np.ndarray]:
    """``(theta (n_rays,), rho (n_rays,))``: uniform rays over ``[-pi, pi)``."""
    theta = -math.pi + (np.arange(n_rays) + 0.5) * (2 * math.pi / n_rays)
    return theta, march_ranges(occupancy, bounds, resolution_m, origin, theta)


def visible_mask(occupancy, bounds, resolution_m, origin, n_rays: int = 720) -> np.ndarray:
    """``(ny, nx)`` bool: cell centres seen from ``origin`` (see the module docstring)."""
    occ = check_occupancy(occupancy)
    theta, rho = polar_ranges(occ, bounds, resolution_m, origin, n_rays)
    ny, nx = occ.shape
    xmin, ymin, _, _ = bounds
    xs = xmin + (np.arange(nx) + 0.5) * resolution_m
    ys = ymin + (np.arange(ny) + 0.5) * resolution_m
    dx = xs[None, :] - origin[0]
    dy = ys[:, None] - origin[1]
    dist = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx)
    u = (bearing + math.pi) / (2 * math.pi / n_rays) - 0.5
    i0 = np.floor(u).astype(int) % n_rays
    i1 = (i0 + 1) % n_rays
    limit = np.minimum(rho[i0], rho[i1])
    return (dist <= limit) & ~occ


def signed_visibility(occupancy, bounds, resolution_m, origin, n_rays: int = 720) -> np.ndarray:
    """``(ny, nx)`` float64, metres: signed distance to the shadow boundary (``phi`` of eq. 8)."""
    vis = visible_mask(occupancy, bounds, resolution_m, origin, n_rays)
    if vis.all():
        return np.full(vis.shape, np.inf)
    if not vis.any():
        return np.full(vis.shape, -np.inf)
    inside = ndimage.distance_transform_edt(vis)
    outside = ndimage.distance_transform_edt(~vis)
    return (inside - outside) * resolution_m


def segment_clear(occupancy, bounds, resolution_m, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the segment ``a -> b`` stays in the grid and off occupied cells."""
    occ = check_occupancy(occupancy)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(2, int(math.ceil(float(np.hypot(*(b - a))) / (0.25 * resolution_m))) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + t * (b - a)
    row, col, inside = _grid_index(pts, bounds, resolution_m, occ.shape)
    return bool(inside.all() and not occ[row, col].any())
