"""The planar scene on its own: clock, teleport test (the pybullet scene's), point bodies,
scan geometry, the compiled kernel against its twin, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sim
import worlds
from sim import LidarConfig, PlanarScene, TankConfig, TeleportError
from sim.free_space import TELEPORT_CLEARANCE_M
from tests.sim.helpers import box, make_world, mixed_world
from worlds import Pose2


def test_clock_counts_steps_and_nothing_moves():
    with PlanarScene(make_world()) as scene:
        tank = scene.add_tank(Pose2(1.0, -2.0, 4.0))
        assert scene.dt_s == pytest.approx(1 / 240) and scene.tick == 0 and scene.time_s == 0.0
        scene.step(480)
        scene.step()
        assert scene.tick == 481 and scene.time_s == 481 * scene.dt_s
        s = tank.state()
        assert (s.x, s.y, s.v, s.omega, s.t_s) == (1.0, -2.0, 0.0, 0.0, scene.time_s)
        assert s.yaw == pytest.approx(4.0 - 2 * math.pi) and -math.pi <= s.yaw < math.pi
        assert tank.pose_tuple() == (s.x, s.y, s.yaw)
        with pytest.raises(ValueError, match="n must be >= 0"):
            scene.step(-1)
    with PlanarScene(make_world(), sim.SceneConfig(physics_rate_hz=100.0)) as scene:
        assert scene.dt_s == 0.01


def test_teleport_test_is_the_pybullet_scenes():
    """Random poses in a world of circles, boxes, a non-convex polygon and a holed one,
    next to two tanks: both scenes accept and refuse the same poses for the same reason."""
    world = mixed_world()
    rng = np.random.default_rng(4)
    verdicts = []
    with sim.Scene(world) as bullet, PlanarScene(world) as planar:
        for scene in (bullet, planar):
            scene.add_tank(Pose2(0.0, 0.0, 0.2))
            scene.add_tank(Pose2(0.0, 1.0, -0.4))
            scene.add_point(Pose2(-1.0, 0.0))
        poses = [Pose2(*rng.uniform(-5.1, 5.1, 2), rng.uniform(-4, 4)) for _ in range(400)]
        poses += [Pose2(0.0, 0.3 + 0.05 * k, 0.0) for k in range(10)]  # against the tanks
        for scene in (bullet, planar):
            got = []
            for pose in poses:
                for config in (TankConfig(), None):
                    try:
                        scene.check_free(pose, config, ignore=None)
                        got.append("free")
                    except TeleportError as exc:
                        got.append(exc.obstacle)
            verdicts.append(got)
    assert verdicts[0] == verdicts[1]
    kinds = set(verdicts[0])
    assert {"free", "domain boundary", "robot 0", "robot 1", "pillar", "court"} <= kinds


def test_teleport_refusals_name_the_pose_and_what_is_in_the_way():
    world = make_world(box("crate", 1.0, -1.0, 2.0, 1.0))
    with PlanarScene(world) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        with pytest.raises(TeleportError, match=r"pose \(x=0.900 m.*footprint overlaps obstacle 'crate'"):
            tank.teleport(Pose2(0.9, 0.0, 0.0))
        # the clearance: 1 mm short of the crate's face is refused, 2 mm is free
        hl = tank.config.length_m / 2
        with pytest.raises(TeleportError):
            tank.teleport(Pose2(1.0 - hl - 0.5 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        tank.teleport(Pose2(1.0 - hl - 2 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        with pytest.raises(TeleportError, match="leaves the domain") as exc:
            tank.teleport(Pose2(-4.9, 0.0, 0.0))
        assert exc.value.obstacle == "domain boundary" and exc.value.pose == Pose2(-4.9, 0.0, 0.0)
        other = scene.add_tank(Pose2(-2.0, 0.0, 0.0))
        with pytest.raises(TeleportError, match="overlaps robot 0"):
            other.teleport(Pose2(tank.pose_tuple()[0] - 0.25, 0.0, math.pi / 2))
        assert other.pose_tuple() == (-2.0, 0.0, 0.0)  # a refused teleport moves nothing
        with pytest.raises(TeleportError, match="overlaps robot 1"):
            scene.add_tank(Pose2(-2.0, 0.2, 0.0))
        assert len(scene.tanks) == 2


def test_point_bodies_meet_obstacles_but_no_robot():
    world = make_world(box("crate", 1.0, -1.0, 2.0, 1.0))
    with PlanarScene(world) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        eye = scene.add_point(Pose2(0.05, 0.0, 0.0))  # inside the tank's footprint: allowed
        assert eye.index == 1 and eye.config is None and eye.half_extents is None
        assert not eye.collides and not eye.blocks_at(0.1) and tank.blocks_at(0.1)
        # the point needs only the clearance from the crate, and the tank may drive over it
        eye.teleport(Pose2(1.0 - 2 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        with pytest.raises(TeleportError, match="point lies within 1 mm of obstacle 'crate'"):
            eye.teleport(Pose2(1.0 - 0.5 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        with pytest.raises(TeleportError, match="point lies within 1 mm of obstacle 'crate'"):
            eye.teleport(Pose2(1.5, 0.0, 0.0))
        with pytest.raises(TeleportError, match="point leaves the domain"):
            eye.teleport(Pose2(5.0 - 0.5 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        eye.teleport(Pose2(5.0 - 2 * TELEPORT_CLEARANCE_M, 0.0, 0.0))
        tank.teleport(Pose2(0.5, 0.0, 0.0))
        eye.teleport(Pose2(0.5, 0.0, 1.0))
        with pytest.raises(TeleportError, match="point lies within"):
            scene.add_point(Pose2(1.2, 0.5))


def test_a_points_lidar_casts_from_the_point():
    world = mixed_world()
    with PlanarScene(world) as scene:
        eye = scene.add_point(Pose2(0.0, 0.0, 0.5))
        with pytest.raises(ValueError, match="point body 0 is the point itself"):
            sim.Lidar(eye, LidarConfig(mount_x_m=0.05))
        lidar = sim.Lidar(eye, LidarConfig.preset("ideal", n_beams=720))
        np.testing.assert_array_equal(lidar.start_m, 0.0)
        np.testing.assert_array_equal(lidar.hull_exit(lidar.angles), 0.0)
        s = scene.scan([lidar], np.random.default_rng(0))[0]
        np.testing.assert_array_equal(s.pose, [0.0, 0.0, 0.5])
        exact = worlds.raycast(world, [0.0, 0.0], s.world_angles(), 12.0)
        np.testing.assert_allclose(s.ranges, exact, rtol=0, atol=1e-12)
        # a tank's lidar starts each beam just outside its chassis
        tank = scene.add_tank(Pose2(-1.0, -1.0, 0.0))
        mounted = sim.Lidar(tank, LidarConfig(mount_x_m=0.05))
        assert mounted.start_m.min() == pytest.approx(0.15 - 0.05 + 1e-3)  # ahead
        assert mounted.start_m.max() == pytest.approx(math.hypot(0.15 + 0.05, 0.125) + 1e-3, abs=2e-3)


def test_beams_pass_over_a_chassis_below_the_scan_plane():
    """A lidar above the tanks' chassis top (0.14 m) sees no robot, in both scenes."""
    world = make_world()
    cfg_low = LidarConfig.preset("ideal", n_beams=360)
    cfg_high = LidarConfig.preset("ideal", n_beams=360, height_m=0.2)
    for scene_type in (sim.Scene, PlanarScene):
        with scene_type(world) as scene:
            a = scene.add_tank(Pose2(0.0, 0.0, 0.0))
            scene.add_tank(Pose2(1.0, 0.0, 0.0))
            low, high = scene.scan([sim.Lidar(a, cfg_low), sim.Lidar(a, cfg_high)],
                                   np.random.default_rng(0))
            assert low.ranges[180] == pytest.approx(0.85, abs=2e-3)  # sensor-frame 0
            assert high.ranges[180] == pytest.approx(5.0, abs=1e-6)  # the domain wall


