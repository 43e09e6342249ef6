"""A tiny exact ray caster for analytic test scenes: circles and wall segments."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception import Scan


@dataclass(frozen=True)
class Circle:
    centre: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Wall:
    a: tuple[float, float]
    b: tuple[float, float]


def cast(shapes, origin, angles, max_range=np.inf) -> np.ndarray:
    """Exact ranges from ``origin (2,)`` along world ``angles (n,)``; inf where no hit."""
    o = np.asarray(origin, dtype=float)
    ang = np.asarray(angles, dtype=float)
    dx, dy = np.cos(ang), np.sin(ang)
    best = np.full(ang.shape, np.inf)
    for s in shapes:
        if isinstance(s, Circle):
            c = np.asarray(s.centre, dtype=float) - o
            b = dx * c[0] + dy * c[1]
            disc = b * b - (c @ c - s.radius**2)
            ok = disc >= 0
            sq = np.sqrt(np.where(ok, disc, 0.0))
            t1 = b - sq
            t2 = b + sq
            t = np.where(t1 > 0, t1, np.where(t2 > 0, t2, np.inf))
            t = np.where(ok, t, np.inf)
        else:
            a = np.asarray(s.a, dtype=float) - o
            e = np.asarray(s.b, dtype=float) - np.asarray(s.a, dtype=float)
            den = dx * e[1] - dy * e[0]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (a[0] * e[1] - a[1] * e[0]) / den
                u = (a[0] * dy - a[1] * dx) / den
            t = np.where((np.abs(den) > 1e-15) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)
        best = np.minimum(best, t)
    best[best > max_range] = np.inf
    return best


def make_scan(shapes, origin, n_beams=720, *, yaw=0.0, max_range=np.inf, offset=0.5,
              sigma=0.0, rng=None) -> Scan:
    """A full-circle scan of ``n_beams`` beams at sensor angles ``-pi + (k + offset) 2pi/n``."""
    sensor = -np.pi + (np.arange(n_beams) + offset) * 2 * np.pi / n_beams
    world = sensor + yaw
    r = cast(shapes, origin, world, max_range)
    if sigma > 0:
        noise = rng.normal(0.0, sigma, r.shape)
        r = np.where(np.isfinite(r), np.abs(r + noise), r)
    return Scan(angles=sensor, ranges=r, pose=np.array([origin[0], origin[1], yaw]),
                max_range_m=max_range)


def visible_truth(shapes, origin, points) -> np.ndarray:
    """``(k,) bool``: the straight segment from ``origin`` to each point meets no shape."""
    o = np.asarray(origin, dtype=float)
    p = np.asarray(points, dtype=float)
    d = p - o
    dist = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    return cast(shapes, o, ang) >= dist
