"""The on-board vehicle: telemetry, command acks, targets and their refusals, parameters, failsafe."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import RoverMode, mavlink
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import DT_S, FakeBody, Gcs, command_long, heartbeat, position_target


class Bench:
    """One vehicle with a fake body and a bare GCS on an ideal link."""

    def __init__(self, body: FakeBody | None = None, config: VehicleConfig | None = None, sysid: int = 1) -> None:
        self.link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
        self.body = body or FakeBody(1.0, 2.0, math.pi / 2)
        self.vehicle = Vehicle(sysid, self.body, self.link.vehicle_end(sysid),
                               config or VehicleConfig(arena=(-5, -5, 5, 5)))
        self.gcs = Gcs(self.link.station_end())
        self.t = 0.0

    def step(self, seconds: float = DT_S, *, heartbeats: bool = True) -> None:
        end = self.t + seconds - 1e-9
        while self.t < end:
            self.t = round(self.t + DT_S, 9)
            if heartbeats and abs(self.t * 2 - round(self.t * 2)) < 1e-6:  # GCS heartbeat at 2 Hz
                self.gcs.send(heartbeat(), self.t)
            self.link.advance(self.t)
            self.body.step(self.t)
            self.vehicle.update(self.t)
            self.gcs.poll(self.t)

    def send(self, msg) -> None:
        self.gcs.send(msg, self.t)
        self.step(0.1)

    def acks(self) -> list[tuple[int, int]]:
        return [(m.command, m.result) for m in self.gcs.of_type("COMMAND_ACK")]

    def texts(self) -> list[str]:
        return [m.text for m in self.gcs.of_type("STATUSTEXT")]

    def guided_and_armed(self) -> None:
        self.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
        self.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))


def test_sys_status_sensor_bits_read_healthy_by_third_party_ground_stations():
    """What MAVProxy's fence, warning and console modules test: a fence breach is a
    geofence health bit that went clear, a warning any of their subsystems unhealthy."""
    b = Bench()
    b.step(1.5)
    s = b.gcs.of_type("SYS_STATUS")[-1]
    present, enabled, health = (s.onboard_control_sensors_present, s.onboard_control_sensors_enabled,
                                s.onboard_control_sensors_health)
    assert present == enabled and present & health == present
    lidar = mavlink.MAV_SYS_STATUS_SENSOR_PROXIMITY
    assert present & lidar and present & mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    checked = {  # MAVProxy's warning module (mavproxy_warning.check_status), its names
        "AS": mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE, "MAG": mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG,
        "INS": mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL | mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO,
        "AHRS": mavlink.MAV_SYS_STATUS_AHRS, "TERR": mavlink.MAV_SYS_STATUS_TERRAIN,
        "LOG": mavlink.MAV_SYS_STATUS_LOGGING, "FEN": mavlink.MAV_SYS_STATUS_GEOFENCE,
    }
    assert [name for name, bits in checked.items() if health & bits != bits] == []
    assert not present & mavlink.MAV_SYS_STATUS_GEOFENCE  # no fence, and not a failed one


def test_telemetry_rates_and_heartbeat_content():
    b = Bench()
    b.step(10.0)
    hb = b.gcs.of_type("HEARTBEAT")
    assert len(hb) == 10
    h = hb[0]
    assert (h.type, h.autopilot, h.custom_mode) == (mavlink.MAV_TYPE_GROUND_ROVER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 4)
    assert not h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert h.get_srcSystem() == 1 and h.get_srcComponent() == 1
    assert len(b.gcs.of_type("SYS_STATUS")) == 10
    assert len(b.gcs.of_type("HOME_POSITION")) == 1
    # 10 Hz poses plus one pose stamped with each scan (2 Hz)
    assert len(b.gcs.of_type("LOCAL_POSITION_NED")) == 100 + 20
    assert len(b.gcs.of_type("ATTITUDE")) == 100 + 20
    lp = b.gcs.of_type("LOCAL_POSITION_NED")[0]
    att = b.gcs.of_type("ATTITUDE")[0]
    assert (lp.x, lp.y) == pytest.approx((2.0, 1.0))  # north = y, east = x
    assert att.yaw == pytest.approx(0.0, abs=1e-6)  # facing north
    # times are sim time
    assert sorted({m.time_boot_ms for m in b.gcs.of_type("LOCAL_POSITION_NED")})[:3] == [20, 120, 220]
    # each scan: 72 beams -> 1 OBSTACLE_DISTANCE message (72 sectors), 20 scans in 10 s
    od = b.gcs.of_type("OBSTACLE_DISTANCE")
    assert len(od) == 20
    assert od[0].frame == mavlink.MAV_FRAME_BODY_FRD and od[0].increment_f == 5.0


def test_command_acks_for_each_command():
    b = Bench()
    b.step(0.5)
    cases = [
        (command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED), mavlink.MAV_RESULT_ACCEPTED),
        (command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.AUTO), mavlink.MAV_RESULT_DENIED),
        (command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, 99), mavlink.MAV_RESULT_DENIED),
        (command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 0, RoverMode.HOLD), mavlink.MAV_RESULT_DENIED),
        (command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), mavlink.MAV_RESULT_ACCEPTED),
        (command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0), mavlink.MAV_RESULT_ACCEPTED),
        (command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.5), mavlink.MAV_RESULT_DENIED),
        (command_long(1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION), mavlink.MAV_RESULT_ACCEPTED),
        (command_long(1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_GPS_RAW_INT), mavlink.MAV_RESULT_DENIED),
        (command_long(1, mavlink.MAV_CMD_NAV_TAKEOFF), mavlink.MAV_RESULT_UNSUPPORTED),
        (command_long(1, mavlink.MAV_CMD_DO_REPOSITION), mavlink.MAV_RESULT_UNSUPPORTED),
    ]
    homes_before = len(b.gcs.of_type("HOME_POSITION"))
    for msg, _ in cases:
        b.send(msg)
    assert b.acks() == [(m.command, r) for m, r in cases]
    ack = b.gcs.of_type("COMMAND_ACK")[0]
    assert (ack.target_system, ack.target_component) == (255, 190)
    assert len(b.gcs.of_type("HOME_POSITION")) == homes_before + 1
    # COMMAND_INT is answered UNSUPPORTED; SET_MODE like DO_SET_MODE
    b.send(mavlink.MAVLink_command_int_message(1, 1, 0, mavlink.MAV_CMD_DO_SET_MODE, 0, 0, 1, 15, 0, 0, 0, 0, 0))
    b.send(mavlink.MAVLink_set_mode_message(1, 1, RoverMode.GUIDED))
    assert b.acks()[-2:] == [(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_UNSUPPORTED),
                             (mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_ACCEPTED)]
    assert b.vehicle.mode == RoverMode.GUIDED
    assert b.gcs.of_type("HEARTBEAT")[-1].custom_mode in (RoverMode.HOLD, RoverMode.GUIDED)
    b.step(1.0)
    assert b.gcs.of_type("HEARTBEAT")[-1].custom_mode == RoverMode.GUIDED


def test_refuses_disarmed_nan_and_out_of_arena_targets_with_a_statustext():
    b = Bench()
    b.step(0.5)
    b.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    b.send(position_target(1, 1.0, 1.0))  # disarmed
    b.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    b.send(position_target(1, float("nan"), 1.0))
    b.send(position_target(1, 1.0, float("inf")))
    b.send(position_target(1, 6.0, 0.0))  # north 6 m: outside the 5 m arena
    b.send(position_target(1, 0.0, -5.5))
    texts = b.texts()
    assert texts == [
        "Target refused: disarmed",
        "Target refused: NaN or infinite position",
        "Target refused: NaN or infinite position",
        "Target refused: (0.00, 6.00) outside arena",
        "Target refused: (-5.50, 0.00) outside arena",
    ]
    assert b.body.moves == []
    assert b.vehicle.stats.targets_refused == 5
    assert b.gcs.of_type("POSITION_TARGET_LOCAL_NED") == []
    # not in GUIDED
    b.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.HOLD))
    b.send(position_target(1, 1.0, 1.0))
    assert b.texts()[-1] == "Target refused: mode HOLD, not GUIDED"
    assert b.body.moves == []


@pytest.mark.parametrize(
    ("frame", "x", "y", "expected_enu"),
    [
        # body at ENU (1, 2) facing north (heading 0)
        (mavlink.MAV_FRAME_LOCAL_NED, 3.0, -1.0, (-1.0, 3.0)),
        (mavlink.MAV_FRAME_LOCAL_OFFSET_NED, 1.0, 0.5, (1.5, 3.0)),
        (mavlink.MAV_FRAME_BODY_NED, 1.0, 0.0, (1.0, 3.0)),  # 1 m forward = north
        (mavlink.MAV_FRAME_BODY_OFFSET_NED, 0.0, 1.0, (2.0, 2.0)),  # 1 m right = east
    ],
)
def test_target_frames_as_rover_reads_them(frame, x, y, expected_enu):
    b = Bench()
    b.step(0.5)
    b.guided_and_armed()
    b.send(position_target(1, x, y, frame=frame))
    assert len(b.body.moves) == 1
    assert b.body.moves[0][1] == pytest.approx(expected_enu, abs=1e-6)
    echo = b.gcs.of_type("POSITION_TARGET_LOCAL_NED")[-1]
    assert (echo.coordinate_frame, echo.x, echo.y) == (mavlink.MAV_FRAME_LOCAL_NED,
                                                      pytest.approx(expected_enu[1]), pytest.approx(expected_enu[0]))


def test_type_masks_position_used_other_parts_ignored_or_refused():
    b = Bench()
    b.step(0.5)
    b.guided_and_armed()
    b.send(position_target(1, 1.0, 1.0, mask=3576))  # MAVProxy's position-only mask: accepted
    assert len(b.body.moves) == 1
    b.send(position_target(1, 1.0, 1.0, mask=0b110111000000, vx=1.0))  # position + velocity: Rover ignores
    assert len(b.body.moves) == 1 and b.vehicle.stats.targets_ignored == 1
    b.send(position_target(1, 0.0, 0.0, mask=0b110111000111, vx=1.0))  # velocity only: refused here
    assert len(b.body.moves) == 1
    assert b.texts()[-1] == "Target refused: velocity/yaw targets unsupported"
    b.send(position_target(1, 0.0, 0.0, frame=mavlink.MAV_FRAME_GLOBAL_INT))
    assert b.texts()[-1] == "Target refused: frame 5 unsupported"
    assert len(b.body.moves) == 1


def _stamped_target(x_ned: float, y_ned: float, stamp_ms: int):
    msg = position_target(1, x_ned, y_ned)
    msg.time_boot_ms = stamp_ms
    return msg


def test_a_target_sent_before_the_one_being_followed_does_not_move_the_robot_back():
    b = Bench()
    b.step(0.5)
    b.guided_and_armed()
    b.send(_stamped_target(1.0, 1.0, 31_000))
    b.send(_stamped_target(2.0, 2.0, 32_000))
    assert len(b.body.moves) == 2
    b.send(_stamped_target(1.0, 1.0, 31_000))  # the first one again, delivered late
    assert len(b.body.moves) == 2 and b.vehicle.stats.targets_stale == 1
    assert b.vehicle.target_xy == pytest.approx((2.0, 2.0))
    b.send(_stamped_target(3.0, 3.0, 5_000))  # 27 s back: a station that started again
    b.send(_stamped_target(0.5, 0.5, 0))  # a sender that does not stamp its targets
    assert len(b.body.moves) == 4 and b.vehicle.stats.targets_stale == 1
    assert b.vehicle.target_xy == pytest.approx((0.5, 0.5))


def test_broadcast_targets_are_accepted_and_other_systems_ignored():
    b = Bench()
    b.step(0.5)
    b.send(command_long(0, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED, compid=0))
    b.send(command_long(0, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, compid=0))
    assert b.vehicle.armed and b.vehicle.mode == RoverMode.GUIDED
    b.send(position_target(0, 1.0, 1.0, compid=0))
    assert len(b.body.moves) == 1
    n_acks = len(b.acks())
    b.send(position_target(7, 2.0, 2.0))  # another vehicle's target
    b.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, compid=5))  # another component
    b.send(command_long(7, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0))
    assert len(b.body.moves) == 1 and len(b.acks()) == n_acks and b.vehicle.armed


def test_parameters_round_trip():
    b = Bench()
    b.step(0.5)
    b.send(mavlink.MAVLink_param_request_list_message(1, 1))
    values = b.gcs.of_type("PARAM_VALUE")
    assert [v.param_index for v in values] == list(range(8))
    assert all(v.param_count == 8 for v in values)
    table = {v.param_id: v.param_value for v in values}
    assert table["FS_GCS_TIMEOUT"] == pytest.approx(5.0)  # ArduPilot's default
    assert table["SYSID_THISMAV"] == 1.0
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"WP_SPEED", 1.25, mavlink.MAV_PARAM_TYPE_REAL32))
    assert b.gcs.of_type("PARAM_VALUE")[-1].param_value == pytest.approx(1.25)
    b.send(mavlink.MAVLink_param_request_read_message(1, 1, b"WP_SPEED", -1))
    assert (b.gcs.of_type("PARAM_VALUE")[-1].param_id, b.gcs.of_type("PARAM_VALUE")[-1].param_value) == (
        "WP_SPEED", pytest.approx(1.25))
    b.send(mavlink.MAVLink_param_request_read_message(1, 1, b"", 2))
    assert b.gcs.of_type("PARAM_VALUE")[-1].param_id == "FS_GCS_TIMEOUT"
    # out of range and read-only: unchanged, answered with the current value
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"WP_SPEED", 50.0, mavlink.MAV_PARAM_TYPE_REAL32))
    assert b.gcs.of_type("PARAM_VALUE")[-1].param_value == pytest.approx(1.25)
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"SYSID_THISMAV", 9.0, mavlink.MAV_PARAM_TYPE_REAL32))
    assert b.gcs.of_type("PARAM_VALUE")[-1].param_value == 1.0
    n = len(b.gcs.of_type("PARAM_VALUE"))
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"NO_SUCH", 1.0, mavlink.MAV_PARAM_TYPE_REAL32))
    assert len(b.gcs.of_type("PARAM_VALUE")) == n
    # the speed is used for the next target
    b.guided_and_armed()
    b.send(position_target(1, 2.0, 1.0))
    assert b.body.speed == pytest.approx(1.25)
    # the scan rate parameter changes the OBSTACLE_DISTANCE rate
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"LDR_RATE_HZ", 5.0, mavlink.MAV_PARAM_TYPE_REAL32))
    before = len(b.gcs.of_type("OBSTACLE_DISTANCE"))
    b.step(4.0)
    assert len(b.gcs.of_type("OBSTACLE_DISTANCE")) - before == pytest.approx(20, abs=1)


@pytest.mark.parametrize("timeout_s", [5.0, 1.5])
def test_failsafe_holds_within_timeout_and_resumes_when_commanded_again(timeout_s):
    """At ArduPilot's default FS_GCS_TIMEOUT (5 s), and with the parameter set to 1.5 s over
    MAVLink (the vehicle's earlier default): the same behaviour at either timeout."""
    b = Bench()
    b.step(1.0)
    if timeout_s != 5.0:
        b.send(mavlink.MAVLink_param_set_message(1, 1, b"FS_GCS_TIMEOUT", timeout_s,
                                                 mavlink.MAV_PARAM_TYPE_REAL32))
        assert b.gcs.of_type("PARAM_VALUE")[-1].param_value == pytest.approx(timeout_s)
        b.send(mavlink.MAVLink_param_request_read_message(1, 1, b"FS_GCS_TIMEOUT", -1))
        assert b.gcs.of_type("PARAM_VALUE")[-1].param_value == pytest.approx(timeout_s)
    b.guided_and_armed()
    b.send(position_target(1, 2.0, 1.0))
    last_hb = b.vehicle.last_gcs_heartbeat_s
    # station falls silent
    t0 = b.t
    while b.vehicle.mode == RoverMode.GUIDED and b.t < t0 + 8:
        b.step(DT_S, heartbeats=False)
    silent = b.t - last_hb
    assert b.vehicle.mode == RoverMode.HOLD and b.vehicle.failsafe
    assert timeout_s < silent <= timeout_s + 0.2
    assert b.body.target is None and b.body.holds >= 1
    # the heartbeat it sends now says HOLD and critical
    b.step(1.0, heartbeats=False)
    assert "Failsafe: GCS heartbeat lost, HOLD" in b.texts()
    hb = b.gcs.of_type("HEARTBEAT")[-1]
    assert hb.custom_mode == RoverMode.HOLD and hb.system_status == mavlink.MAV_STATE_CRITICAL
    # a target in HOLD is refused; heartbeat back + GUIDED: it follows targets again
    b.send(position_target(1, 2.0, 1.0))
    assert len(b.body.moves) == 1
    b.step(0.6)
    assert not b.vehicle.failsafe
    b.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED))
    b.send(position_target(1, 2.0, 1.0))
    assert len(b.body.moves) == 2


