"""Every library world loads, passes its checker and is laid out for tank robots."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely

import worlds
from worlds.loader import LIBRARY_DIR, check_world_file

NAMES = worlds.library_names()
EXPECTED = {"fig1", "fig4a", "fig4b", "fig4c", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10",
            "fig11", "platform"}
STARTS = {"fig6": 2, "fig7": 2, "fig8": 3, "platform": 2}


def test_library_holds_every_paper_world():
    assert set(NAMES) == EXPECTED
    assert sorted(p.stem for p in LIBRARY_DIR.glob("*.toml")) == NAMES


@pytest.fixture(scope="module", params=NAMES)
def world(request):
    return worlds.load_world(request.param)


@pytest.mark.parametrize("name", NAMES)
def test_checker_passes(name):
    assert check_world_file(LIBRARY_DIR / f"{name}.toml") == []


def test_starts_per_figure(world):
    assert len(world.starts) == STARTS.get(world.name, 1)
    assert "Fig" in world.note or "[9]" in world.note
    assert "uess" in world.note  # every file says what was guessed


def test_starts_clear_of_obstacles_and_walls(world):
    x0, y0, x1, y1 = world.domain
    for pose in world.starts:
        p = shapely.Point(pose.x, pose.y)
        clearance = min(float(shapely.distance(o.geometry, p)) for o in world.obstacles)
        assert clearance >= 0.3 - 1e-9, (world.name, pose, clearance)
        assert min(pose.x - x0, x1 - pose.x, pose.y - y0, y1 - pose.y) >= 0.3 - 1e-9
    for a, b in itertools.combinations(world.starts, 2):
        assert np.hypot(a.x - b.x, a.y - b.y) >= 2 * world.robot_radius_m


def test_free_space_connected_for_the_robots(world):
    """All starts lie in one piece of the free space shrunk by the robot radius, so every
    robot can drive to every other start."""
    free = world.free_space().buffer(-world.robot_radius_m)
    pieces = list(getattr(free, "geoms", [free]))
    holding = {i for i, piece in enumerate(pieces) for s in world.starts
               if piece.contains(shapely.Point(s.x, s.y))}
    assert len(holding) == 1


def test_polygon_sizes_reasonable(world):
    """Enough vertices for sub-millimetre curves, not absurdly many for a physics mesh."""
    total = 0
    for ob in world.obstacles:
        for poly in getattr(ob.geometry, "geoms", [ob.geometry]):
            assert poly.is_valid
            total += len(poly.exterior.coords) + sum(len(r.coords) for r in poly.interiors)
    assert total < 4000, (world.name, total)


def test_scale_paper_units():
    w = worlds.load_world("fig7")
    assert w.scale == 2.0 and w.domain == (-2.0, -2.0, 2.0, 2.0)
    p = worlds.load_world("platform")
    assert p.scale == 1.0
    assert (p.width_m, p.height_m) == pytest.approx((2.44, 1.52), abs=1e-12)


@pytest.mark.parametrize("name", ["fig7", "fig8", "fig10", "fig6", "fig4a", "fig9"])
def test_corridors_for_tanks(name):
    """Obstacles keep corridors of >= 0.5 m between each other and the walls."""
    w = worlds.load_world(name)
    walls = w.domain_polygon().exterior
    for a, b in itertools.combinations(w.obstacles, 2):
        assert a.geometry.distance(b.geometry) >= 0.5, (a.name, b.name)
    for a in w.obstacles:
        assert a.geometry.distance(walls) >= 0.5, a.name


def test_fig7_has_three_nonconvex_shapes():
    w = worlds.load_world("fig7")
    assert len(w.obstacles) == 3
    for ob in w.obstacles:
        assert ob.geometry.convex_hull.area > 1.05 * ob.geometry.area, ob.name


def test_fig6_observer1_sees_no_horizon_hidden_from_observer2():
    """Observer 1's two horizons (its tangent points on the disk) are visible from
    observer 2, as the paper's Fig. 6 requires."""
    w = worlds.load_world("fig6")
    (cx, cy, r), = [o.circle for o in w.obstacles]
    o1, o2 = w.starts[0].xy, w.starts[1].xy
    d1 = np.hypot(*(np.array([cx, cy]) - o1))
    assert d1 < np.hypot(*(np.array([cx, cy]) - o2))  # observer 1 is the closer one
    base = np.arctan2(cy - o1[1], cx - o1[0])
    half = np.arcsin(r / d1)
    for sign in (-1, 1):
        a = base + sign * half
        tangent = o1 + np.sqrt(d1 ** 2 - r ** 2) * np.array([np.cos(a), np.sin(a)])
        seen_dir = np.arctan2(*(tangent - o2)[::-1])
        seen = worlds.raycast(w, o2, [seen_dir])[0]
        assert seen == pytest.approx(np.hypot(*(tangent - o2)), abs=1e-3)


def test_fig9_target_hidden_from_start():
    w = worlds.load_world("fig9")
    start, target = w.starts[0].xy, np.asarray(w.target)
    ang = np.arctan2(*(target - start)[::-1])
    assert worlds.raycast(w, start, [ang])[0] < np.hypot(*(target - start)) - 0.1


def test_fig4b_spiral_corridor_width():
    """The corridor between consecutive spiral arms is >= 0.5 m wide."""
    w = worlds.load_world("fig4b")
    spiral = w.obstacles[0]
    centre = np.array([-0.72 * 2, 0.0])
    # the left spiral starts at polar angle 180 deg and turns 450 deg counter-clockwise, so
    # rays between 180 and 270 deg cross two arms: the free gap between them is the corridor
    for deg in (190.0, 225.0, 260.0):
        d = np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg))])
        line = shapely.LineString([centre, centre + 1.2 * d])
        pts = shapely.get_coordinates(line.intersection(spiral.geometry.boundary))
        r = np.sort(np.hypot(*(pts - centre).T))
        assert len(r) == 4, deg
        assert r[2] - r[1] >= 0.55, deg  # 0.29 units at scale 2
        assert 0.06 - 1e-3 <= r[1] - r[0] <= 0.07  # the wall, crossed slightly obliquely
