"""Target finding (Section 3.3.4) and the known-environment optimal path (Fig. 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import worlds

from planning import DecisionKind, HorizonConfig, TargetFinder, drive, optimal_sight_path
from planning.grid_path import GRID_LENGTH_FACTOR, polyline_length
from planning.grid_visibility import segment_clear
from tests.planning.conftest import (
    FAST_VIS,
    Scene,
    free_start,
    random_convex_scene,
    world_occupancy,
    world_sensor,
    world_starts,
)

LAM = 0.15


def _scene_occupancy(scene: Scene, res: float) -> np.ndarray:
    xmin, ymin, xmax, ymax = scene.domain
    xs = xmin + (np.arange(int(round((xmax - xmin) / res))) + 0.5) * res
    ys = ymin + (np.arange(int(round((ymax - ymin) / res))) + 0.5) * res
    xx, yy = np.meshgrid(xs, ys)
    return scene.inside(np.column_stack((xx.ravel(), yy.ravel()))).reshape(xx.shape)


def test_optimal_sight_path_around_one_disc_matches_geometry():
    # target at (1.5, 0) behind a disc of radius 0.5 at the origin; start at (-1.5, 0) lies in
    # the shadow, whose edges are the tangents from the target: the nearest point that sees
    # the target is the foot of the perpendicular, at distance 3 sin(asin(1/3)) = 1.
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    res = 0.02
    occ = _scene_occupancy(scene, res)
    sp = optimal_sight_path(occ, scene.domain, res, np.array([-1.5, 0.0]), np.array([1.5, 0.0]))
    assert sp.length_m == pytest.approx(1.0, abs=sp.error_bound_m + 2 * res)
    assert sp.error_bound_m == pytest.approx((GRID_LENGTH_FACTOR[16] - 1) * sp.length_m + 2 * math.sqrt(2) * res)
    end = sp.path[-1]
    assert segment_clear(occ, scene.domain, res, end, np.array([1.5, 0.0]))
    for a, b in zip(sp.path[:-1], sp.path[1:]):
        assert segment_clear(occ, scene.domain, res, a, b)


def test_optimal_path_is_empty_when_the_target_is_in_sight():
    scene = Scene(discs=[(0.0, 1.0, 0.3)])
    occ = _scene_occupancy(scene, 0.05)
    sp = optimal_sight_path(occ, scene.domain, 0.05, np.array([-1.0, -1.0]), np.array([1.0, -1.0]))
    assert sp.length_m == 0.0 and sp.path.shape == (1, 2)


def test_optimal_path_rejects_a_start_inside_an_obstacle():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    occ = _scene_occupancy(scene, 0.05)
    with pytest.raises(ValueError, match="obstacle"):
        optimal_sight_path(occ, scene.domain, 0.05, np.array([0.0, 0.0]), np.array([1.5, 0.0]))


@pytest.mark.parametrize("march", [False, True])
def test_fig9_target_is_visible_at_the_end(march):
    w = worlds.load_world("fig9")
    target = np.array(w.target)
    p = TargetFinder(1, HorizonConfig(bounds=w.domain, resolution_m=0.1, buffer_m=LAM, visibility=FAST_VIS),
                     np.random.default_rng(0), target=target, march=march)
    res = drive(p, world_sensor(w), world_starts(w))
    assert res.finished and p.target_visible()
    last = res.paths[0][-1]
    # truth: nothing blocks the line of sight from the final position to the target
    occ = world_occupancy(w, 0.01)
    assert segment_clear(occ, w.domain, 0.01, last, target)
    if march:
        assert res.decisions[-1].kind is DecisionKind.TARGET
        assert np.hypot(*(last - target)) < np.hypot(*(res.paths[0][-2] - target))
    # the known-environment optimum (same clearance) is no longer than the found path
    length = polyline_length(res.paths[0][:-1] if march else res.paths[0])
    sp = optimal_sight_path(world_occupancy(w, 0.02), w.domain, 0.02, res.paths[0][0], target, clearance_m=LAM)
    assert sp.length_m <= length + sp.error_bound_m


def test_target_visible_at_the_end_of_every_random_run():
    for seed in range(12):
        rng = np.random.default_rng(100 + seed)
        scene = random_convex_scene(rng, 5, polygons=False)
        start = free_start(scene, rng, 0.25)
        target = free_start(scene, rng, 0.1)[:2]
        p = TargetFinder(1, HorizonConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM,
                                          visibility=FAST_VIS, step_cap=60),
                         np.random.default_rng(seed), target=target)
        res = drive(p, scene.sensor(360), [start])
        assert res.finished and p.target_visible(), seed
        last = res.paths[0][-1]
        occ = _scene_occupancy(scene, 0.01)
        assert segment_clear(occ, scene.domain, 0.01, last, target), seed
        sp = optimal_sight_path(_scene_occupancy(scene, 0.02), scene.domain, 0.02, start[:2], target,
                                clearance_m=LAM)
        assert sp.length_m <= polyline_length(res.paths[0]) + sp.error_bound_m, seed