def test_compiled_planar_kernel_matches_its_twin():
    """A fleet scan of a world with circles and polygons, 4 tanks (one above the scan
    plane of one lidar) and a point, jittered beams: compiled and plain loops agree."""
    from sim.planar_kernels import planar_fractions, robot_edges

    world = worlds.load_world("fig11")
    with PlanarScene(world) as scene:
        rng = np.random.default_rng(8)
        bodies = []
        while len(bodies) < 5:
            x, y = rng.uniform(world.domain[:2], world.domain[2:])
            try:
                pose = Pose2(float(x), float(y), float(rng.uniform(-3, 3)))
                bodies.append(scene.add_tank(pose) if len(bodies) < 4 else scene.add_point(pose))
            except TeleportError:
                pass
        cfgs = [LidarConfig.preset("rplidar"), LidarConfig.preset("limited"),
                LidarConfig.preset("ideal", height_m=0.3), LidarConfig.preset("ideal"),
                LidarConfig.preset("rplidar")]
        lidars = [sim.Lidar(b, c) for b, c in zip(bodies, cfgs)]
        scene.scan(lidars, rng)  # builds the plan and its scratch
        plan, fan = scene._plan, scene._fan
        poses = np.array([lid.sensor_pose(lid.tank.pose_tuple()) for lid in lidars])
        plan.draw(rng)
        starts, _, d1, _ = plan.rays(poses, world.domain)
        _, robots, half, zspan = scene._robots()
        robot_edges(robots, half, fan.rp, fan.rq, fan.rd, fan.rchained)
        p, q, d, chained, on, circles = scene._world_edges
        owner = np.array([0, 1, 2, 3, -1])
        outs = []
        for kernel in (planar_fractions, planar_fractions.py_func):
            out = np.empty(plan.n)
            kernel(plan.offsets, poses, plan.angles, fan.reach, fan.far, plan.height, owner,
                   starts, plan.directions, plan.start, d1, p, q, d, chained, on, circles, robots,
                   zspan, fan.rp, fan.rq, fan.rd, fan.rchained, fan.ron, fan.order, fan.tmax,
                   fan.best, out)
            outs.append(out)
        np.testing.assert_allclose(outs[0], outs[1], rtol=0, atol=1e-12)
        assert 0.3 < np.mean(outs[0] < 1.0) < 1.0


def test_same_seed_same_scans_bit_for_bit():
    """Two planar scenes fed the same world, bodies, teleports and seed scan identically;
    another seed gives other noise."""
    world = worlds.load_world("fig7")
    runs = []
    for seed in (1, 1, 2):
        rng = np.random.default_rng(seed)
        with PlanarScene(world) as scene:
            tanks = [scene.add_tank(s) for s in world.starts]
            lidars = [sim.Lidar(t, LidarConfig.preset("rplidar")) for t in tanks]
            out = []
            for k in range(4):
                scene.step(24)
                side = 1 - 2 * (k % 2)  # tank 0 on the left, tank 1 on the right
                tanks[k % 2].teleport(Pose2(-side * (1.5 - 0.1 * k), -1.6 + 0.05 * k, 0.3 * k))
                out += [s.ranges for s in scene.scan(lidars, rng)]
            runs.append(np.array(out))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(np.isinf(runs[0]), np.isinf(runs[2]))
