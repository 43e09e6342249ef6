"""Exact planar ray casting against a world's true geometry.

What an ideal planar range sensor at ``origin`` reads: for each ray the distance to the first
point where it meets an obstacle boundary or a domain wall. Polygon (and wall, spiral,
terrain ...) outlines are tested edge by edge; circles are intersected analytically.

The edges of a world are gathered once into arrays (:class:`RayCaster`, cached per world by
:func:`raycast`). A cast then only pairs each edge with the rays inside the angular interval
the edge subtends from the origin (found by binary search on the sorted ray angles), so the
work grows with the number of ray-edge crossings and edges rather than rays x edges. The
loop is compiled (:func:`worlds.ray_kernels.fan_cast`, which also serves the planar scene of
``sim``); it gives the ranges of the numpy version it replaced, bit for bit, in 0.3 to 0.5 of
its time for 1080 rays in the worlds of a thousand edges (``bench/planar_scene.py``; the
rest of a call is the rays' sines, cosines and sort, kept in numpy for those same bits).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from worlds.model import World
from worlds.ray_kernels import fan_cast



def _polygon_rings(geom) -> list[np.ndarray]:
    rings = []
    parts = getattr(geom, "geoms", [geom])
    for poly in parts:
        if poly.is_empty:
            continue
        rings.append(np.asarray(poly.exterior.coords, dtype=float))
        rings.extend(np.asarray(r.coords, dtype=float) for r in poly.interiors)
    return rings


class RayCaster:
    """Precomputed edge and circle arrays of one world.

    Attributes
    ----------
    p, q : (e, 2) float64, metres
        Edge start and end points: every polygon ring edge of non-circle obstacles, then
        the four domain walls.
    d : (e, 2) float64, metres
        ``q - p``.
    chained : (e,) bool
        Whether edge ``e`` starts where edge ``e - 1`` ends.
    edge_on : (e,) bool
        All true (the kernel's edge mask).
    circles : (c, 3) float64, metres
        ``(cx, cy, r)`` of circle obstacles.
    """

    def __init__(self, world: World) -> None:
        starts, ends = [], []
        circles = []
        for obstacle in world.obstacles:
            if obstacle.circle is not None:
                circles.append(obstacle.circle)
                continue
            for ring in _polygon_rings(obstacle.geometry):
                starts.append(ring[:-1])
                ends.append(ring[1:])
        x0, y0, x1, y1 = world.domain
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
        starts.append(corners)
        ends.append(np.roll(corners, -1, axis=0))
        self.p = np.ascontiguousarray(np.concatenate(starts))
        self.q = np.ascontiguousarray(np.concatenate(ends))
        self.d = self.q - self.p
        self.chained = np.zeros(len(self.p), dtype=bool)
        self.chained[1:] = np.all(self.p[1:] == self.q[:-1], axis=1)
        self.edge_on = np.ones(len(self.p), dtype=bool)
        self.circles = np.ascontiguousarray(np.asarray(circles, dtype=float).reshape(-1, 3))

    @property
    def n_edges(self) -> int:
        return len(self.p)

    @property
    def n_obstacle_edges(self) -> int:
        """Edges of the obstacles: ``p[:n_obstacle_edges]`` (the domain walls come last)."""
        return len(self.p) - 4

    def cast(self, origin: ArrayLike, angles: ArrayLike, max_range_m: float = math.inf) -> np.ndarray:
        """Ranges from ``origin`` along world-frame ``angles``.

        Parameters
        ----------
        origin : (2,) float, metres
        angles : (n,) float, radians, world frame (any range; wrapped internally)
        max_range_m : float
            Hits farther than this read ``inf``.

        Returns
        -------
        (n,) float64, metres; ``inf`` where nothing is hit within ``max_range_m``. An origin
        inside an obstacle reads the distance to where the ray leaves it; an origin on a
        boundary reads 0 for rays into that boundary.
        """
        o = np.asarray(origin, dtype=float).reshape(2)
        theta = np.asarray(angles, dtype=float).reshape(-1)
        if not (np.all(np.isfinite(o)) and np.all(np.isfinite(theta))):
            raise ValueError("raycast: origin and angles must be finite")
        if not max_range_m > 0:
            raise ValueError(f"raycast: max_range_m must be > 0, got {max_range_m!r}")
        n = theta.size
        best = np.full(n, np.inf)
        if n == 0:
            return best
        wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
        order = np.argsort(wrapped, kind="stable")
        u = np.empty((n, 2))
        u[:, 0], u[:, 1] = np.cos(theta), np.sin(theta)
        starts = np.empty((n, 2))
        starts[:] = o
        fan_cast(float(o[0]), float(o[1]), 0.0, wrapped[order], order, 0.0, float(max_range_m),
                 starts, u, np.full(n, np.inf), self.p, self.q, self.d, self.chained, self.edge_on,
                 False, self.circles, best)
        best[best > max_range_m] = np.inf
        return best


def ray_caster(world: World) -> RayCaster:
    """The (cached) :class:`RayCaster` of ``world``."""
    cache = world._cache
    caster = cache.get("raycaster")
    if caster is None:
        caster = RayCaster(world)
        cache["raycaster"] = caster
    return caster


def raycast(world: World, origin: ArrayLike, angles: ArrayLike, max_range_m: float = math.inf) -> np.ndarray:
    """Exact ranges from ``origin`` ``(2,)`` metres along world-frame ``angles`` ``(n,)`` rad
    to the obstacles and domain walls of ``world``; ``(n,)`` float64 metres, ``inf`` where
    nothing lies within ``max_range_m``. See :meth:`RayCaster.cast`."""
    return ray_caster(world).cast(origin, angles, max_range_m)
