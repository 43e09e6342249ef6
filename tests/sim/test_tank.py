"""Tank bodies: driving, turning, safety stop, stuck detection, teleport, occlusion."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

import sim
from sim import ControllerStatus, LidarConfig, TankConfig, TeleportError, WaypointController
from tests.sim.helpers import box, circle, make_world
from worlds import Pose2


def run_until_done(scene, controller, lidar=None, rng=None, max_s=12.0):
    for _ in range(int(max_s / scene.dt_s)):
        scan = None
        if lidar is not None and lidar.due(scene.time_s):
            scan = scene.scan([lidar], rng)[0]
        status = controller.update(scan)
        if not status.active:
            return status
        scene.step()
    return controller.status


@pytest.fixture(scope="module")
def open_scene():
    with sim.Scene(make_world(half=6.0)) as scene:
        yield scene, scene.add_tank(Pose2(-3.0, 0.0, 0.0))


def test_drives_two_metres_straight(open_scene):
    scene, tank = open_scene
    tank.teleport(Pose2(-3.0, 0.0, 0.0))
    ctl = WaypointController(tank)
    ctl.set_target((-1.0, 0.0))
    drift = 0.0
    for _ in range(int(8.0 / scene.dt_s)):
        if not ctl.update(None).active:
            break
        scene.step()
        drift = max(drift, abs(tank.state().y))
    assert ctl.status is ControllerStatus.ARRIVED
    assert drift < 0.005  # straight: under 5 mm off the line all the way
    scene.step(48)  # let it settle after the stop
    s = tank.state()
    assert math.hypot(s.x + 1.0, s.y) <= 0.05
    assert abs(math.degrees(s.yaw)) <= 3.0
    assert abs(s.v) < 0.01


def test_turns_ninety_degrees_in_place(open_scene):
    scene, tank = open_scene
    tank.teleport(Pose2(0.0, -2.0, 0.0))
    ctl = WaypointController(tank)
    ctl.set_heading(math.pi / 2)
    assert run_until_done(scene, ctl) is ControllerStatus.ARRIVED
    scene.step(48)
    s = tank.state()
    assert abs(math.degrees(s.yaw) - 90.0) <= 3.0
    assert math.hypot(s.x, s.y + 2.0) <= 0.01  # in place
    _, tilt = tank.base_z_tilt()
    assert tilt < math.radians(3.0)  # never tips


def test_a_new_controller_config_takes_effect_on_the_next_control_instant(open_scene):
    """The speed cap of a config set while driving (as a vehicle's go_to sets it) holds
    from then on: the derived constants of the control law follow the config."""
    from dataclasses import replace

    scene, tank = open_scene
    tank.teleport(Pose2(-4.0, -3.0, 0.0))
    ctl = WaypointController(tank)
    ctl.set_target((2.0, -3.0))
    for _ in range(480):  # 2 s at full speed
        ctl.update(None)
        scene.step()
    assert tank.state().v == pytest.approx(0.5, abs=0.02)
    ctl.config = replace(ctl.config, max_speed_mps=0.2)
    speeds = []
    for _ in range(480):
        ctl.update(None)
        scene.step()
        speeds.append(tank.state().v)
    assert ctl.status is ControllerStatus.DRIVING
    assert max(speeds[240:]) <= 0.2 + 0.005
    assert np.mean(speeds[240:]) == pytest.approx(0.2, abs=0.01)
    assert max(abs(c) for c in tank.command) <= 0.2 + 1e-12


def test_track_speed_command_is_clipped_and_drives_at_it(open_scene):
    scene, tank = open_scene
    tank.teleport(Pose2(-4.0, 3.0, 0.0))
    tank.set_track_speeds(2.0, 2.0)
    assert tank.command == (0.5, 0.5)
    scene.step(240)
    assert tank.state().v == pytest.approx(0.5, abs=0.01)
    tank.set_track_speeds(-0.2, 0.2)
    scene.step(120)
    assert tank.state().omega == pytest.approx(0.4 / tank.config.track_width_m, rel=0.03)
    tank.set_track_speeds(0.0, 0.0)
    scene.step(120)
    x0 = tank.state().x
    scene.step(480)
    assert abs(tank.state().x - x0) < 1e-3  # the brake holds: no creep


def test_stops_short_of_a_wall_it_is_driven_at(rng):
    with sim.Scene(make_world(box("wall", 2.0, -1.0, 2.2, 1.0))) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        lidar = sim.Lidar(tank, LidarConfig.preset("rplidar"))
        ctl = WaypointController(tank)
        ctl.set_target((4.0, 0.0))  # behind the wall
        assert run_until_done(scene, ctl, lidar, rng) is ControllerStatus.BLOCKED
        scene.step(120)
        s = tank.state()
        gap = 2.0 - (s.x + tank.config.length_m / 2)
        assert 0.0 < gap <= ctl.config.stop_distance_m
        wall = scene.statics.obstacles[0]
        assert p.getContactPoints(tank.body_id, wall, physicsClientId=scene.client_id) == ()


def test_reports_stuck_instead_of_pushing_forever():
    with sim.Scene(make_world(box("wall", 1.0, -1.0, 1.2, 1.0))) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        ctl = WaypointController(tank)
        ctl.set_target((3.0, 0.0))
        status = run_until_done(scene, ctl, max_s=10.0)  # blind: no scans, so no safety stop
        assert status is ControllerStatus.STUCK
        assert scene.time_s < 8.0
        assert tank.command == (0.0, 0.0)


def test_teleport_sets_pose_and_refuses_occupied_poses():
    world = make_world(circle("pillar", 2.0, 0.0, 0.5), box("crate", -3.0, -3.0, -2.0, -2.0))
    with sim.Scene(world) as scene:
        a = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        b = scene.add_tank(Pose2(0.0, 2.0, 0.0))
        a.teleport(Pose2(-1.0, 1.0, 0.7))
        s = a.state()
        assert (s.x, s.y) == pytest.approx((-1.0, 1.0), abs=1e-9)
        assert s.yaw == pytest.approx(0.7, abs=1e-9)
        with pytest.raises(TeleportError, match=r"x=1\.500 m, y=0\.200 m.*obstacle 'pillar'") as err:
            a.teleport(Pose2(1.5, 0.2, 0.0))  # front bumper inside the pillar
        assert err.value.obstacle == "pillar" and err.value.pose == Pose2(1.5, 0.2, 0.0)
        with pytest.raises(TeleportError, match="obstacle 'crate'"):
            a.teleport(Pose2(-2.5, -2.5, 0.3))
        with pytest.raises(TeleportError, match="leaves the domain"):
            a.teleport(Pose2(4.9, 0.0, 0.0))
        with pytest.raises(TeleportError, match="robot 1") as err:
            a.teleport(Pose2(0.1, 2.1, 1.0))
        assert err.value.obstacle == "robot 1"
        assert (a.state().x, a.state().y) == pytest.approx((-1.0, 1.0), abs=1e-9)  # not moved
        a.teleport(Pose2(2.0 - 0.5 - 0.16, 0.0, 0.0))  # 1 cm clear of the pillar: accepted
        with pytest.raises(TeleportError, match="robot 0"):
            scene.add_tank(Pose2(1.3, 0.0, 0.0))
        assert len(scene.tanks) == 2 and b.index == 1


def test_robots_occlude_each_others_beams_but_never_their_own(rng):
    with sim.Scene(make_world(half=5.0)) as scene:
        a = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        cfg = LidarConfig.preset("ideal")
        la = sim.Lidar(a, cfg)
        alone = scene.scan([la], rng)[0]
        assert np.all(np.isfinite(alone.ranges))
        assert alone.ranges.min() >= 5.0 - 1e-4  # only the domain walls: never the own hull
        b = scene.add_tank(Pose2(1.5, 0.0, 0.0))
        lb = sim.Lidar(b, cfg)
        sa, sb = scene.scan([la, lb], rng)
        front = int(np.argmin(np.abs(sa.angles)))
        back = 0  # sensor angle -pi: straight behind b, toward a
        half = a.config.length_m / 2
        assert sa.ranges[front] == pytest.approx(1.5 - half, abs=1e-3)
        assert sb.ranges[back] == pytest.approx(1.5 - half, abs=1e-3)
        # b's chassis (0.25 m wide at 1.35 m) shadows about 2 * atan(0.125 / 1.35) of a's scan.
        shadow = np.abs(sa.world_angles()) < math.atan(0.12 / 1.36)
        assert np.all(sa.ranges[shadow] < 1.5)
        assert np.all(alone.ranges[shadow] > 4.9)


def test_tank_config_validation():
    cfg = TankConfig()
    assert (cfg.length_m, cfg.width_m, cfg.max_track_speed_mps) == (0.30, 0.25, 0.5)
    assert cfg.footprint_radius_m == pytest.approx(math.hypot(0.15, 0.125))
    with pytest.raises(ValueError, match="wheels stick out of the footprint"):
        TankConfig(track_width_m=0.3)
    with pytest.raises(ValueError, match="TankConfig.mass_kg must be a finite number > 0"):
        TankConfig(mass_kg=-1.0)


def test_robots_collide_with_each_other():
    with sim.Scene(make_world(half=4.0)) as scene:
        a = scene.add_tank(Pose2(-1.0, 0.0, 0.0))
        b = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        a.set_track_speeds(0.5, 0.5)  # blind: nothing stops it but b's body
        touched = False
        for _ in range(6):
            scene.step(120)
            sa, sb = a.state(), b.state()
            assert sb.x - sa.x >= a.config.length_m - 5e-3  # never inside each other
            touched |= len(p.getContactPoints(a.body_id, b.body_id, physicsClientId=scene.client_id)) > 0
        assert touched


def test_pose_tuple_reads_the_yaw_of_yaw_of_bit_for_bit(open_scene, rng):
    """The pose read written out for speed gives exactly :func:`sim.tank.yaw_of`'s yaw,
    over tilted orientations and at the wrap (yaw pi reads -pi)."""
    from sim.tank import yaw_of

    scene, tank = open_scene
    quats = rng.standard_normal((300, 4))
    quats /= np.linalg.norm(quats, axis=1)[:, None]
    quats = np.vstack((quats, [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]))
    try:
        for q in quats:
            p.resetBasePositionAndOrientation(tank.body_id, [1.0, 2.0, 0.3], q.tolist(),
                                              physicsClientId=scene.client_id)
            pos, orn = p.getBasePositionAndOrientation(tank.body_id, physicsClientId=scene.client_id)
            assert tank.pose_tuple() == (pos[0], pos[1], yaw_of(orn))
            assert -math.pi <= tank.pose_tuple()[2] < math.pi
        assert tank.pose_tuple()[2] == 0.0
        p.resetBasePositionAndOrientation(tank.body_id, [1.0, 2.0, 0.3], [0.0, 0.0, 1.0, 0.0],
                                          physicsClientId=scene.client_id)
        assert tank.pose_tuple()[2] == -math.pi
    finally:
        tank.teleport(Pose2(-3.0, 0.0, 0.0))


def test_tank_config_is_read_only_and_status_says_when_under_way(open_scene):
    _, tank = open_scene
    with pytest.raises(AttributeError):
        tank.config = TankConfig()
    assert {s for s in ControllerStatus if s.active} == {ControllerStatus.TURNING, ControllerStatus.DRIVING}
