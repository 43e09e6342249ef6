"""Curved shapes become polygons within a millimetre of the ideal curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from worlds import shapes


def _max_gap(poly, ideal: np.ndarray) -> float:
    """Largest distance from ideal curve points to the polygon outline, metres."""
    return float(np.max(shapely.distance(shapely.points(ideal), poly.exterior)))


@pytest.mark.parametrize("r", [0.05, 0.2, 0.6, 1.5])
def test_circle_within_tolerance(r):
    poly = shapes.circle_polygon(1.0, -2.0, r)
    t = np.linspace(0, 2 * math.pi, 5000)
    ideal = np.column_stack([1.0 + r * np.cos(t), -2.0 + r * np.sin(t)])
    assert _max_gap(poly, ideal) <= shapes.CURVE_TOL_M + 1e-12
    assert len(poly.exterior.coords) - 1 == shapes.circle_vertex_count(r)
    assert len(poly.exterior.coords) < 200  # not absurdly many


def test_star_within_tolerance():
    r0, a, b = 0.5, [0.0, 0.08, 0.06], [0.03]
    poly = shapes.star_polygon(0.2, 0.1, r0, a, b, angle=0.4)
    t = np.linspace(0, 2 * math.pi, 20000)
    r = shapes.star_radius(t, r0, a, b)
    ideal = np.column_stack([0.2 + r * np.cos(t + 0.4), 0.1 + r * np.sin(t + 0.4)])
    assert _max_gap(poly, ideal) <= shapes.CURVE_TOL_M
    assert poly.exterior.is_ccw and poly.is_valid
    assert len(poly.exterior.coords) < 400


def test_star_min_radius():
    rmin, t = shapes.star_min_radius(0.2, [0.0, 0.25], [])
    assert rmin == pytest.approx(-0.05, abs=1e-6) and t == pytest.approx(math.pi / 2, abs=1e-2)


def test_spiral_within_tolerance():
    poly = shapes.spiral_wall(0.0, 0.0, 0.2, 1.0, 1.25, 0.06, 0.0, True)
    line = shapes.spiral_centreline(0.0, 0.0, 0.2, 1.0, 1.25, 0.0, True, tol_m=1e-6)
    # the true wall's two sides lie 0.03 m either side of the centre line
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))])
    inner = line[(arc > 0.1) & (arc < arc[-1] - 0.1)]  # away from the flat end caps
    d = shapely.distance(shapely.points(inner), poly.exterior)
    assert np.all(np.abs(d - 0.03) <= shapes.CURVE_TOL_M)
    assert poly.is_valid and len(poly.exterior.coords) < 1500


def test_box_and_wall_exact():
    box = shapes.box_polygon(1.0, 1.0, 2.0, 1.0, math.pi / 2)
    assert box.bounds == pytest.approx((0.5, 0.0, 1.5, 2.0), abs=1e-12)
    wall = shapes.wall_polygon(np.array([[0.0, 0.0], [2.0, 0.0]]), 0.2, closed=False)
    assert wall.bounds == pytest.approx((0.0, -0.1, 2.0, 0.1), abs=1e-12)
    ring = shapes.wall_polygon(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), 0.1, closed=True)
    assert len(ring.interiors) == 1 and ring.area == pytest.approx(1.1 ** 2 - 0.9 ** 2, abs=1e-12)


def test_ring_problem():
    assert "not simple" in shapes.ring_problem(np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float))
    assert "at least 3" in shapes.ring_problem(np.array([[0, 0], [1, 1]], float))
    assert shapes.ring_problem(np.array([[0, 0], [2, 0], [2, 2], [1, 0.5], [0, 2]], float)) is None
