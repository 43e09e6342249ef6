"""How much of the true boundary a body could see at all, from where it can go.

A run that ends ``unreachable`` claims that what it left unseen cannot be seen from
anywhere its body can get to; a run that ends ``finished`` claims that nothing reachable
is left. Boundary coverage alone (:mod:`fleet.metrics`) cannot check either claim on a
world the body does not fit everywhere: a tank in ``fig11`` can get to see less than half
of the terrain's boundary. This module gives the ground truth to hold coverage against.

**Reach.** The centre of a body of buffer ``lambda`` goes where the free space eroded by
``lambda`` (obstacles and domain walls) is connected to a robot's start
(:func:`worlds.gaps.reachable_space`, one component per distinct start).

**Visible from the reach.** A boundary sample (:func:`fleet.metrics.boundary_samples`) is
*reachable* when some point of the reach sees it within the sensor's range, by the exact
ray cast of :func:`fleet.metrics.seen_mask`. The reach is sampled on a square grid
:data:`GRID_M` apart and along its edges every :data:`EDGE_M` (where a body stands
closest to the obstacles, and so sees furthest into their notches); the samples the run
itself saw count as reachable, so that the figure is never below the run's coverage. Sampled, the reach
sees a little less than the continuous one could (a pocket visible through a slit from
one spot between grid points), so the share is a lower estimate of the true bound; on
the library worlds the grid at half its spacing changes it by under 0.3 % (see the
tests).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.spatial import cKDTree

import worlds
from fleet import metrics
from worlds.gaps import reachable_space

#: Spacing of the grid of vantage points inside the reach, metres.
GRID_M = 0.1
#: Spacing of the vantage points along the reach's edges, metres.
EDGE_M = 0.05
#: Reach points nearest each sample cast at first (see :func:`reachable_mask`).
NEAREST = 8


def reach_vantages(world: worlds.World, clearance_m: float, starts: np.ndarray,
                   grid_m: float = GRID_M, edge_m: float = EDGE_M) -> np.ndarray:
    """``(n, 2)`` metres: vantage points sampling where a body of buffer ``clearance_m``
    can go from any of ``starts (s, 2)`` (see the module docstring; empty when no start
    has room)."""
    rooms: list[shapely.Geometry] = []
    for s in np.asarray(starts, dtype=float).reshape(-1, 2):
        if any(r.distance(shapely.Point(s)) <= 1e-9 for r in rooms):
            continue  # the same component as an earlier start
        room = reachable_space(world, clearance_m, start=(float(s[0]), float(s[1])))
        if not room.is_empty:
            rooms.append(room)
    out = [np.zeros((0, 2))]
    for room in rooms:
        x0, y0, x1, y1 = room.bounds
        xs, ys = np.meshgrid(np.arange(x0, x1 + grid_m, grid_m), np.arange(y0, y1 + grid_m, grid_m))
        grid = np.column_stack((xs.ravel(), ys.ravel()))
        out.append(grid[shapely.contains_xy(room, grid[:, 0], grid[:, 1])])
        for part in getattr(room, "geoms", [room]):
            for ring in (part.exterior, *part.interiors):
                s = np.arange(0.0, ring.length, edge_m)
                out.append(shapely.get_coordinates(ring.interpolate(s)))
    return np.vstack(out)


def reachable_mask(world: worlds.World, clearance_m: float, starts: np.ndarray, samples: np.ndarray,
                   seen: np.ndarray | None = None, max_range_m: float = math.inf,
                   grid_m: float = GRID_M) -> np.ndarray:
    """``(k,)`` bool: which of ``samples (k, 2)`` some point of the reach sees (see the
    module docstring); ``seen (k,)``, the samples the run saw, count as reachable and are
    not cast again (a run that saw everything costs no ray)."""
    samples = np.asarray(samples, dtype=float).reshape(-1, 2)
    out = np.zeros(samples.shape[0], dtype=bool) if seen is None else np.asarray(seen, dtype=bool).copy()
    todo = np.flatnonzero(~out)
    if todo.size == 0:
        return out
    vantages = reach_vantages(world, clearance_m, starts, grid_m=grid_m)
    if vantages.shape[0] == 0:
        return out
    # most samples are seen from the reach points nearest them: those are cast first, and
    # only what they miss is cast from every point
    _, idx = cKDTree(vantages).query(samples[todo], k=min(NEAREST, vantages.shape[0]))
    out[todo] = metrics.seen_mask(world, samples[todo], vantages[np.unique(idx)], max_range_m)
    todo = todo[~out[todo]]
    if todo.size:
        out[todo] = metrics.seen_mask(world, samples[todo], vantages, max_range_m)
    return out
