"""A tiny exact ray caster for analytic test scenes (circles, ellipses, wall segments and
polygons made of them) and the range-noise model of a real lidar on top of it.

Also used by ``bench/curvature_noise.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception import Scan


@dataclass(frozen=True)
class Circle:
    centre: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class Ellipse:
    """Semi-axes ``a`` (along the direction ``angle``, rad) and ``b``, metres."""

    centre: tuple[float, float]
    a: float
    b: float
    angle: float = 0.0

    def curvature_at(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` curvature (1/m, positive: convex) at the boundary points ``(k, 2)``."""
        p = np.asarray(points, float) - np.asarray(self.centre, float)
        c, s = math.cos(self.angle), math.sin(self.angle)
        u = p[:, 0] * c + p[:, 1] * s
        v = -p[:, 0] * s + p[:, 1] * c
        # At the boundary point (u, v) in the ellipse's own frame:
        # kappa = 1 / (a^2 b^2 (u^2 / a^4 + v^2 / b^4)^(3/2))  (a / b^2 at u = a).
        return 1.0 / (self.a**2 * self.b**2 * (u**2 / self.a**4 + v**2 / self.b**4) ** 1.5)


@dataclass(frozen=True)
class Wall:
    a: tuple[float, float]
    b: tuple[float, float]


