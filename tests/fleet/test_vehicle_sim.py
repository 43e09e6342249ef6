"""The vehicle on a real simulated tank (sim.Scene, Tank, Lidar, WaypointController) via SimBody."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import sim
from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import RoverMode, mavlink
from fleet.sim_body import SimBody
from fleet.station import EventKind, Phase, Station, StationConfig
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import Gcs, ScriptedPlanner, command_long, heartbeat, position_target
from worlds.model import Obstacle, ObstacleKind, Pose2, World

COMMS_EVERY = 4  # 60 Hz of the 240 Hz physics clock


def _world() -> World:
    box = Obstacle("box", ObstacleKind.BOX, shapely.box(1.6, -0.4, 2.4, 0.4))
    return World("test", (-3.0, -3.0, 3.0, 3.0), (box,), (Pose2(0.0, 0.0, 0.0),))


class SimRig:
    def __init__(self, motion: sim.Motion, *, station_planner=None) -> None:
        self.world = _world()
        self.scene = sim.Scene(self.world)
        self.tank = self.scene.add_tank(Pose2(0.0, 0.0, 0.0))
        self.lidar = sim.Lidar(self.tank, sim.LidarConfig.preset("ideal"))
        self.body = SimBody(self.tank, self.lidar, sim.WaypointController(self.tank), motion=motion)
        self.link = SimLink(LinkConfig.symmetric(latency_s=0.02), np.random.default_rng(0))
        self.vehicle = Vehicle(1, self.body, self.link.vehicle_end(1),
                               VehicleConfig(arena=self.world.domain, failsafe_timeout_s=1.5))
        self.rng = np.random.default_rng(1)
        self.tick = 0
        if station_planner is not None:
            self.station = Station(station_planner, self.link.station_end(), StationConfig(n_robots=1))
            self.gcs = None
        else:
            self.station = None
            self.gcs = Gcs(self.link.station_end())

    def close(self) -> None:
        self.scene.close()

    def step(self, seconds: float, *, beat: bool = True) -> None:
        n = round(seconds / self.scene.dt_s)
        for _ in range(n):
            self.scene.step(1)
            self.tick += 1
            t = self.scene.time_s
            scan = self.scene.scan([self.lidar], self.rng)[0] if self.lidar.due(t) else None
            self.body.tick(scan)
            if self.tick % COMMS_EVERY:
                continue
            self.vehicle.update(t)
            self.link.advance(t)
            if self.gcs is not None:
                if beat and self.tick % 120 == 0:
                    self.gcs.send(heartbeat(), t)
                self.gcs.poll(t)
            else:
                self.station.update(t)
            self.link.advance(t)

    def command(self, msg, settle_s: float = 0.1) -> None:
        self.gcs.send(msg, self.scene.time_s)
        self.step(settle_s)


@pytest.fixture()
def physics():
    rig = SimRig(sim.Motion.PHYSICS)
    yield rig
    rig.close()


@pytest.fixture()
def teleport():
    rig = SimRig(sim.Motion.TELEPORT)
    yield rig
    rig.close()


def test_physics_tank_drives_to_a_local_ned_target(physics):
    r = physics
    r.step(0.5)
    r.command(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    r.command(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    r.command(position_target(1, 1.2, -0.5))  # 1.2 m north, 0.5 m west: ENU (-0.5, 1.2)
    for _ in range(40):
        r.step(0.25)
        s = r.tank.state()
        if math.hypot(s.x + 0.5, s.y - 1.2) < 0.05 and abs(s.v) < 0.01:
            break
    s = r.tank.state()
    assert math.hypot(s.x + 0.5, s.y - 1.2) < 0.05
    # the station side sees it there, from telemetry
    lp = r.gcs.of_type("LOCAL_POSITION_NED")[-1]
    assert (lp.x, lp.y) == pytest.approx((1.2, -0.5), abs=0.05)
    # 720-beam scans go out as 10 OBSTACLE_DISTANCE messages each
    od = r.gcs.of_type("OBSTACLE_DISTANCE")
    assert len(od) % 10 == 0 and od[0].increment_f == pytest.approx(0.5)


def test_physics_failsafe_stops_the_tank(physics):
    r = physics
    r.step(0.5)
    r.command(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    r.command(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    r.command(position_target(1, 0.0, -2.5))  # 2.5 m west
    r.step(1.0)
    assert abs(r.tank.state().v) > 0.05
    t_last = r.vehicle.last_gcs_heartbeat_s
    r.step(2.5, beat=False)
    assert r.vehicle.mode == RoverMode.HOLD
    assert r.vehicle.statustexts[-1][2] == "Failsafe: GCS heartbeat lost, HOLD"
    assert 1.5 < r.vehicle.statustexts[-1][0] - t_last <= 1.7
    x = r.tank.state().x
    r.step(1.0, beat=False)
    assert abs(r.tank.state().x - x) < 0.02 and abs(r.tank.state().v) < 0.02


def test_teleport_moves_at_once_and_refuses_a_pose_inside_an_obstacle(teleport):
    r = teleport
    r.step(0.5)
    r.command(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    r.command(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    r.command(position_target(1, 0.0, 2.0))  # east 2 m: inside the box
    texts = [m.text for m in r.gcs.of_type("STATUSTEXT")]
    assert texts and texts[-1].startswith("Target refused: pose (x=2.000 m")
    assert r.tank.state().x == pytest.approx(0.0, abs=0.01)
    r.command(position_target(1, 1.5, 0.5))  # 1.5 m north, 0.5 m east
    s = r.tank.state()
    assert (s.x, s.y) == pytest.approx((0.5, 1.5), abs=1e-3)
    assert s.yaw == pytest.approx(math.atan2(1.5, 0.5), abs=1e-3)  # facing the way it went


def test_station_drives_a_physics_tank_through_scripted_vantage_points():
    planner = ScriptedPlanner({0: [(0.0, 1.5), (-1.5, 1.5)]})
    rig = SimRig(sim.Motion.PHYSICS, station_planner=planner)
    try:
        for _ in range(100):
            rig.step(0.25)
            if planner.done and rig.station.robots[1].phase == Phase.READY:
                break
        assert planner.done and rig.station.robots[1].phase == Phase.READY
        poses = np.array([sc.pose[:2] for _, sc in planner.observed])
        assert np.allclose(poses, [(0.0, 0.0), (0.0, 1.5), (-1.5, 1.5)], atol=0.15)
        # the scans are whole 720-beam scans with the box where it is: from (0, 0), looking
        # east (sensor angle 0 with yaw 0), the box face is 1.6 m away
        first = planner.observed[0][1]
        assert first.n_beams == 720
        ahead = first.ranges[np.argmin(np.abs(first.world_angles()))]
        assert ahead == pytest.approx(1.6, abs=0.02)
        assert not [e for e in rig.station.events if e.kind in (EventKind.LOST, EventKind.COMMAND_FAILED)]
    finally:
        rig.close()


def test_physics_tank_blocked_by_an_obstacle_says_it_stopped_short(physics):
    r = physics
    r.step(0.5)
    r.command(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    r.command(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    r.command(position_target(1, 0.0, 2.0))  # 2 m east: the middle of the box
    for _ in range(40):
        r.step(0.25)
        if any(m.text.startswith("Stopped short") for m in r.gcs.of_type("STATUSTEXT")):
            break
    texts = [m.text for m in r.gcs.of_type("STATUSTEXT")]
    assert "Stopped short: blocked" in texts
    s = r.tank.state()
    assert 0.5 < s.x < 1.6 - 0.1 and abs(s.v) < 0.05  # stopped before the box face at 1.6 m
