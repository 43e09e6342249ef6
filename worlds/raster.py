"""The true world on a grid: which cell centres lie inside an obstacle."""

from __future__ import annotations

import math

import numpy as np
import shapely

from worlds.model import World


def occupancy_grid(world: World, resolution_m: float) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Rasterise the obstacles of ``world``.

    Returns
    -------
    occupied : (ny, nx) bool
        True where the cell centre lies inside an obstacle; row 0 is the cell row at
        ``ymin``, column 0 the column at ``xmin``.
    bounds : (xmin, ymin, xmax, ymax)
        The grid's extent, metres: the domain's lower-left corner and a whole number of
        ``resolution_m`` cells covering the domain.
    """
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ValueError(f"resolution_m must be finite and > 0, got {resolution_m!r}")
    xmin, ymin, xmax, ymax = world.domain
    nx = int(math.ceil((xmax - xmin) / resolution_m - 1e-9))
    ny = int(math.ceil((ymax - ymin) / resolution_m - 1e-9))
    xs = xmin + (np.arange(nx) + 0.5) * resolution_m
    ys = ymin + (np.arange(ny) + 0.5) * resolution_m
    gx, gy = np.meshgrid(xs, ys)
    if world.obstacles:
        occ = np.asarray(shapely.contains_xy(world.obstacle_union(), gx, gy), dtype=bool)
    else:
        occ = np.zeros((ny, nx), dtype=bool)
    return occ, (xmin, ymin, xmin + nx * resolution_m, ymin + ny * resolution_m)
