"""Straight lines of sight over an explored map's grid: compiled kernels and their twins.

A ray leaves the centre of a cell at one of ``n_rays`` evenly spaced angles (the first
along +x) and is sampled every half cell, ``x_s = x_0 + (s + 1) (res / 2) cos(a)``; it
passes every sample whose cell is *clear* and stops at the first that is not, or that
leaves the grid, or after ``max_steps`` samples. Two questions are asked of the rays:

* :func:`view_mask` -- which cells some ray passes (the cells seen from the origin);
* :func:`first_reach` -- the first cell a ray passes that is also a *target* (rays in
  order, samples in order), or ``(-1, -1)``: is some target cell in view?

Each kernel is compiled by numba; its plain-Python twin (``.py_func``) gives the same
answers and is what the tests compare it with.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _origin_cell(x0, y0, xmin, ymin, res, ny, nx):  # pragma: no cover - compiled
    """``(row, col)`` of the cell holding ``(x0, y0)``, clipped to the grid."""
    return min(max(int((y0 - ymin) / res), 0), ny - 1), min(max(int((x0 - xmin) / res), 0), nx - 1)


@numba.njit(cache=True)
def _ray_cell(clear, x0, y0, a, s, xmin, ymin, res):  # pragma: no cover - compiled
    """``(row, col)`` of sample ``s`` of the ray at angle ``a`` from ``(x0, y0)``, or
    ``(-1, -1)`` where the ray stops there (off the grid, or a cell not ``clear``)."""
    ny, nx = clear.shape
    x = x0 + math.cos(a) * (0.5 * res) * (s + 1)
    y = y0 + math.sin(a) * (0.5 * res) * (s + 1)
    if x < xmin or y < ymin or x >= xmin + nx * res or y >= ymin + ny * res:
        return -1, -1
    r = int((y - ymin) / res)
    c = int((x - xmin) / res)
    if not clear[r, c]:
        return -1, -1
    return r, c


@numba.njit(cache=True)
def view_mask_kernel(clear, x0, y0, xmin, ymin, res, n_rays, max_steps, out):  # pragma: no cover - compiled
    """Mark in ``out`` (``(ny, nx)`` bool, not cleared) every cell a ray from ``(x0, y0)``
    passes, the origin's own cell included; see the module docstring."""
    r0, c0 = _origin_cell(x0, y0, xmin, ymin, res, clear.shape[0], clear.shape[1])
    out[r0, c0] = True
    for k in range(n_rays):
        a = 2.0 * math.pi * k / n_rays
        for s in range(max_steps):
            r, c = _ray_cell(clear, x0, y0, a, s, xmin, ymin, res)
            if r < 0:
                break
            out[r, c] = True


@numba.njit(cache=True)
def first_reach_kernel(clear, target, x0, y0, xmin, ymin, res, n_rays, max_steps):  # pragma: no cover - compiled
    """``(row, col)`` of the first clear cell a ray passes that is a ``target`` (the
    origin's cell first), or ``(-1, -1)``; see the module docstring."""
    r0, c0 = _origin_cell(x0, y0, xmin, ymin, res, clear.shape[0], clear.shape[1])
    if target[r0, c0]:
        return r0, c0
    for k in range(n_rays):
        a = 2.0 * math.pi * k / n_rays
        for s in range(max_steps):
            r, c = _ray_cell(clear, x0, y0, a, s, xmin, ymin, res)
            if r < 0:
                break
            if target[r, c]:
                return r, c
    return -1, -1


def _steps(res: float, range_m: float, diagonal_m: float) -> int:
    return max(1, int(math.ceil(min(range_m, diagonal_m) / (0.5 * res))))


def view_mask(clear: np.ndarray, origin: np.ndarray, bounds: tuple[float, float, float, float],
              res: float, range_m: float, n_rays: int, out: np.ndarray | None = None) -> np.ndarray:
    """``(ny, nx)`` bool: the cells seen from ``origin (2,)`` metres along lines of
    ``clear`` cells within ``range_m`` (marked into ``out`` when given)."""
    clear = np.ascontiguousarray(clear, dtype=np.bool_)
    if out is None:
        out = np.zeros(clear.shape, dtype=np.bool_)
    xmin, ymin, xmax, ymax = bounds
    steps = _steps(res, range_m, math.hypot(xmax - xmin, ymax - ymin))
    view_mask_kernel(clear, float(origin[0]), float(origin[1]), float(xmin), float(ymin), float(res),
                     int(n_rays), steps, out)
    return out


def first_reach(clear: np.ndarray, target: np.ndarray, origin: np.ndarray,
                bounds: tuple[float, float, float, float], res: float, range_m: float,
                n_rays: int) -> tuple[int, int] | None:
    """The first ``target`` cell in view from ``origin (2,)`` (see :func:`view_mask`), or
    None."""
    xmin, ymin, xmax, ymax = bounds
    steps = _steps(res, range_m, math.hypot(xmax - xmin, ymax - ymin))
    r, c = first_reach_kernel(np.ascontiguousarray(clear, dtype=np.bool_),
                              np.ascontiguousarray(target, dtype=np.bool_), float(origin[0]),
                              float(origin[1]), float(xmin), float(ymin), float(res), int(n_rays), steps)
    return None if r < 0 else (int(r), int(c))
