"""The Fig. 5 generator and the random world generator."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely

import worlds
from worlds.generate import FIG5_MIN_GAP_M


def _dent_depth(poly) -> float:
    """How far the outline lies inside its convex hull at the deepest point, metres."""
    return poly.boundary.hausdorff_distance(poly.convex_hull.boundary)


def _check_layout(w, count, gap):
    assert len(w.obstacles) == count
    geoms = [o.geometry for o in w.obstacles]
    for a, b in itertools.combinations(geoms, 2):
        assert a.distance(b) >= gap - 1e-12
    walls = w.domain_polygon().exterior
    for g in geoms:
        assert w.domain_polygon().contains(g)
        assert g.distance(walls) >= gap - 1e-12


def test_fig5_twelve_disjoint_nonconvex_objects_for_100_seeds():
    for seed in range(100):
        w = worlds.fig5_world(seed)
        _check_layout(w, 12, FIG5_MIN_GAP_M)
        for ob in w.obstacles:
            assert ob.kind is worlds.ObstacleKind.STAR
            assert _dent_depth(ob.geometry) >= 0.02  # a real dent, metres
        start = shapely.Point(w.starts[0].x, w.starts[0].y)
        assert min(g.distance(start) for g in (o.geometry for o in w.obstacles)) >= 0.3


def test_fig5_seeded_and_bit_identical():
    a, b, c = worlds.fig5_world(7), worlds.fig5_world(7), worlds.fig5_world(8)
    coords = lambda w: np.concatenate([shapely.get_coordinates(o.geometry) for o in w.obstacles])
    assert np.array_equal(coords(a), coords(b)) and a.starts == b.starts
    assert coords(a).shape != coords(c).shape or not np.array_equal(coords(a), coords(c))


def test_fig5_library_file_is_the_generator():
    w = worlds.load_world("fig5")
    g = worlds.fig5_world(1)
    assert w.starts == g.starts
    for a, b in zip(w.obstacles, g.obstacles, strict=True):
        assert a.geometry.equals_exact(b.geometry, 0.0)


def test_random_world_parameters():
    rng = np.random.default_rng(3)
    w = worlds.random_world(rng, count=6, size_range_m=(0.4, 0.6), nonconvexity=0.8,
                            min_gap_m=0.6, domain=(0.0, 0.0, 5.0, 4.0), lobes=(2, 3), n_starts=3)
    _check_layout(w, 6, 0.6)
    assert len(w.starts) == 3 and w.disjoint
    for ob in w.obstacles:
        assert _dent_depth(ob.geometry) >= 0.008
        x0, y0, x1, y1 = ob.geometry.bounds
        assert 0.3 < max(x1 - x0, y1 - y0) < 0.6 * 1.3


def test_random_world_nonconvexity_zero_is_convex():
    rng = np.random.default_rng(0)
    w = worlds.random_world(rng, count=4, size_range_m=(0.5, 0.5), nonconvexity=0.0,
                            min_gap_m=0.5, domain=(-2, -2, 2, 2))
    for ob in w.obstacles:
        assert _dent_depth(ob.geometry) < 2e-3


def test_random_world_too_crowded_is_refused():
    with pytest.raises(ValueError, match="could not place 3 objects"):
        worlds.random_world(np.random.default_rng(0), count=3, size_range_m=(0.5, 0.6),
                            nonconvexity=0.5, min_gap_m=0.5, domain=(0, 0, 1.6, 1.6))
