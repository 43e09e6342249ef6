"""Exact quantities of a world to measure perception against (Figs. 1-3, Appendix A).

- :func:`point_cloud`: points evenly spaced along every obstacle outline and the domain's
  walls, the paper's "point cloud evenly distributed over solids" (Problem 1.1).
- :func:`true_curvature`: the curvature of the true obstacle a ray hits, convex positive
  (1/m): ``1/r`` on circles, the analytic curvature of a star-shaped blob's Fourier radius
  (read from the world file: the loaded world keeps only its polygon), 0 on walls and
  polygons' straight edges; NaN where the hit is on no obstacle described analytically.
- :func:`true_jumps`: the angles where the exact visibility function jumps (horizons).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

import numpy as np

import worlds


@dataclass(frozen=True)
class Star:
    """A star-shaped blob ``r(t) = r0 + sum a_k cos kt + b_k sin kt`` about ``(cx, cy)``,
    rotated by ``angle`` rad; metres."""

    cx: float
    cy: float
    r0: float
    cos: tuple[float, ...]
    sin: tuple[float, ...]
    angle: float

    def radius(self, t: np.ndarray, order: int = 0) -> np.ndarray:
        """``d^order r / dt^order`` at the unrotated angles ``t (k,)``."""
        r = np.full_like(t, self.r0 if order == 0 else 0.0, dtype=float)
        for terms, phase in ((self.cos, 0.0), (self.sin, -math.pi / 2)):
            for k, a in enumerate(terms, start=1):
                r += a * k**order * np.cos(k * t + phase + order * math.pi / 2)
        return r

    def points(self, t: np.ndarray) -> np.ndarray:
        """``(k, 2)`` outline points at unrotated angles ``t``, metres."""
        r = self.radius(t)
        return np.column_stack((self.cx + r * np.cos(t + self.angle), self.cy + r * np.sin(t + self.angle)))

    def area(self) -> float:
        t = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
        return float(0.5 * np.mean(self.radius(t) ** 2) * 2 * math.pi)

    def sample(self, spacing_m: float) -> np.ndarray:
        """Outline points about ``spacing_m`` apart in arc length."""
        t = np.linspace(0.0, 2 * math.pi, 20001)
        p = self.points(t)
        s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
        n = max(8, math.ceil(s[-1] / spacing_m))
        return self.points(np.interp(np.arange(n) * s[-1] / n, s, t))

    def curvature(self, t: np.ndarray) -> np.ndarray:
        """Signed curvature (convex positive, 1/m) at unrotated angles ``t``."""
        r, r1, r2 = self.radius(t), self.radius(t, 1), self.radius(t, 2)
        return (r * r + 2 * r1 * r1 - r * r2) / (r * r + r1 * r1) ** 1.5


def stars_of(world: worlds.World) -> list[Star]:
    """The star-shaped obstacles of ``world``'s file, scaled to metres (none if the world
    has no file)."""
    if world.source is None:
        return []
    data = tomllib.loads(world.source.read_text(encoding="utf-8"))
    s = float(data.get("scale", world.scale))
    out = []
    for ob in data.get("obstacles", []):
        if ob.get("kind") == "star":
            out.append(Star(ob["center"][0] * s, ob["center"][1] * s, ob["radius"] * s,
                            tuple(a * s for a in ob.get("cos", [])), tuple(b * s for b in ob.get("sin", [])),
                            math.radians(ob.get("angle_deg", 0.0))))
    return out


def true_curvature(world: worlds.World, points: np.ndarray, tol_m: float = 2e-3) -> np.ndarray:
    """``(k,)`` curvature of the true boundary at ``points (k, 2)`` (hits of the exact
    caster), 1/m, convex positive; 0 on the domain walls; NaN elsewhere."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.full(pts.shape[0], np.nan)
    x0, y0, x1, y1 = world.domain
    wall = np.minimum.reduce([np.abs(pts[:, 0] - x0), np.abs(pts[:, 0] - x1),
                              np.abs(pts[:, 1] - y0), np.abs(pts[:, 1] - y1)]) < 1e-6
    out[wall] = 0.0
    for ob in world.obstacles:
        if ob.circle is not None:
            cx, cy, r = ob.circle
            on = np.abs(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r) < tol_m
            out[on] = 1.0 / r
    for star in stars_of(world):
        t = np.arctan2(pts[:, 1] - star.cy, pts[:, 0] - star.cx) - star.angle
        on = np.abs(np.hypot(pts[:, 0] - star.cx, pts[:, 1] - star.cy) - star.radius(t)) < tol_m
        out[on] = star.curvature(t[on])
    return out