def test_no_failsafe_before_a_gcs_is_heard_or_when_disabled():
    b = Bench(config=VehicleConfig(arena=(-5, -5, 5, 5), failsafe_enabled=False))
    b.step(0.5)
    b.guided_and_armed()
    b.step(7.0, heartbeats=False)
    assert b.vehicle.mode == RoverMode.GUIDED and b.vehicle.stats.failsafes == 0
    # FS_GCS_ENABLE over MAVLink: 0 turns it off, 1 on again
    b = Bench()
    b.step(0.5)
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"FS_GCS_ENABLE", 0.0, mavlink.MAV_PARAM_TYPE_REAL32))
    b.guided_and_armed()
    b.step(7.0, heartbeats=False)
    assert b.vehicle.mode == RoverMode.GUIDED and b.vehicle.stats.failsafes == 0
    b.send(mavlink.MAVLink_param_set_message(1, 1, b"FS_GCS_ENABLE", 1.0, mavlink.MAV_PARAM_TYPE_REAL32))
    b.step(0.1, heartbeats=False)
    assert b.vehicle.mode == RoverMode.HOLD and b.vehicle.stats.failsafes == 1
    b2 = Bench()
    b2.vehicle.mode = RoverMode.GUIDED
    b2.step(7.0, heartbeats=False)
    assert b2.vehicle.mode == RoverMode.GUIDED


