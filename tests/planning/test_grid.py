"""Grid search, ray-march kernel against its plain-Python twin, and the Planner protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning import (
    BaselineConfig,
    FrontierPlanner,
    HorizonConfig,
    HorizonPlanner,
    Planner,
    RandomWalkPlanner,
    TargetFinder,
)
from planning.grid_path import GRID_LENGTH_FACTOR, distances_from, polyline_length, shortcut, walk_back
from planning.grid_visibility import march_kernel, march_ranges


@pytest.mark.parametrize("connectivity", [8, 16])
def test_dijkstra_length_within_the_documented_factor(connectivity):
    mask = np.ones((60, 60), bool)
    res = 0.1
    dist, pred = distances_from(mask, (0, 0), res, connectivity)
    ii, jj = np.mgrid[0:60, 0:60]
    euclid = np.hypot(ii, jj) * res
    ratio = dist[1:, 1:] / euclid[1:, 1:]
    assert ratio.min() >= 1 - 1e-12
    assert ratio.max() <= GRID_LENGTH_FACTOR[connectivity] + 1e-9
    # the worst case is attained (the bound is tight)
    assert ratio.max() >= GRID_LENGTH_FACTOR[connectivity] - 0.02
    cells = walk_back(pred, (59, 30))
    assert tuple(cells[0]) == (0, 0) and tuple(cells[-1]) == (59, 30)


def test_dijkstra_respects_walls_and_corners():
    mask = np.ones((5, 5), bool)
    mask[1:, 2] = False  # a wall with a gap at the top row only
    dist, _ = distances_from(mask, (4, 0), 1.0, 8)
    assert math.isfinite(dist[4, 4])
    assert dist[4, 4] >= 4 + 2 * math.sqrt(2) - 1e-9  # up, across the gap, down
    mask[0, 2] = False
    dist, _ = distances_from(mask, (4, 0), 1.0, 16)
    assert not math.isfinite(dist[4, 4])


def test_shortcut_never_longer():
    pts = np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0]], float)
    out = shortcut(pts, lambda a, b: True)
    assert np.array_equal(out, pts[[0, -1]])
    blocked = shortcut(pts, lambda a, b: np.hypot(*(b - a)) < 1.5)
    assert polyline_length(blocked) <= polyline_length(pts)
    assert np.array_equal(blocked, pts)


def test_march_kernel_matches_plain_python():
    rng = np.random.default_rng(0)
    occ = rng.random((30, 40)) < 0.08
    angles = rng.uniform(-math.pi, math.pi, 50)
    args = (occ, -2.0, -1.5, 0.1, 0.3, 0.2, angles, 0.025, 5.0)
    assert np.allclose(march_kernel(*args), march_kernel.py_func(*args))


def test_march_ranges_to_a_wall():
    occ = np.zeros((20, 20), bool)
    occ[:, 15] = True  # cells x in [0.5, 0.6) for bounds starting at -1
    r = march_ranges(occ, (-1.0, -1.0, 1.0, 1.0), 0.1, np.array([0.0, 0.0]), np.array([0.0, math.pi / 4]))
    assert r[0] == pytest.approx(0.5, abs=0.025 + 1e-9)
    assert r[1] == pytest.approx(0.5 * math.sqrt(2), abs=0.05)


def test_every_planner_satisfies_the_protocol():
    b = (-2.0, -2.0, 2.0, 2.0)
    rng = np.random.default_rng(0)
    hc = HorizonConfig(bounds=b)
    bc = BaselineConfig(bounds=b)
    for planner in (HorizonPlanner(2, hc, rng), RandomWalkPlanner(1, bc, rng),
                    FrontierPlanner(1, bc, rng), TargetFinder(1, hc, rng, target=np.zeros(2))):
        assert isinstance(planner, Planner)
        assert planner.steps == {r: 0 for r in range(planner.n_robots)}
        assert not planner.done  # nothing observed yet
        assert planner.next_targets({0}) == {}
    with pytest.raises(ValueError, match="robot index"):
        HorizonPlanner(1, hc, rng).remove_robot(3)
    with pytest.raises(ValueError, match="HorizonConfig"):
        HorizonPlanner(1, bc, rng)  # type: ignore[arg-type]
