"""occupancy_grid: the true obstacles on a grid."""

from __future__ import annotations

import math

import pytest

import worlds


def test_a_disc_covers_its_area_and_the_grid_its_domain() -> None:
    world = worlds.load_world("fig10")
    res = 0.02
    occ, bounds = worlds.occupancy_grid(world, res)
    assert bounds[:2] == world.domain[:2]
    assert occ.shape == (round(world.height_m / res), round(world.width_m / res))
    area = sum(math.pi * o.circle[2] ** 2 for o in world.obstacles)
    assert occ.sum() * res * res == pytest.approx(area, rel=0.02)
    # row 0 is at ymin: the cell holding each disc's centre is occupied
    for o in world.obstacles:
        cx, cy, _ = o.circle
        assert occ[int((cy - bounds[1]) / res), int((cx - bounds[0]) / res)]


def test_bad_resolution_is_refused() -> None:
    with pytest.raises(ValueError, match="resolution_m"):
        worlds.occupancy_grid(worlds.load_world("fig10"), 0.0)
    with pytest.raises(ValueError, match="resolution_m"):
        worlds.occupancy_grid(worlds.load_world("fig10"), float("nan"))
