"""Teammates' bodies block beams (as in the physics scene) but are no boundary of the world.

The rule of :mod:`planning.teammates`: returns within the body radius of where a teammate may
have stood during the scan leave the map's boundary; horizons on them hide nothing.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree
import worlds

from perception import Scan, visibility
from planning import DecisionKind, ExploredMap, HorizonConfig, HorizonPlanner, TeammateBodies, drive
from planning.teammates import near_route
from tests.planning.conftest import (
    FAST_VIS,
    Scene,
    world_boundary_samples,
    world_starts,
)

BODY_R = 0.15  # a teammate's chassis as the sensor sees it, metres
LAM = 0.2  # the body radius of the rule: footprint 0.15 + clearance margin 0.05
ANGLES = np.linspace(-math.pi, math.pi, 720, endpoint=False)
COVER_TOL = math.radians(1.0) * math.hypot(4.0, 4.0)


def _scan(scene: Scene, pose) -> Scan:
    pose = np.asarray(pose, dtype=float)
    return Scan(angles=ANGLES, ranges=scene.cast(pose[:2], ANGLES + pose[2]), pose=pose)


def _vis(scene: Scene, pose):
    return visibility(_scan(scene, pose), FAST_VIS)


def _near(points: np.ndarray, centre, radius: float) -> int:
    return int(np.sum(np.hypot(*(np.asarray(points) - np.asarray(centre)).T) <= radius))


def test_near_route_is_the_capsule_of_the_polyline() -> None:
    route = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    pts = np.array([[0.5, 0.19], [0.5, 0.21], [1.19, 0.5], [-0.1, 0.1], [-0.21, 0.0], [1.0, 1.21]])
    assert near_route(pts, route, 0.2).tolist() == [True, False, True, True, False, False]
    assert near_route(pts, route[:1], 0.2).tolist() == [False, False, False, True, False, False]


def test_body_returns_leave_the_boundary_in_either_order() -> None:
    mate = np.array([0.0, 0.0])
    obstacle = (0.0, 1.2, 0.3)
    seen_by_0 = Scene(discs=[(*mate, BODY_R), obstacle])
    seen_by_1 = Scene(discs=[obstacle, (-1.0, 0.0, BODY_R)])
    maps = []
    for order in ((0, 1), (1, 0)):
        emap = ExploredMap((-2.0, -2.0, 2.0, 2.0), 0.05)
        bodies = TeammateBodies(emap, 2, LAM)
        views = {0: _vis(seen_by_0, (-1.0, 0.0, 0.0)), 1: _vis(seen_by_1, (*mate, 0.0))}
        for r in order:
            bodies.observed(r, views[r])
        maps.append((emap, bodies, views))
    for emap, bodies, views in maps:
        index0 = bodies.index_of(views[0])
        raw = emap.raw_boundary_of(index0)
        assert _near(raw, mate, BODY_R + 0.01) >= 10  # robot 0 saw its teammate's chassis
        assert _near(emap.boundary_of(index0), mate, LAM) == 0
        # every other return of robot 0 stays: the obstacle and the walls
        assert len(emap.boundary_of(index0)) == len(raw) - _near(raw, mate, LAM)
        # and so do every return of robot 1, whose teammate stands far from its obstacle
        index1 = bodies.index_of(views[1])
        assert len(emap.boundary_of(index1)) == len(emap.raw_boundary_of(index1)) - _near(
            emap.raw_boundary_of(index1), (-1.0, 0.0), LAM)
        assert not emap.occupied_mask[tuple(emap.cell_of(mate[None, :])[0])]
        # the visibility keeps the body's shadow: the wall behind it is not seen from robot 0
        behind = np.array([[1.99, 0.0]])
        assert emap.xi(behind, exclude=index1)[0] < 0
    # the same boundary either way: one representative per fine cell (the first point that
    # fell in it, so the two orders may pick different points of the same 1 cm cell)
    a, b = (m[0].boundary_points() for m in maps)
    assert a.shape == b.shape
    tol = maps[0][0].dedup_m * np.sqrt(2.0)
    assert cKDTree(a).query(b)[0].max() <= tol and cKDTree(b).query(a)[0].max() <= tol


def test_a_teammate_on_its_way_is_masked_along_its_route_then_only_where_it_rests() -> None:
    start, goal, rest = np.array([0.0, -1.0]), np.array([0.0, 1.0]), np.array([0.1, 0.8])
    mid = 0.5 * (start + goal)
    emap = ExploredMap((-2.0, -2.0, 2.0, 2.0), 0.05)
    bodies = TeammateBodies(emap, 2, LAM)
    bodies.observed(1, _vis(Scene(), (*start, 0.0)))
    bodies.observed(0, _vis(Scene(discs=[(*start, BODY_R)]), (-1.0, 0.0, 0.0)))
    bodies.commanded(1, goal[None, :])
    # robot 0 scans while robot 1 drives: its chassis anywhere on the route is masked
    during = _vis(Scene(discs=[(*mid, BODY_R)]), (-1.0, 0.5, 0.0))
    bodies.observed(0, during)
    i_during = bodies.index_of(during)
    assert _near(emap.raw_boundary_of(i_during), mid, BODY_R + 0.01) >= 10
    assert _near(emap.boundary_of(i_during), mid, LAM) == 0
    # robot 1 comes to rest short of its goal: its rest point is masked in that scan too
    raw = emap.raw_boundary_of(i_during)
    bodies.observed(1, _vis(Scene(), (*rest, 0.0)))
    assert len(emap.boundary_of(i_during)) == len(raw) - int(np.sum(
        near_route(raw, np.array([start, goal, rest]), LAM)))
    # once it rests there, an obstacle where it drove through is mapped again
    after = _vis(Scene(discs=[(*mid, BODY_R)]), (-1.0, 0.5, 0.0))
    bodies.observed(0, after)
    assert _near(emap.boundary_of(bodies.index_of(after)), mid, BODY_R + 0.01) >= 10
    assert bodies.on_body(during, mid[None, :] + [BODY_R, 0.0]).tolist() == [True]
    assert bodies.on_body(after, mid[None, :] + [BODY_R, 0.0]).tolist() == [False]
    # a robot out of the fleet is an obstacle wherever it stopped
    bodies.lost(1)
    late = _vis(Scene(discs=[(*rest, BODY_R)]), (-1.0, 0.5, 0.0))
    bodies.observed(0, late)
    assert _near(emap.boundary_of(bodies.index_of(late)), rest, BODY_R + 0.01) >= 10


def _sensor_with_bodies(world, starts):
    """The exact ray caster of ``worlds``, plus every other robot's chassis where it last
    scanned (robots move one at a time, as ``drive`` teleports them)."""
    caster = worlds.ray_caster(world)
    where = {r: np.asarray(s[:2], dtype=float) for r, s in enumerate(starts)}

    def sense(robot: int, pose: np.ndarray) -> Scan:
        pose = np.asarray(pose, dtype=float)
        where[robot] = pose[:2].copy()
        world_angles = ANGLES + pose[2]
        ranges = caster.cast(pose[:2], world_angles)
        mates = Scene(discs=[(*where[j], BODY_R) for j in where if j != robot])
        ranges = np.minimum(ranges, mates.cast(pose[:2], world_angles))
        return Scan(angles=ANGLES, ranges=ranges, pose=pose)

    return sense


def test_fig6_with_bodies_in_the_scans_three_steps_each_and_the_orthogonal_move() -> None:
    w = worlds.load_world("fig6")
    starts = world_starts(w)
    cfg = HorizonConfig(bounds=w.domain, resolution_m=0.1, footprint_radius_m=BODY_R,
                        visibility=FAST_VIS)
    assert cfg.lam == LAM
    p = HorizonPlanner(2, cfg, np.random.default_rng(0))
    res = drive(p, _sensor_with_bodies(w, starts), starts)
    assert res.finished
    assert all(2 <= s <= 4 for s in p.steps.values()), p.steps
    # observer 1 sees its disc horizons seen by observer 2 too, and its teammate's chassis:
    # that silhouette is no new horizon, so it moves orthogonally (Algorithm 2 step 10)
    first0 = next(d for d in res.decisions if d.robot == 0)
    assert first0.kind is DecisionKind.ORTHOGONAL
    # no boundary point of the map lies on a robot's start (the chassis are gone from it)
    for s in starts:
        assert _near(p.explored_map.boundary_points(), s[:2], LAM) == 0
    assert np.mean(p.explored_map.xi(world_boundary_samples(w)) >= -COVER_TOL) == 1.0
