"""What is left to see (planning.work_left), and planners that end only when nothing
reachable is left."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import VisibilityConfig, visibility
from planning import BaselineConfig, ExploredMap, FrontierPlanner, HorizonConfig, HorizonPlanner, drive
from planning.work_left import WorkTracker, find_work, frontier_mask
from tests.planning.conftest import FAST_VIS, Scene, coverage, free_start, random_convex_scene

LAM = 0.15


def _wall_with_gap(gap: float) -> Scene:
    """A wall at x = 0 across the arena with one opening of width ``gap`` around y = 0, and
    a disc in the right-hand room whose far side only shows from inside that room."""
    h = 0.05
    lower = np.array([[-h, -2.0], [h, -2.0], [h, -gap / 2], [-h, -gap / 2]])
    upper = np.array([[-h, gap / 2], [h, gap / 2], [h, 2.0], [-h, 2.0]])
    return Scene(discs=[(1.2, 1.1, 0.3)], polygons=[lower, upper])


def _horizon(scene: Scene, cap: int = 60) -> HorizonPlanner:
    cfg = HorizonConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=cap,
                        visibility=FAST_VIS)
    return HorizonPlanner(1, cfg, np.random.default_rng(0))


def test_a_scan_leaves_the_shadow_of_a_disc_as_work_and_seals_its_inside():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    m = ExploredMap(scene.domain, 0.05)
    origin = np.array([-1.5, 0.0])
    m.add(visibility(scene.sensor(720)(0, np.array([*origin, 0.0])), VisibilityConfig(n_bins=720)))
    work = find_work(m, origin[None, :], lam=LAM, seal_m=0.1, range_m=math.inf)
    assert len(work.items) >= 1 and work.reachable
    cells = np.vstack([i.cells for i in work.items])
    centres = m.centre_of(cells)
    # every frontier cell lies on the shadow's edges: the two tangent rays past the disc
    d = centres - origin
    bearing = np.abs(np.arctan2(d[:, 1], d[:, 0]))
    tangent = math.asin(0.5 / 1.5)
    beyond = np.hypot(*d.T) * np.abs(np.sin(bearing - tangent))
    assert np.all(beyond <= 2.5 * m.resolution_m)
    # none on the face the scan saw (a cell may straddle the disc where the rays leave it)
    assert np.all(np.hypot(*centres.T) >= 0.5 - 0.75 * m.resolution_m)
    # the frontier runs along both rays, from the disc to the wall behind it
    assert work.frontier_m() > 2.0


def test_the_tracker_tries_aimed_cells_once_the_robot_has_observed():
    t = WorkTracker((4, 4))
    t.aimed(0, np.array([[1, 2], [3, 3]]))
    assert not t.tried.any() and 0 in t.aimed_cells()
    t.observed(1)  # another robot: nothing
    assert not t.tried.any()
    t.observed(0)
    assert t.tried[1, 2] and t.tried[3, 3] and t.tried.sum() == 2
    t.aimed(1, np.array([[0, 0]]))
    t.forget(1)
    t.observed(1)
    assert not t.tried[0, 0]


def test_tried_cells_are_no_frontier():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    m = ExploredMap(scene.domain, 0.1)
    m.add(visibility(scene.sensor(360)(0, np.array([-1.5, 0.0, 0.0])), FAST_VIS))
    front, _ = frontier_mask(m, 0.15)
    assert front.any()
    assert not frontier_mask(m, 0.15, tried=front)[0].any()


def test_a_corridor_the_body_fits_through_is_explored():
    scene = _wall_with_gap(0.7)
    p = _horizon(scene)
    res = drive(p, scene.sensor(360), [(-1.4, -1.2, 0.0)])
    assert res.finished and p.done_reason == "finished"
    assert not p.work_left().items
    assert coverage(scene, p.explored_map, tol=0.03) >= 0.97
    assert any(pt[0] > 0.2 for pt in res.paths[0])  # it went through


def test_a_corridor_too_narrow_ends_unreachable_and_names_the_room_behind():
    scene = _wall_with_gap(0.22)  # narrower than two buffers: the body cannot pass
    p = _horizon(scene, cap=80)
    res = drive(p, scene.sensor(360), [(-1.4, -1.2, 0.0)])
    assert res.finished and p.done_reason == "unreachable"
    work = p.work_left()
    assert work.items and not work.reachable
    assert all(item.centre[0] > -0.2 for item in work.unreachable)  # beyond the wall
    assert all(pt[0] < 0.0 for pt in res.paths[0])
    assert "unreachable" in work.describe()


@pytest.mark.parametrize("seed", [3, 11, 17])
def test_done_is_never_said_while_reachable_work_is_left(seed):
    """A property over generated worlds: every DONE decision is made with no work on the
    map that the robot could get to see, and the run ends finished or unreachable."""
    rng = np.random.default_rng(seed)
    scene = random_convex_scene(rng, count=4, gap=2 * LAM + 0.15)
    start = free_start(scene, rng, LAM + 0.05)
    p = _horizon(scene, cap=60)

    def check(decision, pose):
        if not decision.moves:
            assert not p.work_left().reachable, decision.reason

    res = drive(p, scene.sensor(360), [tuple(start)], on_decision=check)
    assert res.finished and p.done_reason in ("finished", "unreachable")
    if p.done_reason == "finished":
        assert coverage(scene, p.explored_map, tol=0.03) >= 0.95


def test_algorithm_1_as_printed_stops_with_its_list_and_says_work_was_left():
    scene = _wall_with_gap(0.7)
    cfg = HorizonConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=60,
                        visibility=FAST_VIS, stop="horizons")
    p = HorizonPlanner(1, cfg, np.random.default_rng(0))
    res = drive(p, scene.sensor(360), [(-1.4, -1.2, 0.0)])
    assert res.finished
    explored = _horizon(scene)
    drive(explored, scene.sensor(360), [(-1.4, -1.2, 0.0)])
    # as printed it never takes a frontier step; where it stops early it says so
    assert all(d.kind.value != "frontier" for d in res.decisions)
    assert p.done_reason in ("finished", "horizon list empty")
    if p.done_reason == "horizon list empty":
        assert p.work_left().reachable
    assert sum(p.steps.values()) <= sum(explored.steps.values())


def test_the_frontier_baseline_stops_only_without_reachable_work():
    scene = _wall_with_gap(0.7)
    cfg = BaselineConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=60, visibility=FAST_VIS)
    p = FrontierPlanner(1, cfg, np.random.default_rng(0))
    res = drive(p, scene.sensor(360), [(-1.4, -1.2, 0.0)])
    assert res.finished and p.done_reason == "finished"
    assert coverage(scene, p.explored_map, tol=0.03) >= 0.97
