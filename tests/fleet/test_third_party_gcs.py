"""A standard ground-station client (pymavlink's mavutil, as MAVProxy uses it) flies a vehicle.

The vehicle is served on a real loopback UDP socket by a background thread that paces sim
time to the wall clock; the ground station is pymavlink's own ``udpin`` client code path:
``wait_heartbeat``, ``set_mode("GUIDED")``, ``arducopter_arm``,
``set_position_target_local_ned_send``. Every wait is bounded.
"""

from __future__ import annotations

import math
import socket
import threading
import time

import pytest

from fleet.link import UrlLink
from fleet.mavlink_profile import mavlink, mavutil
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import FakeBody

WALL_LIMIT_S = 20.0


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class VehicleServer(threading.Thread):
    """Runs one simulated vehicle on ``udpout:127.0.0.1:port`` until stopped (bounded)."""

    def __init__(self, port: int, dt_s: float = 0.01) -> None:
        super().__init__(daemon=True)
        self.port = port
        self.dt_s = dt_s
        self.stop = threading.Event()
        self.body = FakeBody(0.0, 0.0, 0.0)
        self.error: BaseException | None = None
        self.vehicle: Vehicle | None = None

    def run(self) -> None:
        try:
            with UrlLink(f"udpout:127.0.0.1:{self.port}", source_system=1) as link:
                self.vehicle = Vehicle(1, self.body, link, VehicleConfig(
                    arena=(-10, -10, 10, 10), failsafe_timeout_s=1.5))
                t = 0.0
                start = time.monotonic()
                while not self.stop.is_set() and time.monotonic() - start < WALL_LIMIT_S:
                    t = round(t + self.dt_s, 9)
                    self.body.step(t)
                    self.vehicle.update(t)
                    # keep sim time from running ahead of the wall clock
                    lag = t - (time.monotonic() - start)
                    if lag > 0:
                        time.sleep(lag)
        except BaseException as exc:  # reported to the test thread
            self.error = exc


class Gcs:
    """pymavlink's ground-station client with a 2 Hz heartbeat, every wait bounded."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255)
        self._last_hb = 0.0

    def beat(self) -> None:
        now = time.monotonic()
        if now - self._last_hb >= 0.5:
            self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._last_hb = now

    def wait(self, kind: str, cond=lambda m: True, timeout_s: float = 5.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.beat()
            m = self.conn.recv_match(type=kind, blocking=True, timeout=0.05)
            if m is not None and cond(m):
                return m
        return None


@pytest.fixture()
def served():
    port = _free_udp_port()
    gcs = Gcs(port)
    server = VehicleServer(port)
    server.start()
    try:
        yield gcs, server
    finally:
        server.stop.set()
        server.join(timeout=5.0)
        gcs.conn.close()
        assert not server.is_alive()
        assert server.error is None, repr(server.error)


def test_pymavlink_gcs_sees_a_rover_sets_guided_arms_and_drives_it(served):
    gcs, server = served
    hb = gcs.conn.wait_heartbeat(timeout=5.0)
    assert hb is not None, "no heartbeat from the vehicle"
    assert hb.type == mavlink.MAV_TYPE_GROUND_ROVER and hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert gcs.conn.target_system == 1
    gcs.conn.target_component = 1  # wait_heartbeat leaves it at 0
    assert gcs.conn.flightmode == "HOLD"
    gcs.beat()

    # parameters through the client's own methods
    gcs.conn.param_set_send("WP_SPEED", 2.0)
    pv = gcs.wait("PARAM_VALUE", lambda m: m.param_id == "WP_SPEED")
    assert pv is not None and pv.param_value == pytest.approx(2.0)

    gcs.conn.set_mode("GUIDED")
    ack = gcs.wait("COMMAND_ACK", lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    gcs.conn.arducopter_arm()
    ack = gcs.wait("COMMAND_ACK", lambda m: m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack is not None and ack.result == mavlink.MAV_RESULT_ACCEPTED
    hb = gcs.wait("HEARTBEAT", lambda m: m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb is not None and gcs.conn.motors_armed() and gcs.conn.flightmode == "GUIDED"

    # a local NED target 3 m north, 1 m east (ENU x = 1, y = 3)
    gcs.conn.mav.set_position_target_local_ned_send(
        0, gcs.conn.target_system, gcs.conn.target_component, mavlink.MAV_FRAME_LOCAL_NED,
        3576, 3.0, 1.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0)
    echo = gcs.wait("POSITION_TARGET_LOCAL_NED")
    assert echo is not None and (echo.x, echo.y) == pytest.approx((3.0, 1.0))
    arrived = gcs.wait("LOCAL_POSITION_NED",
                       lambda m: math.hypot(m.x - 3.0, m.y - 1.0) < 0.05 and math.hypot(m.vx, m.vy) < 0.01,
                       timeout_s=10.0)
    assert arrived is not None, f"no arrival: body at ({server.body.x:.2f}, {server.body.y:.2f})"
    assert (server.body.x, server.body.y) == pytest.approx((1.0, 3.0), abs=0.05)
    assert server.vehicle is not None and server.vehicle.stats.failsafes == 0


def test_pymavlink_gcs_silence_trips_the_failsafe(served):
    gcs, server = served
    assert gcs.conn.wait_heartbeat(timeout=5.0) is not None
    gcs.conn.target_component = 1
    gcs.beat()
    gcs.conn.set_mode("GUIDED")
    assert gcs.wait("COMMAND_ACK", lambda m: m.command == mavlink.MAV_CMD_DO_SET_MODE) is not None
    # stop beating: wait for the vehicle to report HOLD without sending anything
    end = time.monotonic() + 5.0
    hold = None
    while time.monotonic() < end and hold is None:
        m = gcs.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
        if m is not None and m.custom_mode == 4:
            hold = m
    assert hold is not None and hold.system_status == mavlink.MAV_STATE_CRITICAL
    assert server.vehicle is not None and server.vehicle.stats.failsafes == 1
    texts = [t for _, _, t in server.vehicle.statustexts]
    assert texts == ["Failsafe: GCS heartbeat lost, HOLD"]