def test_vehicle_config_validation():
    with pytest.raises(ValueError, match="arena"):
        VehicleConfig(arena=(1, 0, 0, 1))
    with pytest.raises(ValueError, match="failsafe_timeout_s"):
        VehicleConfig(failsafe_timeout_s=0.0)
    with pytest.raises(ValueError, match="sysid"):
        Vehicle(0, FakeBody(), None)


def test_status_texts_kept_are_bounded_while_all_are_sent():
    from fleet.vehicle.state import STATUSTEXT_HISTORY

    b = Bench()
    b.step(0.1)
    for i in range(3 * STATUSTEXT_HISTORY):
        b.gcs.send(position_target(1, 0.01 * i, 0.0), b.t)  # disarmed: each one refused
    b.step(0.1)
    v = b.vehicle
    assert v.stats.targets_refused == 3 * STATUSTEXT_HISTORY
    assert len(v.statustexts) == STATUSTEXT_HISTORY and v.statustext_count == 3 * STATUSTEXT_HISTORY
    assert v.statustexts[-1][2] == "Target refused: disarmed"
    assert len([t for t in b.texts() if t.startswith("Target refused")]) == 3 * STATUSTEXT_HISTORY
    assert v.counts()["statustexts"] == 3 * STATUSTEXT_HISTORY