def polygon(vertices) -> list[Wall]:
    """The closed outline through ``vertices (k, 2)`` as walls."""
    v = [tuple(map(float, p)) for p in vertices]
    return [Wall(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]


def square(centre, side, angle=0.0) -> list[Wall]:
    """A square of side ``side`` (m) turned by ``angle`` (rad) about its centre."""
    h = side / 2.0
    c, s = math.cos(angle), math.sin(angle)
    corners = [(x * c - y * s + centre[0], x * s + y * c + centre[1]) for x, y in ((-h, -h), (h, -h), (h, h), (-h, h))]
    return polygon(corners)


def _cast_one(s, o, dx, dy) -> np.ndarray:
    if isinstance(s, Circle):
        c = np.asarray(s.centre, dtype=float) - o
        b = dx * c[0] + dy * c[1]
        disc = b * b - (c @ c - s.radius**2)
        ok = disc >= 0
        sq = np.sqrt(np.where(ok, disc, 0.0))
        t1 = b - sq
        t2 = b + sq
        t = np.where(t1 > 0, t1, np.where(t2 > 0, t2, np.inf))
        return np.where(ok, t, np.inf)
    if isinstance(s, Ellipse):
        c, sn = math.cos(s.angle), math.sin(s.angle)
        q = o - np.asarray(s.centre, dtype=float)
        qu, qv = q[0] * c + q[1] * sn, -q[0] * sn + q[1] * c
        du, dv = dx * c + dy * sn, -dx * sn + dy * c
        aa = (du / s.a) ** 2 + (dv / s.b) ** 2
        bb = 2 * (qu * du / s.a**2 + qv * dv / s.b**2)
        cc = (qu / s.a) ** 2 + (qv / s.b) ** 2 - 1
        disc = bb * bb - 4 * aa * cc
        ok = disc >= 0
        sq = np.sqrt(np.where(ok, disc, 0.0))
        t1 = (-bb - sq) / (2 * aa)
        t2 = (-bb + sq) / (2 * aa)
        t = np.where(t1 > 0, t1, np.where(t2 > 0, t2, np.inf))
        return np.where(ok, t, np.inf)
    a = np.asarray(s.a, dtype=float) - o
    e = np.asarray(s.b, dtype=float) - np.asarray(s.a, dtype=float)
    den = dx * e[1] - dy * e[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[0] * e[1] - a[1] * e[0]) / den
        u = (a[0] * dy - a[1] * dx) / den
    return np.where((np.abs(den) > 1e-15) & (t > 0) & (u >= 0) & (u <= 1), t, np.inf)


def cast(shapes, origin, angles, max_range=np.inf) -> np.ndarray:
    """Exact ranges from ``origin (2,)`` along world ``angles (n,)``; inf where no hit."""
    o = np.asarray(origin, dtype=float)
    ang = np.asarray(angles, dtype=float)
    dx, dy = np.cos(ang), np.sin(ang)
    best = np.full(ang.shape, np.inf)
    for s in shapes:
        best = np.minimum(best, _cast_one(s, o, dx, dy))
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


@dataclass(frozen=True)
class LidarNoise:
    """The range errors of a real planar lidar, as ``sim.LidarConfig`` models them: Gaussian
    noise ``sigma_m + sigma_rel * r``, quantisation ``quantum_m``, dropouts (probability
    ``dropout``) and a Gaussian beam direction error ``jitter_rad`` (truncated at 4 sigma;
    the beam is reported at its nominal angle). ``scale`` multiplies the two noise terms."""

    sigma_m: float = 0.002
    sigma_rel: float = 0.01
    quantum_m: float = 0.001
    dropout: float = 0.01
    jitter_rad: float = math.radians(0.1)
    min_range_m: float = 0.15
    max_range_m: float = 12.0

    @classmethod
    def rplidar(cls, scale: float = 1.0) -> LidarNoise:
        """The ``rplidar`` preset's figures (``sim/lidar_config.py``), noise times ``scale``."""
        return cls(sigma_m=0.002 * scale, sigma_rel=0.01 * scale)

    @classmethod
    def gaussian(cls, sigma_m: float, sigma_rel: float = 0.0) -> LidarNoise:
        """Range noise alone: no quantisation, dropout or jitter."""
        return cls(sigma_m=sigma_m, sigma_rel=sigma_rel, quantum_m=0.0, dropout=0.0, jitter_rad=0.0,
                   min_range_m=0.0, max_range_m=np.inf)


def lidar_scan(shapes, origin, n_beams, noise: LidarNoise | None, rng: np.random.Generator, *,
               yaw: float = 0.0) -> Scan:
    """A full-circle ``n_beams`` scan from ``origin`` with the errors of ``noise`` (exact
    when ``None``), its beams at sensor angles ``-pi + (k + 1/2) 2 pi / n``."""
    sensor = -np.pi + (np.arange(n_beams) + 0.5) * 2 * np.pi / n_beams
    if noise is None:
        return make_scan(shapes, origin, n_beams, yaw=yaw, max_range=12.0)
    world = sensor + yaw
    if noise.jitter_rad > 0:
        world = world + np.clip(rng.normal(0.0, noise.jitter_rad, n_beams), -4 * noise.jitter_rad,
                                4 * noise.jitter_rad)
    r = cast(shapes, origin, world, noise.max_range_m)
    finite = np.isfinite(r)
    r = r + (noise.sigma_m + noise.sigma_rel * np.where(finite, r, 0.0)) * rng.normal(0.0, 1.0, n_beams)
    if noise.quantum_m > 0:
        r = noise.quantum_m * np.round(r / noise.quantum_m)
    if noise.dropout > 0:
        r[rng.random(n_beams) < noise.dropout] = np.inf
    r[(r > noise.max_range_m) | (r < noise.min_range_m)] = np.inf
    return Scan(angles=sensor, ranges=r, pose=np.array([origin[0], origin[1], yaw]),
                max_range_m=noise.max_range_m if math.isfinite(noise.max_range_m) else 12.0)


def disc_arc_samples(vis, centre, radius, band: float = 0.8) -> np.ndarray:
    """``(m,) bool``: the originators of ``vis`` on the middle ``band`` of the visible arc
    of the disc (by arc length: the angle at the disc's centre from the line to the
    observer within ``band`` times the half-arc ``acos(r / D)``)."""
    o = np.asarray(vis.origin, float)
    c = np.asarray(centre, float)
    dist = float(np.hypot(*(c - o)))
    beta = math.acos(radius / dist)
    toward = math.atan2(*(c - o)[::-1])
    dth = (vis.node_angle - toward + np.pi) % (2 * np.pi) - np.pi
    s = np.clip(dist * np.sin(np.abs(dth)) / radius, -1.0, 1.0)
    at_centre = np.arcsin(s) - np.abs(dth)  # angle at the centre, for a hit on the near side
    ok = np.isfinite(vis.node_angle) & (np.abs(dth) < math.asin(radius / dist))
    pts = vis.originators
    on = ok & (np.abs(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1]) - radius) < 0.25 * radius + 0.1)
    return on & (at_centre <= band * beta)


def tangent_horizons(vis, centre, radius, tol_bins: int = 3) -> list:
    """The horizons of ``vis`` within ``tol_bins`` bins of the disc's two tangent angles."""
    o = np.asarray(vis.origin, float)
    c = np.asarray(centre, float)
    dist = float(np.hypot(*(c - o)))
    half = math.asin(radius / dist)
    toward = math.atan2(*(c - o)[::-1])
    out = []
    for h in vis.horizons:
        dh = (h.theta - toward + np.pi) % (2 * np.pi) - np.pi
        if abs(abs(dh) - half) <= tol_bins * vis.bin_width_rad:
            out.append(h)
    return out


def visible_truth(shapes, origin, points) -> np.ndarray:
    """``(k,) bool``: the straight segment from ``origin`` to each point meets no shape."""
    o = np.asarray(origin, dtype=float)
    p = np.asarray(points, dtype=float)
    d = p - o
    dist = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    return cast(shapes, o, ang) >= dist
