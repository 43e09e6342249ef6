"""Fixtures for planning tests: a tiny exact ray caster over discs and convex polygons.

Planning never sees ground truth; the tests do, through this caster (and through the
worlds package where its library is needed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
import shapely

from perception import Scan, VisibilityConfig

#: coarse settings that keep the planning suite fast
FAST_VIS = VisibilityConfig(n_bins=360)
N_BEAMS = 720


@dataclass
class Scene:
    """Discs ``(cx, cy, r)`` and polygons (``(k, 2)`` CCW vertices) inside a box domain."""

    domain: tuple[float, float, float, float] = (-2.0, -2.0, 2.0, 2.0)
    discs: list[tuple[float, float, float]] = field(default_factory=list)
    polygons: list[np.ndarray] = field(default_factory=list)

    def _segments(self) -> tuple[np.ndarray, np.ndarray]:
        xmin, ymin, xmax, ymax = self.domain
        rings = [np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])]
        rings += [np.asarray(p, dtype=float) for p in self.polygons]
        a = np.concatenate([r for r in rings])
        b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
        return a, b

    def cast(self, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """``(n,)`` exact range to the first surface along each world angle, metres."""
        o = np.asarray(origin, dtype=float)
        d = np.column_stack((np.cos(angles), np.sin(angles)))
        best = np.full(angles.shape[0], np.inf)
        a, b = self._segments()
        e = b - a  # (s, 2)
        w = a - o  # (s, 2)
        den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
            u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
        ok = (np.abs(den) > 1e-14) & (t > 1e-12) & (u >= 0) & (u <= 1)
        t = np.where(ok, t, np.inf)
        best = np.minimum(best, t.min(axis=1))
        for cx, cy, r in self.discs:
            f = o - np.array([cx, cy])
            bq = d @ f
            c = f @ f - r * r
            disc = bq * bq - c
            root = -bq - np.sqrt(np.maximum(disc, 0.0))
            hit = (disc >= 0) & (root > 1e-12)
            best = np.where(hit, np.minimum(best, root), best)
        return best

    def inside(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` bool: points strictly inside some obstacle."""
        pts = np.atleast_2d(points)
        out = np.zeros(pts.shape[0], dtype=bool)
        for cx, cy, r in self.discs:
            out |= np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) < r - 1e-9
        for poly in self.polygons:
            shape = shapely.Polygon(np.asarray(poly))
            out |= shapely.contains_xy(shape, pts[:, 0], pts[:, 1])
        return out

    def distance(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` distance from each point to the nearest obstacle boundary (not walls)."""
        pts = np.atleast_2d(points)
        best = np.full(pts.shape[0], np.inf)
        for cx, cy, r in self.discs:
            best = np.minimum(best, np.abs(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r))
        for poly in self.polygons:
            p = np.asarray(poly)
            q = np.roll(p, -1, axis=0)
            for a, b in zip(p, q):
                ab = b - a
                t = np.clip(((pts - a) @ ab) / (ab @ ab), 0, 1)
                best = np.minimum(best, np.hypot(*(pts - (a + t[:, None] * ab)).T))
        return best

    def boundary_samples(self, spacing: float = 0.02) -> list[np.ndarray]:
        """Points sampled on every obstacle boundary, one ``(k, 2)`` array per obstacle."""
        out = []
        for cx, cy, r in self.discs:
            n = max(16, int(2 * math.pi * r / spacing))
            t = np.linspace(-math.pi, math.pi, n, endpoint=False)
            out.append(np.column_stack((cx + r * np.cos(t), cy + r * np.sin(t))))
        for poly in self.polygons:
            p = np.asarray(poly)
            q = np.roll(p, -1, axis=0)
            pts = []
            for a, b in zip(p, q):
                n = max(2, int(np.hypot(*(b - a)) / spacing))
                t = np.linspace(0, 1, n, endpoint=False)[:, None]
                pts.append(a + t * (b - a))
            out.append(np.concatenate(pts))
        return out

    def sensor(self, n_beams: int = N_BEAMS):
        angles = np.linspace(-math.pi, math.pi, n_beams, endpoint=False)

        def sense(robot: int, pose: np.ndarray) -> Scan:
            pose = np.asarray(pose, dtype=float)
            ranges = self.cast(pose[:2], angles + pose[2])
            return Scan(angles=angles, ranges=ranges, pose=pose)

        return sense


def regular_polygon(cx: float, cy: float, r: float, k: int, phase: float = 0.0) -> np.ndarray:
    t = phase + np.arange(k) * 2 * math.pi / k
    return np.column_stack((cx + r * np.cos(t), cy + r * np.sin(t)))


@pytest.fixture
def circle_scene() -> Scene:
    return Scene(discs=[(0.0, 0.0, 0.5)])


def random_convex_scene(rng: np.random.Generator, count: int = 4, *, domain=(-2.0, -2.0, 2.0, 2.0),
                        r_range=(0.15, 0.45), gap: float = 0.45, polygons: bool = True) -> Scene:
    """Disjoint discs (and convex polygons if ``polygons``), ``gap`` apart and from the walls."""
    xmin, ymin, xmax, ymax = domain
    placed: list[tuple[float, float, float]] = []
    scene = Scene(domain=domain)
    tries = 0
    while len(placed) < count and tries < 2000:
        tries += 1
        r = float(rng.uniform(*r_range))
        cx = float(rng.uniform(xmin + r + gap, xmax - r - gap))
        cy = float(rng.uniform(ymin + r + gap, ymax - r - gap))
        if any(math.hypot(cx - x, cy - y) < r + q + gap for x, y, q in placed):
            continue
        placed.append((cx, cy, r))
        kind = int(rng.integers(3))
        if kind == 0 or not polygons:
            scene.discs.append((cx, cy, r))
        else:
            k = int(rng.integers(3, 7))
            scene.polygons.append(regular_polygon(cx, cy, r, k, float(rng.uniform(0, 2 * math.pi))))
    return scene


def free_start(scene: Scene, rng: np.random.Generator, clearance: float) -> np.ndarray:
    xmin, ymin, xmax, ymax = scene.domain
    for _ in range(1000):
        p = rng.uniform([xmin + clearance, ymin + clearance], [xmax - clearance, ymax - clearance])
        if not scene.inside(p)[0] and scene.distance(p)[0] > clearance:
            return np.array([p[0], p[1], float(rng.uniform(-math.pi, math.pi))])
    raise RuntimeError("no free start found")


def coverage(scene: Scene, emap, tol: float = 0.02, spacing: float = 0.02) -> float:
    """Fraction of boundary samples with ``Xi >= -tol`` for some vantage point."""
    pts = np.concatenate(scene.boundary_samples(spacing))
    return float(np.mean(emap.xi(pts) >= -tol))


def star_polygon(cx: float, cy: float, radius: float, lobes: int, depth: float, n: int = 720) -> np.ndarray:
    """``(n, 2)`` CCW outline of ``r(t) = radius (1 + depth cos(lobes t))``.

    For ``depth`` large enough the curvature changes sign ``2 lobes`` times (each lobe has a
    concave stretch on either side of its neighbour's valley).
    """
    t = np.linspace(-math.pi, math.pi, n, endpoint=False)
    r = radius * (1.0 + depth * np.cos(lobes * t))
    return np.column_stack((cx + r * np.cos(t), cy + r * np.sin(t)))


def curvature_sign_changes(poly: np.ndarray) -> int:
    """How often the signed curvature of a closed polyline changes sign."""
    d1 = np.roll(poly, -1, axis=0) - poly
    d0 = poly - np.roll(poly, 1, axis=0)
    cross = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]
    s = np.sign(cross)
    return int(np.sum(s != np.roll(s, 1)))


# ---------------------------------------------------------------------- library worlds
def world_sensor(world, n_beams: int = N_BEAMS):
    """``sense(robot, pose) -> Scan`` by the exact ray caster of ``worlds``."""
    import worlds

    caster = worlds.ray_caster(world)
    angles = np.linspace(-math.pi, math.pi, n_beams, endpoint=False)

    def sense(robot: int, pose: np.ndarray) -> Scan:
        pose = np.asarray(pose, dtype=float)
        ranges = caster.cast(pose[:2], angles + pose[2])
        return Scan(angles=angles, ranges=ranges, pose=pose)

    return sense


def world_starts(world) -> list[tuple[float, float, float]]:
    return [(s.x, s.y, s.yaw) for s in world.starts]


def world_occupancy(world, resolution_m: float) -> np.ndarray:
    """``(ny, nx)`` bool: cell centres inside an obstacle of the true world."""
    import worlds

    return worlds.occupancy_grid(world, resolution_m)[0]


def world_boundary_samples(world, spacing: float = 0.02) -> np.ndarray:
    """``(k, 2)`` points along every obstacle outline of the true world."""
    pts = []
    geoms = [o.geometry for o in world.obstacles]
    for g in geoms:
        for poly in getattr(g, "geoms", [g]):
            for ring in [poly.exterior, *poly.interiors]:
                n = max(8, int(ring.length / spacing))
                d = np.linspace(0, ring.length, n, endpoint=False)
                pts.append(np.array([ring.interpolate(x).coords[0] for x in d]))
    return np.concatenate(pts)
