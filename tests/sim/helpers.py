"""Worlds built in code for the simulator tests, and an independent exact ray caster."""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from worlds import Obstacle, ObstacleKind, Pose2, World


def circle(name: str, cx: float, cy: float, r: float) -> Obstacle:
    return Obstacle(name, ObstacleKind.CIRCLE, Point(cx, cy).buffer(r, 256), circle=(cx, cy, r))


def box(name: str, x0: float, y0: float, x1: float, y1: float) -> Obstacle:
    return Obstacle(name, ObstacleKind.BOX, shapely.box(x0, y0, x1, y1))


def make_world(*obstacles: Obstacle, half: float = 5.0, name: str = "test") -> World:
    return World(name=name, domain=(-half, -half, half, half), obstacles=tuple(obstacles),
                 starts=(Pose2(0.0, 0.0, 0.0),))


def mixed_world() -> World:
    """Circles, a box, a non-convex L polygon and a polygon with a hole."""
    ell = Polygon([(-4, 1), (-2, 1), (-2, 1.5), (-3.5, 1.5), (-3.5, 3.5), (-4, 3.5)])
    ring = Polygon([(1, 2), (4, 2), (4, 4.5), (1, 4.5)], [[(2, 3), (3, 3), (3, 3.5), (2, 3.5)]])
    return make_world(
        circle("pillar", 2.0, -1.0, 0.4),
        circle("drum", -1.5, -3.0, 0.8),
        box("crate", 3.0, -4.0, 4.0, -2.5),
        Obstacle("ell", ObstacleKind.POLYGON, ell),
        Obstacle("court", ObstacleKind.POLYGON, ring),
        name="mixed",
    )


def exact_ranges(world: World, origin: np.ndarray, angles: np.ndarray, max_range_m: float) -> np.ndarray:
    """Reference ray caster for the tests: analytic circles, exact segments elsewhere."""
    o = np.asarray(origin, dtype=float)
    segs = []
    xmin, ymin, xmax, ymax = world.domain
    rings = [np.array([(xmin, ymin), (xmax, ymin), (xmax, ymax), (xmin, ymax), (xmin, ymin)])]
    circles = []
    for ob in world.obstacles:
        if ob.circle is not None:
            circles.append(ob.circle)
            continue
        polys = [ob.geometry] if ob.geometry.geom_type == "Polygon" else list(ob.geometry.geoms)
        for poly in polys:
            rings.append(np.asarray(poly.exterior.coords))
            rings.extend(np.asarray(h.coords) for h in poly.interiors)
    for ring in rings:
        segs.append(np.column_stack((ring[:-1], ring[1:])))
    s = np.vstack(segs)
    a, b = s[:, :2], s[:, 2:]
    out = np.full(angles.shape[0], np.inf)
    for k, th in enumerate(angles):
        d = np.array([math.cos(th), math.sin(th)])
        e = b - a
        den = d[0] * e[:, 1] - d[1] * e[:, 0]
        w = a - o
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / den
            u = (w[:, 0] * d[1] - w[:, 1] * d[0]) / den
        ok = (np.abs(den) > 1e-15) & (t > 0) & (u >= 0) & (u <= 1)
        best = t[ok].min() if np.any(ok) else np.inf
        for cx, cy, r in circles:
            f = o - (cx, cy)
            bq = f @ d
            disc = bq * bq - (f @ f - r * r)
            if disc >= 0:
                t0 = -bq - math.sqrt(disc)
                if t0 > 0:
                    best = min(best, t0)
        out[k] = best if best <= max_range_m else np.inf
    return out
