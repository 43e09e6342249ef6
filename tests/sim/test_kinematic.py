"""Kinematic motion: the path followed, the tank's limits, stopping short, the compiled twin."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

import sim
from sim import ControllerConfig, ControllerStatus, KinematicFleet, LidarConfig, TankConfig, WaypointController
from sim.free_space import TELEPORT_CLEARANCE_M
from sim.kinematic_clearance import StaticClearance
from sim.kinematic_kernel import advance, corners, lane_gap, rect_distance
from tests.sim.helpers import box, circle, make_world
from worlds import Pose2

TANK = TankConfig()
STOP = ControllerConfig().stop_distance_m


def drive(scene, fleet, max_s=30.0):
    """Tick until nobody moves; return the poses after every tick, ``(ticks + 1, N, 3)``."""
    out = [fleet.pose.copy()]
    for _ in range(int(max_s / scene.dt_s)):
        if not fleet.busy:
            break
        fleet.advance()
        scene.step()
        out.append(fleet.pose.copy())
    return np.array(out)


def test_follows_a_polyline_at_the_limits_and_lands_on_each_waypoint():
    world = make_world(circle("post", 0.0, 2.0, 0.3))
    with sim.PlanarScene(world) as scene:
        fleet = KinematicFleet(scene, [scene.add_tank(Pose2(-3.0, -3.0, 2.0))])
        path = [(-1.0, -3.0), (1.0, -1.0), (1.0, 0.5), (-2.0, 0.5)]
        tracks = []
        for wp in path:
            fleet.go_to(0, wp, 0.4)
            tracks.append(drive(scene, fleet)[:, 0])
            assert fleet.status_of(0) is ControllerStatus.ARRIVED
            assert tuple(fleet.pose[0, :2]) == wp  # exactly on it
        poses = np.concatenate(tracks)
        dt = scene.dt_s
        step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
        turn = np.abs((np.diff(poses[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
        assert step.max() <= 0.4 * dt * (1 + 1e-9)  # the commanded speed (below the top speed)
        assert turn.max() <= TANK.max_turn_rate_radps * dt * (1 + 1e-9)
        assert not np.any((step > 1e-12) & (turn > 1e-12))  # turns in place, drives straight
        planned = LineString([(-3.0, -3.0), *path])
        off = shapely.distance(planned, shapely.points(poses[:, :2]))
        assert off.max() < 1e-9  # on the planned path (the footprint buffer is 0.245 m)
        assert fleet.odometer[0] == pytest.approx(planned.length, abs=1e-9)
        # the turns: 2 rad, pi/4, pi/4, pi/2, each at the turn-rate limit to the tick
        turns = [2.0, math.pi / 4, math.pi / 4, math.pi / 2]
        assert turn.sum() == pytest.approx(sum(turns), abs=1e-9)
        ticks = sum(math.ceil(a / (TANK.max_turn_rate_radps * dt) - 1e-9) for a in turns)
        assert np.count_nonzero(turn > 1e-12) == ticks
        s = fleet.state(0)
        assert (s.v, s.omega) == (0.0, 0.0)


def test_stops_short_of_an_obstacle_as_the_controller_does(rng):
    """Driven at a wall behind which the target lies, both motions stop with the bumper
    within the stop distance of it, BLOCKED; the kinematic one exactly at it."""
    world = make_world(box("wall", 2.0, -1.0, 2.2, 1.0))
    with sim.PlanarScene(world) as scene:
        fleet = KinematicFleet(scene, [scene.add_tank(Pose2(0.0, 0.0, 0.3))])
        fleet.go_to(0, (4.0, 0.0), 0.5)
        drive(scene, fleet)
        assert fleet.status_of(0) is ControllerStatus.BLOCKED and "obstacle" in fleet.reason(0)
        gap_kinematic = 2.0 - (fleet.pose[0, 0] + TANK.length_m / 2)
        assert gap_kinematic == pytest.approx(STOP, abs=1e-9) and fleet.pose[0, 1] == pytest.approx(0.0)
    with sim.Scene(world) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.3))
        lidar = sim.Lidar(tank, LidarConfig.preset("rplidar"))
        ctl = WaypointController(tank)
        ctl.set_target((4.0, 0.0))
        for _ in range(int(12 / scene.dt_s)):
            scan = scene.scan([lidar], rng)[0] if lidar.due(scene.time_s) else None
            if not ctl.update(scan).active:
                break
            scene.step()
        assert ctl.status is ControllerStatus.BLOCKED
        gap_physics = 2.0 - (tank.state().x + TANK.length_m / 2)
        # the physics tank reads the wall through rplidar noise (sigma 3 mm there) and brakes
        assert 0.0 < gap_physics <= STOP + 0.01 and gap_physics == pytest.approx(gap_kinematic, abs=0.06)


def test_stops_short_of_a_wall_of_the_domain_and_of_a_robot_in_the_lane():
    world = make_world(half=3.0)
    with sim.PlanarScene(world) as scene:
        a = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        b = scene.add_tank(Pose2(1.5, 0.05, 1.0))  # standing in a's lane
        c = scene.add_tank(Pose2(0.0, -1.5, -math.pi / 2))
        fleet = KinematicFleet(scene, [a, b, c])
        fleet.go_to(0, (2.5, 0.0), 0.5)
        fleet.go_to(2, (0.0, -3.5 + 0.01), 0.5)  # just outside the domain's south wall
        drive(scene, fleet)
        assert fleet.status_of(0) is ControllerStatus.BLOCKED and fleet.reason(0) == "robot 1 in the way"
        gap = lane_gap(*fleet.pose[0], 0.15, fleet.lane[0], 5.0, _corners(fleet.pose[1]))
        assert gap == pytest.approx(STOP, abs=1e-9)
        assert fleet.status_of(2) is ControllerStatus.BLOCKED
        assert -3.0 - (fleet.pose[2, 1] - 0.15) == pytest.approx(-STOP, abs=1e-9)
        assert fleet.status_of(1) is ControllerStatus.IDLE and tuple(fleet.pose[1]) == (1.5, 0.05, 1.0)


def test_robots_driving_at_each_other_and_turning_into_each_other_never_overlap():
    world = make_world(half=4.0)
    with sim.PlanarScene(world) as scene:
        head_on = [scene.add_tank(Pose2(-1.0, 0.0, 0.0)), scene.add_tank(Pose2(1.0, 0.02, math.pi))]
        # a turn whose corner sweeps into a neighbour standing 0.03 m off its side
        turner = scene.add_tank(Pose2(0.0, 2.0, 0.0))
        side = scene.add_tank(Pose2(0.0, 2.0 + TANK.width_m + 0.03, 0.0))
        fleet = KinematicFleet(scene, [*head_on, turner, side])
        fleet.go_to(0, (1.0, 0.0), 0.5)
        fleet.go_to(1, (-1.0, 0.0), 0.5)
        fleet.go_to(2, (0.0, 3.0), 0.5)  # a 90 degree turn towards the neighbour first
        poses = drive(scene, fleet)
        assert [fleet.status_of(i) for i in range(3)] == [ControllerStatus.BLOCKED] * 3
        assert fleet.blocker[2] == 3 and fleet.blocker[0] == 1
        assert 0.0 < abs(fleet.pose[2, 2]) < math.pi / 2  # stopped part way through its turn
        for k in range(0, len(poses), 5):
            for i in range(4):
                for j in range(i + 1, 4):
                    assert rect_distance(_corners(poses[k, i]), _corners(poses[k, j])) >= TELEPORT_CLEARANCE_M
        # head on: the first to see the other stopped at the stop distance, the other too
        assert fleet.pose[1, 0] - fleet.pose[0, 0] - TANK.length_m == pytest.approx(STOP, abs=0.003)


def test_a_turn_among_obstacles_stops_at_the_last_free_heading():
    world = make_world(box("crate", 0.14, -1.0, 1.0, 1.0))  # 1 cm beside a tank facing north
    with sim.PlanarScene(world) as scene:
        fleet = KinematicFleet(scene, [scene.add_tank(Pose2(0.0, 0.0, math.pi / 2))])
        fleet.go_to(0, (3.0, -3.0), 0.5)  # would turn the right front corner into the crate
        drive(scene, fleet)
        assert fleet.status_of(0) is ControllerStatus.BLOCKED
        x, y, yaw = fleet.pose[0]
        assert math.pi / 2 - yaw > 0.0
        fp = sim.PlanarTank(scene, 9, Pose2(x, y, yaw), TANK).footprint()
        assert fp.distance(world.obstacles[0].geometry) > TELEPORT_CLEARANCE_M
        worse = sim.PlanarTank(scene, 9, Pose2(x, y, yaw - 2 * math.radians(0.25)), TANK).footprint()
        assert worse.distance(world.obstacles[0].geometry) <= TELEPORT_CLEARANCE_M


def test_drive_gap_is_exact_on_polygons_circles_and_walls():
    world = make_world(box("crate", 2.0, 0.1, 3.0, 1.0), circle("drum", -2.0, 0.55, 0.5), half=4.0)
    clear = StaticClearance(world)
    lane = TANK.width_m / 2 + 0.03
    # the crate's corner (2.0, 0.1) lies in the lane: 2.0 - 0.15 from the bumper
    assert clear.drive_gap(0.0, 0.0, 0.0, 0.15, lane, 5.0) == pytest.approx(1.85, abs=1e-12)
    assert clear.drive_gap(0.0, 0.0, 0.0, 0.15, lane, 1.0) == math.inf  # beyond the reach
    # westwards, the drum (a polygon within 0.1 mm of the circle) pokes into the lane from
    # the north: its nearest point in the lane lies on the lane's north edge
    expect = -2.0 + math.sqrt(0.5 ** 2 - (0.55 - lane) ** 2)
    got = clear.drive_gap(0.0, 0.0, math.pi, 0.15, lane, 5.0)
    assert -got - 0.15 == pytest.approx(expect, abs=2e-4)
    # the east wall, along the lane's south edge
    assert clear.drive_gap(0.0, -2.0, 0.0, 0.15, lane, 10.0) == pytest.approx(3.85, abs=1e-12)


def test_point_bodies_turn_at_once_and_meet_no_robot():
    world = make_world(box("crate", 1.0, -1.0, 1.2, 1.0), half=3.0)
    with sim.PlanarScene(world) as scene:
        eye = scene.add_point(Pose2(0.0, 0.0, 2.0))
        tank = scene.add_tank(Pose2(0.5, 0.0, 0.0))  # in the point's way: points pass robots
        fleet = KinematicFleet(scene, [eye, tank])
        fleet.go_to(0, (2.0, 0.0), 0.3)
        assert fleet.pose[0, 2] == 0.0  # turned at once
        drive(scene, fleet)
        assert fleet.status_of(0) is ControllerStatus.BLOCKED
        assert fleet.pose[0, 0] == pytest.approx(1.0 - STOP, abs=1e-9)


def test_scene_bodies_follow_on_sync_and_the_scan_sees_them_there(rng):
    world = make_world(half=3.0)
    for scene in (sim.PlanarScene(world), sim.Scene(world, dynamics=False)):
        with scene:
            a, b = scene.add_tank(Pose2(-2.0, 0.0, 0.0)), scene.add_tank(Pose2(0.0, -2.0, math.pi / 2))
            fleet = KinematicFleet(scene, [a, b])
            fleet.go_to(1, (0.0, 0.0), 0.5)
            drive(scene, fleet)
            assert b.pose_tuple()[1] == pytest.approx(-2.0, abs=1e-6)  # not yet synced
            fleet.sync()
            assert b.pose_tuple() == pytest.approx((0.0, 0.0, math.pi / 2), abs=1e-6)
            lidar = sim.Lidar(a, LidarConfig.preset("ideal", n_beams=360))
            ahead = scene.scan([lidar], rng)[0].ranges[180]  # beam at 0 rad, towards b
            assert ahead == pytest.approx(2.0 - TANK.width_m / 2, abs=2e-3)


def test_compiled_step_matches_its_python_twin(rng):
    world = make_world(half=4.0)
    with sim.PlanarScene(world) as scene:
        poses = [Pose2(x, y, float(rng.uniform(-math.pi, math.pi)))
                 for x in (-2.0, -1.0, 0.0, 1.0) for y in (-1.0, 0.0, 1.0)]
        fleet = KinematicFleet(scene, [scene.add_tank(p) for p in poses])
        for i in range(len(poses)):
            fleet.go_to(i, rng.uniform(-3.0, 3.0, 2), 0.5)
        arrays = ("pose", "phase", "status", "goal_yaw", "turn_stop", "travelled", "v_now", "w_now",
                  "odometer", "moved", "blocker")
        twin = {name: getattr(fleet, name).copy() for name in arrays}
        args = lambda s: (scene.dt_s, STOP, TELEPORT_CLEARANCE_M, s["pose"], fleet.half, fleet.radius,
                          fleet.collides, s["phase"], s["status"], s["goal_yaw"], s["turn_stop"], fleet.leg,
                          fleet.allowed, s["travelled"], fleet.target, fleet.speed, fleet.omega_max,
                          fleet.lane, s["v_now"], s["w_now"], s["odometer"], s["moved"], s["blocker"],
                          np.empty((4, 2)), np.empty((4, 2)), np.empty(len(poses), dtype=np.int64),
                          np.empty(len(poses)))
        mine = {name: getattr(fleet, name) for name in arrays}
        for _ in range(600):
            assert advance(*args(mine)) == advance.py_func(*args(twin))
        for name in arrays:
            np.testing.assert_array_equal(mine[name], twin[name], err_msg=name)
        assert len(set(fleet.status.tolist())) > 1  # arrivals and stops both happened


def _corners(pose):
    out = np.empty((4, 2))
    corners(pose[0], pose[1], pose[2], TANK.length_m / 2, TANK.width_m / 2, out)
    return out


@pytest.mark.parametrize("name", ["mixed", "fig11", "fig4b", "fig5"])
def test_compiled_lane_gap_matches_shapely_and_its_twin(name, rng):
    """On random poses and headings: the compiled gap (exact circles) against shapely's on
    the polygons (circles within 0.5 mm), and the kernel against its Python twin."""
    import worlds
    from tests.sim.helpers import mixed_world
    from sim.kinematic_geometry import lane_gap_static

    world = mixed_world() if name == "mixed" else worlds.load_world(name)
    clear = StaticClearance(world)
    x0, y0, x1, y1 = world.domain
    lane = TANK.width_m / 2 + 0.03
    hits = 0
    for trial in range(300):
        x, y, yaw = rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi)
        if not world.domain_polygon().contains(Point(x, y).buffer(0.2)) or \
                world.obstacle_union().distance(Point(x, y)) < 0.2:
            continue
        reach = float(rng.uniform(0.2, 3.0))
        got = clear.drive_gap(x, y, yaw, 0.15, lane, reach)
        ref = clear.drive_gap_shapely(x, y, yaw, 0.15, lane, reach)
        if trial < 25:  # the Python twin is slow on a thousand edges
            twin = lane_gap_static.py_func(x, y, yaw, 0.15, lane, reach, clear._p, clear._q,
                                           clear._owner, clear._n_owners, clear._circles,
                                           clear._domain, np.zeros_like(clear._parity))
            assert got == twin
        if math.isinf(ref) or math.isinf(got):
            assert math.isinf(ref) == math.isinf(got) or min(got, ref) > reach - 1e-3
            continue
        hits += 1
        assert got == pytest.approx(ref, abs=1e-3)
    assert hits > 15
