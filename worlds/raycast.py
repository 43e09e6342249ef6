"""Exact planar ray casting against a world's true geometry.

What an ideal planar range sensor at ``origin`` reads: for each ray the distance to the first
point where it meets an obstacle boundary or a domain wall. Polygon (and wall, spiral,
terrain ...) outlines are tested edge by edge; circles are intersected analytically.

The edges of a world are gathered once into arrays (:class:`RayCaster`, cached per world by
:func:`raycast`). A cast then only pairs each edge with the rays inside the angular interval
the edge subtends from the origin (found by ``searchsorted`` on the sorted ray angles), so the
work grows with the number of ray-edge crossings rather than rays x edges.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from worlds.model import World

_ANGLE_PAD = 1e-9  # rad: rays this close outside an edge's interval are still tested
_PARAM_EPS = 1e-12  # relative slack on the edge parameter, so corner hits are never lost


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
        Edge start and end points: every polygon ring edge of non-circle obstacles and the
        four domain walls.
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
        self.circles = np.asarray(circles, dtype=float).reshape(-1, 3)

    @property
    def n_edges(self) -> int:
        return len(self.p)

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
        dx, dy = np.cos(theta), np.sin(theta)
        self._cast_edges(o, theta, dx, dy, best)
        if len(self.circles):
            self._cast_circles(o, dx, dy, best)
        best[best > max_range_m] = np.inf
        return best

    # -- edges ------------------------------------------------------------------------
    def _cast_edges(self, o, theta, dx, dy, best) -> None:
        wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
        order = np.argsort(wrapped, kind="stable")
        sorted_theta = wrapped[order]
        pr = self.p - o
        qr = self.q - o
        a0 = np.arctan2(pr[:, 1], pr[:, 0])
        span = np.arctan2(qr[:, 1], qr[:, 0]) - a0
        span = np.mod(span + np.pi, 2.0 * np.pi) - np.pi  # signed, in [-pi, pi)
        lo = np.where(span >= 0, a0, a0 + span) - _ANGLE_PAD
        hi = lo + np.abs(span) + 2.0 * _ANGLE_PAD
        # an interval may wrap past +pi (or start below -pi): split it in two
        lo = np.where(lo < -np.pi, lo + 2.0 * np.pi, lo)
        hi = np.where(hi < lo, hi + 2.0 * np.pi, hi)
        wraps = hi > np.pi
        s1 = np.searchsorted(sorted_theta, lo, side="left")
        e1 = np.searchsorted(sorted_theta, np.minimum(hi, np.pi), side="right")
        s2 = np.zeros_like(s1)
        e2 = np.where(wraps, np.searchsorted(sorted_theta, hi - 2.0 * np.pi, side="right"), 0)
        counts = np.concatenate([e1 - s1, e2 - s2])
        firsts = np.concatenate([s1, s2])
        edge_of = np.concatenate([np.arange(len(lo)), np.arange(len(lo))])
        keep = counts > 0
        counts, firsts, edge_of = counts[keep], firsts[keep], edge_of[keep]
        total = int(counts.sum())
        if total == 0:
            return
        offsets = np.cumsum(counts) - counts
        within = np.arange(total) - np.repeat(offsets, counts)
        ray = order[np.repeat(firsts, counts) + within]
        edge = np.repeat(edge_of, counts)
        ex, ey = self.d[edge, 0], self.d[edge, 1]
        wx, wy = pr[edge, 0], pr[edge, 1]
        rx, ry = dx[ray], dy[ray]
        denom = rx * ey - ry * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / denom
            u = (wx * ry - wy * rx) / denom
        ok = (denom != 0.0) & (t >= 0.0) & (u >= -_PARAM_EPS) & (u <= 1.0 + _PARAM_EPS)
        np.minimum.at(best, ray[ok], t[ok])

    # -- circles ------------------------------------------------------------------------
    def _cast_circles(self, o, dx, dy, best) -> None:
        cx = self.circles[:, 0] - o[0]
        cy = self.circles[:, 1] - o[1]
        r = self.circles[:, 2]
        b = dx[:, None] * cx[None, :] + dy[:, None] * cy[None, :]  # (n, c)
        c = cx * cx + cy * cy - r * r  # (c,)
        disc = b * b - c[None, :]
        hit = disc >= 0.0
        root = np.sqrt(np.where(hit, disc, 0.0))
        near = b - root
        # outside or on (c >= 0): the near root, if ahead; inside (c < 0): the far root
        t = np.where(c[None, :] >= 0.0, near, b + root)
        valid = hit & (t >= 0.0)
        t = np.where(valid, t, np.inf)
        np.minimum(best, t.min(axis=1), out=best)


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
