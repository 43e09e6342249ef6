"""Triangle meshes of extruded obstacle footprints (pure numpy and shapely, no pybullet).

Every static obstacle becomes a vertical prism over its footprint: the side walls are
quads (two triangles) along every ring, exterior and holes alike, and the optional caps are
a constrained Delaunay triangulation of the footprint, so non-convex polygons and polygons
with holes (terrain contours) keep their true shape. A ray in the horizontal plane between
bottom and top only ever meets the side walls, which lie exactly on the footprint's boundary.

Circles are the one place where the mesh is not the true geometry: a circle of radius
``r`` becomes a regular ``n``-gon whose vertices sit at radius ``R = 2 r / (1 + cos(pi/n))``
so that the radial error is balanced (vertices ``+e`` outside, edge midpoints ``-e``
inside) with ``e = R (1 - cos(pi/n)) / 2``; ``n`` is the smallest count that keeps ``e``
within the requested tolerance. A beam meeting the surface at incidence ``alpha`` from the
normal then reads within ``e / cos(alpha)`` of the exact circle.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

MIN_CIRCLE_SIDES = 12
MAX_CIRCLE_SIDES = 1024


def circle_sides(radius_m: float, tolerance_m: float) -> int:
    """Smallest regular-polygon side count whose balanced radial error is within tolerance.

    Parameters
    ----------
    radius_m : float
        Circle radius, metres (> 0).
    tolerance_m : float
        Largest allowed radial deviation, metres (> 0).

    Returns
    -------
    int
        Side count in ``[MIN_CIRCLE_SIDES, MAX_CIRCLE_SIDES]``.
    """
    if not radius_m > 0:
        raise ValueError(f"circle radius must be > 0 m, got {radius_m!r}")
    if not tolerance_m > 0:
        raise ValueError(f"circle tolerance must be > 0 m, got {tolerance_m!r}")
    # Balanced error e = r (1 - c) / (1 + c) with c = cos(pi / n); solve e <= tol for n.
    ratio = tolerance_m / radius_m
    c = (1.0 - ratio) / (1.0 + ratio)
    if c <= -1.0 or c >= 1.0:
        return MIN_CIRCLE_SIDES
    n = math.ceil(math.pi / math.acos(c))
    return int(min(max(n, MIN_CIRCLE_SIDES), MAX_CIRCLE_SIDES))


def circle_polygon(cx: float, cy: float, radius_m: float, tolerance_m: float) -> Polygon:
    """The balanced regular polygon standing in for a circle (see the module docstring)."""
    n = circle_sides(radius_m, tolerance_m)
    outer = 2.0 * radius_m / (1.0 + math.cos(math.pi / n))
    phi = np.arange(n) * (2.0 * math.pi / n)
    return Polygon(np.column_stack((cx + outer * np.cos(phi), cy + outer * np.sin(phi))))


def _polygons(geometry: BaseGeometry) -> list[Polygon]:
    if isinstance(geometry, Polygon):
        return [] if geometry.is_empty else [geometry]
    if isinstance(geometry, MultiPolygon):
        return [g for g in geometry.geoms if not g.is_empty]
    if hasattr(geometry, "geoms"):
        out: list[Polygon] = []
        for g in geometry.geoms:
            out.extend(_polygons(g))
        return out
    raise ValueError(f"cannot extrude a {geometry.geom_type}: obstacles must be polygons")


def prism(geometry: BaseGeometry, z0_m: float, z1_m: float, *, caps: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Extrude a polygonal footprint into a vertical prism.

    Parameters
    ----------
    geometry : shapely Polygon or MultiPolygon
        Footprint in metres; holes allowed.
    z0_m, z1_m : float
        Bottom and top heights, metres, ``z0_m < z1_m``.
    caps : bool
        Close the prism with bottom and top faces. The scene leaves them out: horizontal
        beams and robots on the ground only ever meet the side walls, and a smaller mesh
        ray-casts faster.

    Returns
    -------
    vertices : (k, 3) float64, metres
    indices : (3 m,) int32
        Triangle vertex indices, three per triangle. Winding is not consistent (pybullet's
        concave meshes are hit from both sides).
    """
    if not z1_m > z0_m:
        raise ValueError(f"prism needs z1_m > z0_m, got {z0_m!r}..{z1_m!r}")
    verts: list[np.ndarray] = []
    tris: list[np.ndarray] = []
    count = 0
    for poly in _polygons(geometry):
        poly = shapely.orient_polygons(poly) if hasattr(shapely, "orient_polygons") else poly
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords, dtype=float)[:-1]
            k = xy.shape[0]
            if k < 3:
                continue
            bottom = np.column_stack((xy, np.full(k, z0_m)))
            top = np.column_stack((xy, np.full(k, z1_m)))
            verts.append(np.vstack((bottom, top)))
            i = np.arange(k)
            j = (i + 1) % k
            quads = np.column_stack((i, j, k + j, i, k + j, k + i)).reshape(-1, 3)
            tris.append(quads + count)
            count += 2 * k
        if not caps:
            continue
        cap = shapely.constrained_delaunay_triangles(poly)
        for tri in cap.geoms:
            xy = np.asarray(tri.exterior.coords, dtype=float)[:3]
            verts.append(np.column_stack((xy, np.full(3, z0_m))))
            verts.append(np.column_stack((xy, np.full(3, z1_m))))
            tris.append(np.array([[count, count + 1, count + 2], [count + 3, count + 4, count + 5]]))
            count += 6
    if not verts:
        raise ValueError("prism: the footprint is empty")
    return np.vstack(verts), np.vstack(tris).astype(np.int32).ravel()


def merge(parts: Iterable[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate ``(vertices, indices)`` meshes into one, re-basing the indices."""
    verts: list[np.ndarray] = []
    idx: list[np.ndarray] = []
    offset = 0
    for v, i in parts:
        verts.append(v)
        idx.append(i + offset)
        offset += v.shape[0]
    if not verts:
        raise ValueError("merge: no meshes given")
    return np.vstack(verts), np.concatenate(idx).astype(np.int32)


def box_footprint(cx: float, cy: float, yaw: float, length_m: float, width_m: float) -> Polygon:
    """The rectangle of a body of ``length_m`` x ``width_m`` centred at ``(cx, cy)``, rotated by ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = 0.5 * length_m, 0.5 * width_m
    corners = [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw)]
    return Polygon([(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners])
