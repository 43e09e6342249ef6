"""Start placement: every pose it gives passes the scene's own test, up to what a world holds."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import sim
import worlds
from fleet.cli import main
from fleet.run.placement import capacity, site_spacing_m, sites, start_poses
from sim.free_space import TELEPORT_CLEARANCE_M
from worlds import Obstacle, ObstacleKind, Pose2, World

TANK = sim.TankConfig()
R = TANK.footprint_radius_m
LIBRARY = sorted(worlds.library_names())


@pytest.mark.parametrize("name", LIBRARY)
def test_every_library_world_starts_its_most_robots_and_refuses_one_more(name):
    world = worlds.load_world(name)
    most = capacity(world, R)
    assert most >= len(world.starts)
    poses = start_poses(world, most, R, np.random.default_rng(5), body=TANK)
    assert len(poses) == most and poses[: len(world.starts)] == list(world.starts)
    with sim.Scene(world) as scene:  # the pybullet scene: its teleport test refuses nothing
        tanks = [scene.add_tank(p, TANK) for p in poses]
        assert len(tanks) == most
    with pytest.raises(ValueError, match=rf"holds at most {most} robot"):
        start_poses(world, most + 1, R, np.random.default_rng(5), body=TANK)


def test_the_fig4b_pose_of_the_issue_is_never_drawn_and_64_tanks_fit():
    """The old placement put a tank 3.7 mm too close to the spiral (a buffered polygon's
    chord): every pose now keeps its disc clear of every obstacle."""
    world = worlds.load_world("fig4b")
    union = world.obstacle_union()
    for seed in range(3):
        poses = start_poses(world, 64, R, np.random.default_rng(seed), body=TANK)
        extra = shapely.points([(p.x, p.y) for p in poses[len(world.starts):]])
        assert float(np.min(shapely.distance(extra, union))) > R + TELEPORT_CLEARANCE_M
        with sim.PlanarScene(world) as scene:
            for p in poses:
                scene.add_tank(p, TANK)


def test_sites_are_spaced_apart_and_placement_is_seeded():
    world = worlds.load_world("fig7")
    pts = sites(world, R)
    d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert d.min() >= site_spacing_m(R) - 1e-9
    a = start_poses(world, 30, R, np.random.default_rng(1), body=TANK)
    assert a == start_poses(world, 30, R, np.random.default_rng(1), body=TANK)
    assert a != start_poses(world, 30, R, np.random.default_rng(2), body=TANK)
    yaws = [p.yaw for p in a[2:]]
    assert max(yaws) - min(yaws) > math.pi  # headings drawn, not all alike


def test_a_world_start_too_tight_for_the_body_is_named():
    box = Obstacle("box", ObstacleKind.BOX, shapely.box(0.12, -0.5, 1.0, 0.5))
    world = World("tight", (-2.0, -2.0, 2.0, 2.0), (box,), (Pose2(0.0, 0.0),), robot_radius_m=0.1)
    with pytest.raises(ValueError, match=r"start 0 does not fit this robot.*'box'"):
        start_poses(world, 2, R, np.random.default_rng(0), body=TANK)


def test_too_many_robots_is_one_line_and_exit_2(tmp_path, capsys):
    world = worlds.load_world("platform")
    most = capacity(world, R)
    code = main(["run", "--world", "platform", "--robots", str(most + 1), "--scene", "planar",
                 "--no-record", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and f"holds at most {most} robot(s)" in err[0] and "asked for" in err[0]
    assert not any(tmp_path.iterdir())  # nothing ran: no run folder
