"""The bucketed point-to-segment distance against shapely's, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import worlds
from fleet import metrics
from worlds.segment_distance import SegmentDistance, _point_segment


def _shapely_distance(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    lines = shapely.multilinestrings(shapely.linestrings(np.stack([a, b], axis=1)))
    return np.asarray(shapely.distance(shapely.points(points), lines), dtype=float)


@pytest.mark.parametrize("name", ["fig4b", "fig4c", "fig7", "fig11", "platform", "fig5@3"])
def test_world_boundary_distance_is_shapelys(name):
    world = worlds.fig5_world(3) if name == "fig5@3" else worlds.load_world(name)
    rng = np.random.default_rng(5)
    samples = metrics.boundary_samples(world)
    x0, y0, x1, y1 = world.domain
    # near the boundary (a map's points), anywhere in the arena, and outside it
    points = np.vstack([samples + rng.normal(0.0, 0.02, samples.shape),
                        rng.uniform([x0 - 2, y0 - 2], [x1 + 2, y1 + 2], (1500, 2))])
    expected = np.asarray(shapely.distance(shapely.points(points), metrics.true_boundary(world)))
    assert np.array_equal(metrics.boundary_distance(world, points), expected)


def test_random_segments_far_points_and_degenerate_ones():
    rng = np.random.default_rng(11)
    a = rng.uniform(-3.0, 3.0, (300, 2))
    b = a + rng.normal(0.0, 0.3, (300, 2))
    b[::17] = a[::17]  # points as segments
    b[5] = a[5] + [4.0, 0.0]  # one long one across many cells
    points = np.vstack([rng.uniform(-6.0, 6.0, (3000, 2)), a[:50], [[100.0, -40.0]]])
    got = SegmentDistance(a, b)(points)
    assert np.array_equal(got, _shapely_distance(a, b, points))
    assert got[3000:3050].max() == 0.0  # a segment's own end is on it


def test_one_segment_and_none():
    d = SegmentDistance(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]))
    got = d(np.array([[0.5, 2.0], [-3.0, -4.0], [2.0, 0.0], [0.25, 0.0]]))
    assert np.allclose(got, [2.0, 5.0, 1.0, 0.0], rtol=0, atol=1e-15)
    empty = SegmentDistance(np.zeros((0, 2)), np.zeros((0, 2)))
    assert np.all(np.isinf(empty(np.zeros((3, 2)))))
    assert d(np.zeros((0, 2))).shape == (0,)
    with pytest.raises(ValueError, match="shape"):
        SegmentDistance(np.zeros((2, 2)), np.zeros((3, 2)))


def test_python_twin_is_the_formula():
    f = _point_segment.py_func
    assert f(0.0, 1.0, -1.0, 0.0, 1.0, 0.0) == 1.0  # perpendicular
    assert f(3.0, 4.0, -1.0, 0.0, 0.0, 0.0) == 5.0  # past the end
    assert f(1.0, 1.0, 0.0, 0.0, 0.0, 0.0) == math.sqrt(2.0)  # a point