def point_cloud(world: worlds.World, spacing_m: float, *, walls: bool = False) -> np.ndarray:
    """``(k, 2)`` points about ``spacing_m`` apart along every obstacle outline (and the
    four walls when ``walls``), metres. Circles and star-shaped blobs are sampled on their
    analytic curves (the loaded world holds them as polygons within 0.5 mm, whose facets
    would show in second derivatives); other obstacles on their polygons."""
    import shapely

    stars = stars_of(world)
    chunks = []
    rings = []
    for ob in world.obstacles:
        if ob.circle is not None:
            cx, cy, r = ob.circle
            n = max(8, math.ceil(2 * math.pi * r / spacing_m))
            t = np.arange(n) * (2 * math.pi / n)
            chunks.append(np.column_stack((cx + r * np.cos(t), cy + r * np.sin(t))))
            continue
        star = next((s for s in stars if ob.geometry.distance(shapely.Point(s.cx, s.cy)) == 0.0
                     and abs(ob.geometry.area - s.area()) < 0.01 * s.area()), None)
        if star is not None:
            chunks.append(star.sample(spacing_m))
            continue
        for poly in getattr(ob.geometry, "geoms", [ob.geometry]):
            rings.append(poly.exterior)
            rings.extend(poly.interiors)
    if walls:
        rings.append(world.domain_polygon().exterior)
    for ring in rings:
        n = max(3, math.ceil(ring.length / spacing_m))
        chunks.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, np.arange(n) * ring.length / n)))
    return np.vstack(chunks)


def true_jumps(world: worlds.World, origin: np.ndarray, n_rays: int = 1 << 16,
               min_jump_m: float = 0.05) -> np.ndarray:
    """World angles (rad, sorted) where the exact visibility function from ``origin``
    jumps: between neighbouring rays of a fine fan, the range changes by more than
    ``min_jump_m`` and by more than ten times its change on either side (a steep but
    continuous surface, a wall seen at grazing incidence, changes as much on both
    sides)."""
    theta = -math.pi + (np.arange(n_rays) + 0.5) * (2 * math.pi / n_rays)
    rho = worlds.raycast(world, np.asarray(origin, dtype=float)[:2], theta)
    d = np.abs(np.diff(np.append(rho, rho[0])))
    before, after = np.roll(d, 1), np.roll(d, -1)
    jump = (d > min_jump_m) & (d > 10 * before) & (d > 10 * after)
    at = theta[jump] + 0.5 * (2 * math.pi / n_rays)
    return np.sort((at + math.pi) % (2 * math.pi) - math.pi)


def match_angles(found: np.ndarray, truth: np.ndarray, tol_rad: float) -> tuple[int, int]:
    """``(true positives among found, truths found)``: a found angle is right when a true
    one lies within ``tol_rad`` (on the circle), a true one is found when a found one does."""
    found = np.asarray(found, dtype=float)
    truth = np.asarray(truth, dtype=float)
    if not found.size or not truth.size:
        return 0, 0
    gap = np.abs((found[:, None] - truth[None, :] + math.pi) % (2 * math.pi) - math.pi)
    return int((gap.min(axis=1) <= tol_rad).sum()), int((gap.min(axis=0) <= tol_rad).sum())
