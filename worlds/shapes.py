"""Obstacle footprints as shapely polygons, built in metres.

Curved shapes (circles, star-shaped blobs, spiral walls) are turned into polygons whose
distance from the ideal curve is at most :data:`CURVE_TOL_M`. Those polygons are then the
world's true geometry: the ray caster, the validator and the physics scene all use them
(circles are also kept analytically, see :class:`worlds.model.Obstacle`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import shapely
from shapely.geometry import LinearRing, LineString, Polygon
from shapely.validation import explain_validity

CURVE_TOL_M = 5e-4
"""Largest distance, metres, between a curved shape and the polygon standing for it."""

_MIN_CURVE_SAMPLES = 64


def circle_vertex_count(radius_m: float, tol_m: float = CURVE_TOL_M) -> int:
    """Vertices of the inscribed regular polygon whose sagitta ``r (1 - cos(pi/n))`` is
    below ``tol_m``."""
    if radius_m <= tol_m:
        return 8
    half_step = math.acos(1.0 - tol_m / radius_m)
    if half_step == 0.0:  # 1 - tol/r rounds to 1: the same angle, written without the cancellation
        half_step = 2.0 * math.asin(math.sqrt(0.5 * tol_m / radius_m))
    return max(8, math.ceil(math.pi / half_step))


def circle_polygon(cx: float, cy: float, radius_m: float, tol_m: float = CURVE_TOL_M) -> Polygon:
    """Regular polygon inscribed in the circle, vertices counter-clockwise from angle 0."""
    n = circle_vertex_count(radius_m, tol_m)
    t = np.arange(n) * (2.0 * math.pi / n)
    return Polygon(np.column_stack([cx + radius_m * np.cos(t), cy + radius_m * np.sin(t)]))


def box_polygon(cx: float, cy: float, width_m: float, height_m: float, angle: float) -> Polygon:
    """Rectangle of ``width_m`` along its own x axis, rotated by ``angle`` rad about its centre."""
    hw, hh = 0.5 * width_m, 0.5 * height_m
    corners = np.array([[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]])
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    return Polygon(corners @ rot.T + np.array([cx, cy]))


def ring_problem(points: np.ndarray) -> str | None:
    """Why ``points`` ``(n, 2)`` cannot be a simple polygon outline, or None if it can."""
    if len(points) < 3:
        return f"a polygon needs at least 3 points, got {len(points)}"
    ring = LinearRing(points)
    if not ring.is_simple:
        reason = explain_validity(Polygon(points))
        return f"polygon is not simple ({reason})"
    if Polygon(points).area <= 0.0:
        return "polygon has zero area"
    return None


def polygon_from_points(points: np.ndarray) -> Polygon:
    """A counter-clockwise polygon from ``(n, 2)`` points (first point not repeated)."""
    return shapely.geometry.polygon.orient(Polygon(points), sign=1.0)


def wall_polygon(points: np.ndarray, thickness_m: float, closed: bool) -> Polygon:
    """A polyline wall: the polyline thickened by ``thickness_m`` with flat ends and mitred
    corners (so its outline is exactly polygonal)."""
    line = LinearRing(points) if closed else LineString(points)
    geom = line.buffer(
        0.5 * thickness_m, cap_style="flat", join_style="mitre", mitre_limit=10.0
    )
    return shapely.geometry.polygon.orient(geom, sign=1.0)


def _refine_closed_curve(curve: Callable[[np.ndarray], np.ndarray], tol_m: float) -> np.ndarray:
    """Sample a closed curve ``curve(t) -> (k, 2)``, ``t`` in [0, 2 pi), uniformly in ``t``
    with doubling until every chord is within ``tol_m`` of the curve at its mid-parameter."""
    n = _MIN_CURVE_SAMPLES
    while True:
        t = np.arange(n) * (2.0 * np.pi / n)
        pts = curve(t)
        mid = curve(t + np.pi / n)
        a, b = pts, np.roll(pts, -1, axis=0)
        ab = b - a
        cross = np.abs(ab[:, 0] * (mid[:, 1] - a[:, 1]) - ab[:, 1] * (mid[:, 0] - a[:, 0]))
        dev = cross / np.maximum(np.hypot(ab[:, 0], ab[:, 1]), 1e-300)
        if dev.max() <= tol_m or n >= 1 << 16:
            return pts
        n *= 2


def star_radius(t: np.ndarray, radius_m: float, cos_m: Sequence[float], sin_m: Sequence[float]) -> np.ndarray:
    """``r(t) = r0 + sum_k a_k cos(k t) + b_k sin(k t)``, metres, for ``(k,)`` angles."""
    r = np.full_like(t, radius_m, dtype=float)
    for k, a in enumerate(cos_m, start=1):
        r += a * np.cos(k * t)
    for k, b in enumerate(sin_m, start=1):
        r += b * np.sin(k * t)
    return r


def star_min_radius(radius_m: float, cos_m: Sequence[float], sin_m: Sequence[float]) -> tuple[float, float]:
    """Smallest radius of the star (metres) and the angle (rad, unrotated) where it occurs."""
    t = np.linspace(0.0, 2.0 * np.pi, 4096, endpoint=False)
    r = star_radius(t, radius_m, cos_m, sin_m)
    k = int(np.argmin(r))
    return float(r[k]), float(t[k])


def star_polygon(
    cx: float,
    cy: float,
    radius_m: float,
    cos_m: Sequence[float],
    sin_m: Sequence[float],
    angle: float = 0.0,
    tol_m: float = CURVE_TOL_M,
) -> Polygon:
    """A star-shaped blob whose radius about ``(cx, cy)`` is a Fourier series in the polar
    angle (see :func:`star_radius`), rotated by ``angle`` rad. The radius must stay positive
    (the caller checks with :func:`star_min_radius`)."""

    def curve(t: np.ndarray) -> np.ndarray:
        r = star_radius(t, radius_m, cos_m, sin_m)
        return np.column_stack([cx + r * np.cos(t + angle), cy + r * np.sin(t + angle)])

    pts = _refine_closed_curve(curve, 0.5 * tol_m)
    poly = Polygon(pts).simplify(0.5 * tol_m, preserve_topology=True)
    return shapely.geometry.polygon.orient(poly, sign=1.0)


def spiral_centreline(
    cx: float, cy: float, r_inner_m: float, r_outer_m: float, turns: float, angle: float,
    ccw: bool, tol_m: float = CURVE_TOL_M,
) -> np.ndarray:
    """``(k, 2)`` points of the Archimedean spiral ``r = r_in + (r_out - r_in) s / (2 pi turns)``
    for ``s`` in ``[0, 2 pi turns]``, starting at polar angle ``angle``; chord error below
    ``tol_m / 2``."""
    total = 2.0 * math.pi * turns
    # chord sagitta ~ r ds^2 / 8 on the outermost turn bounds the error everywhere
    ds = math.sqrt(4.0 * tol_m / max(r_outer_m, 1e-9))
    n = max(_MIN_CURVE_SAMPLES, math.ceil(total / ds) + 1)
    s = np.linspace(0.0, total, n)
    r = r_inner_m + (r_outer_m - r_inner_m) * s / total
    phi = angle + (s if ccw else -s)
    return np.column_stack([cx + r * np.cos(phi), cy + r * np.sin(phi)])


def spiral_wall(
    cx: float, cy: float, r_inner_m: float, r_outer_m: float, turns: float,
    thickness_m: float, angle: float, ccw: bool, tol_m: float = CURVE_TOL_M,
) -> Polygon:
    """An Archimedean spiral wall of ``thickness_m`` (flat ends). The caller checks that the
    pitch ``(r_out - r_in) / turns`` exceeds the thickness, so that the arms do not touch."""
    line = spiral_centreline(cx, cy, r_inner_m, r_outer_m, turns, angle, ccw, tol_m)
    geom = LineString(line).buffer(0.5 * thickness_m, cap_style="flat", join_style="mitre",
                                   mitre_limit=10.0)
    geom = geom.simplify(0.5 * tol_m, preserve_topology=True)
    return shapely.geometry.polygon.orient(geom, sign=1.0)
