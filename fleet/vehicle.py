"""The on-board side of one robot: an ArduPilot-Rover-like MAVLink 2 vehicle.

``Vehicle(sysid, body, link_end, config)`` speaks MAVLink over ``link_end`` (any
:class:`fleet.link.Link`) and moves ``body`` (any :class:`Body`: the simulated tank of
:mod:`fleet.sim_body`, or a test double). Call ``vehicle.update(t_s)`` with sim time as
often as you like (every physics tick or at a fixed rate of 50 Hz or more); it reads what
arrived, answers, runs the failsafe and sends telemetry that is due.

Telemetry
---------
=======================  ===========  ===============================================
message                  rate         content
=======================  ===========  ===============================================
HEARTBEAT                1 Hz         ``MAV_TYPE_GROUND_ROVER``, ``MAV_AUTOPILOT_ARDUPILOTMEGA``,
                                      Rover ``custom_mode``, ``SAFETY_ARMED`` flag
SYS_STATUS               1 Hz         sensors, battery (fixed 12.6 V), link errors
LOCAL_POSITION_NED       SR0_POSITION NED position (m) and velocity (m/s) from the body
ATTITUDE                 SR0_POSITION yaw (NED heading, rad) and yaw rate
HOME_POSITION            0.1 Hz       start position (local NED) and geodetic origin
OBSTACLE_DISTANCE        LDR_RATE_HZ  the newest scan, preceded by the pose at scan time
                                      (LOCAL_POSITION_NED + ATTITUDE stamped with it)
POSITION_TARGET_LOCAL_   on accept,   the accepted target (MAV_FRAME_LOCAL_NED), until
NED                      then 1 Hz    the body is stopped or given another
=======================  ===========  ===============================================

Commands
--------
``COMMAND_LONG``: ``MAV_CMD_DO_SET_MODE`` (param2 = Rover mode; MANUAL, HOLD and GUIDED are
supported, other Rover modes are DENIED), ``MAV_CMD_COMPONENT_ARM_DISARM``,
``MAV_CMD_REQUEST_MESSAGE`` (HEARTBEAT, SYS_STATUS, LOCAL_POSITION_NED, ATTITUDE,
HOME_POSITION, and OBSTACLE_DISTANCE: the last scan sent again, with its ``time_usec``, if
the body has not moved since, so that a receiver can fill in lost messages, else the newest
scan); every other command is answered ``MAV_RESULT_UNSUPPORTED``.
``SET_MODE`` is accepted too (answered like DO_SET_MODE, as ArduPilot does). Every
``COMMAND_LONG`` addressed to us or broadcast (system 0 / component 0) gets a ``COMMAND_ACK``.

``SET_POSITION_TARGET_LOCAL_NED`` is followed in GUIDED while armed, as ArduPilot Rover
reads it: frames ``MAV_FRAME_LOCAL_NED`` (from the local origin), ``LOCAL_OFFSET_NED``
(offset from the current position), ``BODY_NED`` and ``BODY_OFFSET_NED`` (offset rotated by
the heading); the position is used when the type mask leaves it on and everything else
(velocity, acceleration, yaw, yaw rate) ignored; ``z`` is always ignored. Rover ignores a
target that mixes position with other parts: so does this vehicle. Velocity-, heading- or
turn-rate-only targets, which Rover honours, are refused here because the body only goes
to points. Refusals (NaN, outside the arena, disarmed, not in GUIDED, bad frame or mask,
a body that cannot go there) are sent as ``STATUSTEXT`` saying why. A target whose
``time_boot_ms`` is earlier than that of the last target taken from the same sender (by
less than :data:`STALE_TARGET_WINDOW_MS`) is a packet the link delivered late, and is
ignored without a word: it would send the robot back (ArduPilot does not check this; a
sender that leaves the field 0 is never checked). A body that stops short
of its target on its own (``body.status`` STUCK or BLOCKED, if it has a status) is reported
as ``STATUSTEXT`` "Stopped short: stuck" / "... blocked".

Failsafe
--------
Once a ground station heartbeat (from ``SYSID_MYGCS``) has been heard, ``FS_TIMEOUT``
seconds without one switch the vehicle to HOLD and stop the body (unless
``FS_GCS_ENABLE`` is 0). It stays in HOLD until commanded to GUIDED again. All times are
sim time.

Parameters (``PARAM_REQUEST_LIST`` / ``PARAM_REQUEST_READ`` / ``PARAM_SET``, REAL32)
-------------------------------------------------------------------------------------
==============  =========  ============  ================================================
name            default    range         meaning
==============  =========  ============  ================================================
WP_SPEED        0.5        0.01..5       cruise speed handed to the body, m/s
WP_RADIUS       0.1        0.01..10      arrival radius the station is told about, m
FS_TIMEOUT      1.5        0.1..60       ground station heartbeat timeout, s
FS_GCS_ENABLE   1          0..1          1: the failsafe is on
LDR_RATE_HZ     2          0.1..50       scans sent per second
SR0_POSITION    10         0.1..50       LOCAL_POSITION_NED / ATTITUDE rate, Hz
SYSID_MYGCS     255        1..255        system id whose heartbeat feeds the failsafe
SYSID_THISMAV   sysid      read only     this vehicle's system id
==============  =========  ============  ================================================
A ``PARAM_SET`` outside the range, or of a read-only parameter, leaves the value unchanged
and is answered with the current value and a ``STATUSTEXT``; unknown names are ignored.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from fleet.frames import enu_to_ned, frd_offset_to_ned, ned_to_enu, yaw_enu_to_ned
from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import (
    ACC_IGNORE,
    FORCE_ARM_MAGIC,
    POS_IGNORE,
    SUPPORTED_MODES,
    VEHICLE_COMPID,
    VEL_IGNORE,
    YAW_IGNORE,
    YAW_RATE_IGNORE,
    Every,
    RoverMode,
    is_for,
    mavlink,
    scan_to_messages,
    time_boot_ms,
    time_usec,
)
from fleet.signing import SigningConfig
from fleet.tlog import TlogWriter
from perception.scan import Scan

log = logging.getLogger(__name__)

BODY_FRAMES = (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED)
TARGET_FRAMES = (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_OFFSET_NED, *BODY_FRAMES)
#: A target stamped (``time_boot_ms``) earlier than the last one taken from the same station,
#: by less than this, is a late packet and is ignored; a larger step back is a restarted
#: station, whose clock began again.
STALE_TARGET_WINDOW_MS = 10_000
REQUESTABLE = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: "heartbeat",
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: "sys_status",
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: "pose",
    mavlink.MAVLINK_MSG_ID_ATTITUDE: "pose",
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: "home",
    mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE: "scan",
}


class BodyState(Protocol):
    """What the vehicle reads from its body (``sim.TankState`` has these fields)."""

    x: float
    y: float
    yaw: float
    v: float
    omega: float


class Body(Protocol):
    """The robot as the autopilot sees it (ENU world frame, metres, radians).

    ``state()`` the current pose and speeds; ``go_to(target_xy (2,), speed_mps)`` start
    driving (or teleport) to a point, raising ``ValueError`` if the body cannot go there;
    ``hold()`` stop where it is; ``take_scans()`` the scans taken since the last call,
    oldest first.
    """

    def state(self) -> BodyState: ...

    def go_to(self, target_xy: np.ndarray, speed_mps: float) -> None: ...

    def hold(self) -> None: ...

    def take_scans(self) -> list[Scan]: ...


@dataclass(frozen=True)
class Param:
    name: str
    lo: float
    hi: float
    read_only: bool = False


PARAMS: tuple[Param, ...] = (
    Param("WP_SPEED", 0.01, 5.0),
    Param("WP_RADIUS", 0.01, 10.0),
    Param("FS_TIMEOUT", 0.1, 60.0),
    Param("FS_GCS_ENABLE", 0.0, 1.0),
    Param("LDR_RATE_HZ", 0.1, 50.0),
    Param("SR0_POSITION", 0.1, 50.0),
    Param("SYSID_MYGCS", 1.0, 255.0),
    Param("SYSID_THISMAV", 1.0, 254.0, read_only=True),
)


@dataclass(frozen=True)
class VehicleConfig:
    """Start-up settings of a vehicle (the writable ones become parameters).

    Attributes
    ----------
    arena : (xmin, ymin, xmax, ymax)
        ENU rectangle, metres; targets outside it are refused.
    speed_mps, arrival_radius_m, failsafe_timeout_s, failsafe_enabled,
    scan_rate_hz, position_rate_hz, gcs_sysid
        Initial values of WP_SPEED, WP_RADIUS, FS_TIMEOUT, FS_GCS_ENABLE, LDR_RATE_HZ,
        SR0_POSITION and SYSID_MYGCS (see the module docstring).
    origin_lat_deg, origin_lon_deg, origin_alt_m : float
        Geodetic position of the local origin, reported in HOME_POSITION.
    signing : SigningConfig or None
        MAVLink 2 signing: sign telemetry, drop unsigned / forged / replayed packets.
    initial_mode : RoverMode
        Mode at boot (HOLD: the body stays put until a station takes over).
    """

    arena: tuple[float, float, float, float] = (-1e3, -1e3, 1e3, 1e3)
    speed_mps: float = 0.5
    arrival_radius_m: float = 0.1
    failsafe_timeout_s: float = 1.5
    failsafe_enabled: bool = True
    scan_rate_hz: float = 2.0
    position_rate_hz: float = 10.0
    gcs_sysid: int = 255
    origin_lat_deg: float = 0.0
    origin_lon_deg: float = 0.0
    origin_alt_m: float = 0.0
    signing: SigningConfig | None = None
    initial_mode: RoverMode = RoverMode.HOLD

    def __post_init__(self) -> None:
        xmin, ymin, xmax, ymax = (float(v) for v in self.arena)
        if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax)) or xmin >= xmax or ymin >= ymax:
            raise ValueError(f"VehicleConfig.arena must be finite (xmin, ymin, xmax, ymax) with min < max, got {self.arena}")
        for name, p in (("speed_mps", "WP_SPEED"), ("arrival_radius_m", "WP_RADIUS"),
                        ("failsafe_timeout_s", "FS_TIMEOUT"), ("scan_rate_hz", "LDR_RATE_HZ"),
                        ("position_rate_hz", "SR0_POSITION"), ("gcs_sysid", "SYSID_MYGCS")):
            spec = next(q for q in PARAMS if q.name == p)
            value = getattr(self, name)
            if not (spec.lo <= value <= spec.hi):
                raise ValueError(f"VehicleConfig.{name} must be in [{spec.lo}, {spec.hi}], got {value!r}")
        if RoverMode(self.initial_mode) not in SUPPORTED_MODES:
            raise ValueError(f"VehicleConfig.initial_mode must be one of {sorted(m.name for m in SUPPORTED_MODES)}")

    def params(self, sysid: int) -> dict[str, float]:
        return {
            "WP_SPEED": self.speed_mps,
            "WP_RADIUS": self.arrival_radius_m,
            "FS_TIMEOUT": self.failsafe_timeout_s,
            "FS_GCS_ENABLE": 1.0 if self.failsafe_enabled else 0.0,
            "LDR_RATE_HZ": self.scan_rate_hz,
            "SR0_POSITION": self.position_rate_hz,
            "SYSID_MYGCS": float(self.gcs_sysid),
            "SYSID_THISMAV": float(sysid),
        }


@dataclass
class VehicleStats:
    """Counters of one vehicle."""

    commands: int = 0
    acks: dict[int, int] = field(default_factory=dict)
    targets_accepted: int = 0
    targets_refused: int = 0
    targets_ignored: int = 0
    targets_stale: int = 0
    failsafes: int = 0
    scans_sent: int = 0
    scans_failed: int = 0


class Vehicle:
    """One simulated robot's autopilot (see the module docstring for the protocol).

    Parameters
    ----------
    sysid : int
        MAVLink system id, 1..254 (robot index + 1 by convention).
    body : Body
        What the autopilot drives.
    link_end : Link
        The vehicle's end of its link.
    config : VehicleConfig or None
    tlog : TlogWriter or None
        Optional on-board log of every packet sent and received.
    """

    def __init__(
        self,
        sysid: int,
        body: Body,
        link_end: object,
        config: VehicleConfig | None = None,
        *,
        tlog: TlogWriter | None = None,
    ) -> None:
        if not 1 <= int(sysid) <= 254:
            raise ValueError(f"Vehicle: sysid must be in 1..254, got {sysid}")
        self.sysid = int(sysid)
        self.body = body
        self.config = config or VehicleConfig()
        self.mav = MavEndpoint(link_end, self.sysid, VEHICLE_COMPID, signing=self.config.signing, tlog=tlog)
        self.params: dict[str, float] = self.config.params(self.sysid)
        self.mode = RoverMode(self.config.initial_mode)
        self.armed = False
        self.failsafe = False
        self.target_xy: np.ndarray | None = None
        self.last_gcs_heartbeat_s: float | None = None
        self.stats = VehicleStats()
        self.statustexts: list[tuple[float, int, str]] = []
        self._t_s = 0.0
        self._home: np.ndarray | None = None
        self._hb = Every(1.0)
        self._sys = Every(1.0)
        self._home_every = Every(0.1)
        self._pose_every = Every(self.params["SR0_POSITION"])
        self._scan_every = Every(self.params["LDR_RATE_HZ"])
        self._latest_scan: Scan | None = None
        self._report_arrival_after: float | None = None  # a target's acceptance time
        self._last_sent_scan: Scan | None = None
        self._latest_scan_body: tuple[float, float, float] | None = None
        self._last_sent_body: tuple[float, float, float] | None = None
        self._body_status: str | None = None
        self._target_stamps: dict[int, int] = {}  # sender -> time_boot_ms of its last target taken

    # ------------------------------------------------------------------ main loop
    def update(self, t_s: float) -> None:
        """Handle what arrived, run the failsafe, send the telemetry due at sim time ``t_s``."""
        self._t_s = float(t_s)
        if self._home is None:
            s = self.body.state()
            self._home = np.array([s.x, s.y], dtype=float)
        for msg in self.mav.poll(t_s):
            try:
                self._handle(msg)
            except (ValueError, TypeError, OverflowError) as exc:
                # A well-formed message with values we cannot use (e.g. huge floats) must
                # never stop the autopilot: it is refused.
                log.debug("vehicle %d: %s refused: %s", self.sysid, msg.get_type(), exc)
                self._say(mavlink.MAV_SEVERITY_WARNING, f"{msg.get_type()} refused: {exc}")
        self._check_failsafe()
        self._check_body_status()
        scans = self.body.take_scans()
        if scans:
            self._latest_scan = scans[-1]
            b = self.body.state()
            self._latest_scan_body = (b.x, b.y, b.yaw)
        self._send_telemetry()

    @property
    def t_s(self) -> float:
        return self._t_s

    # ------------------------------------------------------------------ sending
    def _send(self, msg: mavlink.MAVLink_message) -> None:
        self.mav.send(msg, self._t_s)

    def _say(self, severity: int, text: str) -> None:
        self.statustexts.append((self._t_s, severity, text))
        log.info("vehicle %d: %s", self.sysid, text)
        self._send(mavlink.MAVLink_statustext_message(severity, text[:50].encode("ascii", "replace")))

    def _heartbeat(self) -> mavlink.MAVLink_message:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        if self.mode == RoverMode.GUIDED:
            base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.failsafe:
            status = mavlink.MAV_STATE_CRITICAL
        else:
            status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        return mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GROUND_ROVER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
            int(self.mode), status, 3,
        )

    def _sys_status(self) -> mavlink.MAVLink_message:
        sensors = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
                   | mavlink.MAV_SYS_STATUS_SENSOR_PROXIMITY)
        rejected = self.mav.bad_frames + (sum(self.mav.check.counts().values()) - self.mav.check.accepted
                                          if self.mav.check is not None else 0)
        return mavlink.MAVLink_sys_status_message(
            sensors, sensors, sensors, 0, 12600, -1, -1, 0, min(rejected, 65535), 0, 0, 0, 0,
        )

    def _pose_messages(self, x: float, y: float, yaw: float, v: float, omega: float, t_s: float) -> list:
        n, e = (float(c) for c in enu_to_ned(np.array([x, y])))
        vn, ve = (float(c) for c in enu_to_ned(np.array([v * math.cos(yaw), v * math.sin(yaw)])))
        ms = time_boot_ms(t_s)
        return [
            mavlink.MAVLink_local_position_ned_message(ms, n, e, 0.0, vn, ve, 0.0),
            mavlink.MAVLink_attitude_message(ms, 0.0, 0.0, float(yaw_enu_to_ned(yaw)), 0.0, 0.0, -float(omega)),
        ]

    def _home_position(self) -> mavlink.MAVLink_message:
        home = self._home if self._home is not None else np.zeros(2)
        n, e = (float(c) for c in enu_to_ned(home))
        lat = self.config.origin_lat_deg + math.degrees(n / 6378137.0)
        lon = self.config.origin_lon_deg + math.degrees(e / (6378137.0 * max(math.cos(math.radians(lat)), 1e-6)))
        return mavlink.MAVLink_home_position_message(
            int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(self.config.origin_alt_m * 1000)),
            n, e, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, time_usec(self._t_s),
        )

    def _send_pose(self) -> None:
        s = self.body.state()
        for m in self._pose_messages(s.x, s.y, s.yaw, s.v, s.omega, self._t_s):
            self._send(m)

    def _send_telemetry(self) -> None:
        t = self._t_s
        if self._hb.due(t):
            self._send(self._heartbeat())
            if self.target_xy is not None:
                self._send_target_echo()
        if self._sys.due(t):
            self._send(self._sys_status())
        if self._home_every.due(t):
            self._send(self._home_position())
        arrived = (self._report_arrival_after is not None and self._latest_scan is not None
                   and self._latest_scan.t_s > self._report_arrival_after
                   and str(getattr(getattr(self.body, "status", None), "value", "")) == "arrived")
        if arrived:
            # the first scan taken at a reached target goes out at once (with the pose it
            # was taken at), not at the next scan period: the station waits for it
            self._send_scan(self._latest_scan, self._latest_scan_body)
            self._latest_scan = None
            self._report_arrival_after = None
        if self._pose_every.due(t):
            self._send_pose()
        if self._latest_scan is not None and self._scan_every.due(t):
            self._send_scan(self._latest_scan, self._latest_scan_body)
            self._latest_scan = None

    def _send_requested_scan(self) -> None:
        """The last scan sent again if the body has not moved since (same ``time_usec``, so
        the receiver fills in what it missed), else the newest scan."""
        again = self._last_sent_scan is not None and self._last_sent_body is not None
        if again:
            s = self.body.state()
            x, y, yaw = self._last_sent_body  # type: ignore[misc]
            again = (math.hypot(s.x - x, s.y - y) < 0.005
                     and abs(math.remainder(s.yaw - yaw, 2 * math.pi)) < 0.005)
        if again or self._latest_scan is None:
            assert self._last_sent_scan is not None
            self._send_scan(self._last_sent_scan, self._last_sent_body)
        else:
            self._send_scan(self._latest_scan, self._latest_scan_body)
            self._latest_scan = None

    def _send_scan(self, scan: Scan, body_pose: tuple[float, float, float] | None = None) -> None:
        try:
            msgs = scan_to_messages(scan)
        except ValueError as exc:
            self.stats.scans_failed += 1
            level = logging.WARNING if self.stats.scans_failed == 1 else logging.DEBUG
            log.log(level, "vehicle %d: scan at %.3f s not sent: %s", self.sysid, scan.t_s, exc)
            return
        s = self.body.state()
        for m in self._pose_messages(scan.pose[0], scan.pose[1], scan.pose[2], s.v, s.omega, scan.t_s):
            self._send(m)
        for m in msgs:
            self._send(m)
        self.stats.scans_sent += 1
        self._last_sent_scan = scan
        self._last_sent_body = body_pose

    # ------------------------------------------------------------------ receiving
    def _handle(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.get_srcSystem() == int(self.params["SYSID_MYGCS"]):
                self.last_gcs_heartbeat_s = self._t_s
                if self.failsafe:
                    self.failsafe = False
                    self._say(mavlink.MAV_SEVERITY_INFO, "GCS failsafe cleared")
            return
        if not is_for(msg, self.sysid, VEHICLE_COMPID):
            return
        if kind == "COMMAND_LONG":
            self._command_long(msg)
        elif kind == "COMMAND_INT":
            self._ack(msg, msg.command, mavlink.MAV_RESULT_UNSUPPORTED)
        elif kind == "SET_MODE":
            self._ack(msg, mavlink.MAV_CMD_DO_SET_MODE, self._set_mode(msg.custom_mode))
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._position_target(msg)
        elif kind == "PARAM_REQUEST_LIST":
            for i in range(len(PARAMS)):
                self._send_param(i)
        elif kind == "PARAM_REQUEST_READ":
            self._param_read(msg)
        elif kind == "PARAM_SET":
            self._param_set(msg)

    def _ack(self, msg: mavlink.MAVLink_message, command: int, result: int) -> None:
        self.stats.acks[result] = self.stats.acks.get(result, 0) + 1
        self._send(mavlink.MAVLink_command_ack_message(
            command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _command_long(self, msg: mavlink.MAVLink_message) -> None:
        self.stats.commands += 1
        cmd = msg.command
        if cmd == mavlink.MAV_CMD_DO_SET_MODE:
            result = mavlink.MAV_RESULT_DENIED
            if math.isfinite(msg.param2) and int(msg.param1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                result = self._set_mode(int(msg.param2))
            self._ack(msg, cmd, result)
        elif cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self._ack(msg, cmd, self._arm(msg.param1, msg.param2))
        elif cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            what = REQUESTABLE.get(int(msg.param1)) if math.isfinite(msg.param1) else None
            if what == "scan" and self._latest_scan is None and self._last_sent_scan is None:
                what = None  # no scan yet
            self._ack(msg, cmd, mavlink.MAV_RESULT_ACCEPTED if what else mavlink.MAV_RESULT_DENIED)
            if what == "heartbeat":
                self._send(self._heartbeat())
            elif what == "sys_status":
                self._send(self._sys_status())
            elif what == "pose":
                self._send_pose()
            elif what == "home":
                self._send(self._home_position())
            elif what == "scan":
                self._send_requested_scan()
        else:
            self._ack(msg, cmd, mavlink.MAV_RESULT_UNSUPPORTED)

    def _set_mode(self, number: int) -> int:
        try:
            mode = RoverMode(int(number))
        except ValueError:
            return mavlink.MAV_RESULT_DENIED
        if mode not in SUPPORTED_MODES:
            self._say(mavlink.MAV_SEVERITY_WARNING, f"Mode {mode.name} not supported")
            return mavlink.MAV_RESULT_DENIED
        if mode != self.mode:
            self.mode = mode
            if mode != RoverMode.GUIDED:
                self._stop()
        return mavlink.MAV_RESULT_ACCEPTED

    def _arm(self, param1: float, param2: float) -> int:
        if param1 == 1.0:
            self.armed = True
            return mavlink.MAV_RESULT_ACCEPTED
        if param1 == 0.0:
            if self.armed:
                self.armed = False
                self._stop()
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_DENIED if param2 != FORCE_ARM_MAGIC else mavlink.MAV_RESULT_FAILED

    def _stop(self) -> None:
        self.target_xy = None
        self.body.hold()

    def _refuse(self, why: str) -> None:
        self.stats.targets_refused += 1
        self._say(mavlink.MAV_SEVERITY_WARNING, f"Target refused: {why}")

    def _position_target(self, msg: mavlink.MAVLink_message) -> None:
        mask = int(msg.type_mask)
        frame = int(msg.coordinate_frame)
        if not self.armed:
            return self._refuse("disarmed")
        if self.mode != RoverMode.GUIDED:
            return self._refuse(f"mode {self.mode.name}, not GUIDED")
        if frame not in TARGET_FRAMES:
            return self._refuse(f"frame {frame} unsupported")
        pos = (mask & POS_IGNORE) != POS_IGNORE
        others = ((mask & VEL_IGNORE) != VEL_IGNORE, (mask & ACC_IGNORE) != ACC_IGNORE,
                  not mask & YAW_IGNORE, not mask & YAW_RATE_IGNORE)
        if not pos:
            return self._refuse("velocity/yaw targets unsupported")
        if any(others):
            # ArduPilot Rover ignores a target that mixes position with other parts.
            self.stats.targets_ignored += 1
            self._say(mavlink.MAV_SEVERITY_NOTICE, f"Target ignored: type_mask {mask} mixes position")
            return None
        x, y = float(msg.x), float(msg.y)
        if not (math.isfinite(x) and math.isfinite(y)):
            return self._refuse("NaN or infinite position")
        s = self.body.state()
        here_ne = enu_to_ned(np.array([s.x, s.y]))
        if frame == mavlink.MAV_FRAME_LOCAL_NED:
            ne = np.array([x, y])
        elif frame == mavlink.MAV_FRAME_LOCAL_OFFSET_NED:
            ne = here_ne + (x, y)
        else:
            ne = here_ne + frd_offset_to_ned(x, y, float(yaw_enu_to_ned(s.yaw)))
        target = ned_to_enu(np.asarray(ne, dtype=float))
        xmin, ymin, xmax, ymax = self.config.arena
        if not (xmin <= target[0] <= xmax and ymin <= target[1] <= ymax):
            return self._refuse(f"({target[0]:.2f}, {target[1]:.2f}) outside arena")
        if self.target_xy is not None and float(np.hypot(*(target - self.target_xy))) < 1e-6:
            # The target being followed, again (a retry or a duplicated packet): answer it
            # without restarting the body.
            self._send_target_echo()
            return None
        stamp = int(msg.time_boot_ms)
        last = self._target_stamps.get(msg.get_srcSystem())
        if stamp and last is not None and last - STALE_TARGET_WINDOW_MS < stamp < last:
            # Sent before the target we took from the same station: a packet the link held
            # back or duplicated late. Taking it would send the robot back.
            self.stats.targets_stale += 1
            log.debug("vehicle %d: stale target (%d ms < %d ms) ignored", self.sysid, stamp, last)
            return None
        try:
            self.body.go_to(target, self.params["WP_SPEED"])
        except ValueError as exc:
            return self._refuse(str(exc))
        self.target_xy = target
        if stamp:
            self._target_stamps[msg.get_srcSystem()] = stamp
        self.stats.targets_accepted += 1
        self._send_target_echo()
        self._report_arrival_after = self._t_s
        return None

    def _send_target_echo(self) -> None:
        assert self.target_xy is not None
        tn, te = (float(v) for v in enu_to_ned(self.target_xy))
        self._send(mavlink.MAVLink_position_target_local_ned_message(
            time_boot_ms(self._t_s), mavlink.MAV_FRAME_LOCAL_NED, 3580, tn, te, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))

    def _check_body_status(self) -> None:
        # A body may say why it stopped (SimBody: the controller's STUCK / BLOCKED).
        status = getattr(self.body, "status", None)
        value = str(getattr(status, "value", status)) if status is not None else None
        if value != self._body_status:
            self._body_status = value
            if value in ("stuck", "blocked") and self.target_xy is not None:
                self._say(mavlink.MAV_SEVERITY_WARNING, f"Stopped short: {value}")

    def _check_failsafe(self) -> None:
        if self.last_gcs_heartbeat_s is None or not self.params["FS_GCS_ENABLE"]:
            return
        silent_s = self._t_s - self.last_gcs_heartbeat_s
        if silent_s > self.params["FS_TIMEOUT"] and self.mode != RoverMode.HOLD:
            self.mode = RoverMode.HOLD
            self.failsafe = True
            self.stats.failsafes += 1
            self._stop()
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Failsafe: GCS heartbeat lost, HOLD")
            self._send(self._heartbeat())

    # ------------------------------------------------------------------ parameters
    def _send_param(self, index: int) -> None:
        p = PARAMS[index]
        self._send(mavlink.MAVLink_param_value_message(
            p.name.encode("ascii"), float(self.params[p.name]), mavlink.MAV_PARAM_TYPE_REAL32,
            len(PARAMS), index))

    @staticmethod
    def _param_name(raw: bytes | str) -> str:
        if isinstance(raw, bytes):
            raw = raw.decode("ascii", "replace")
        return raw.split("\x00", 1)[0].strip()

    def _param_index(self, name: str) -> int | None:
        return next((i for i, p in enumerate(PARAMS) if p.name == name), None)

    def _param_read(self, msg: mavlink.MAVLink_message) -> None:
        index = int(msg.param_index)
        if index < 0:
            index = self._param_index(self._param_name(msg.param_id))
        if index is not None and 0 <= index < len(PARAMS):
            self._send_param(index)

    def _param_set(self, msg: mavlink.MAVLink_message) -> None:
        name = self._param_name(msg.param_id)
        index = self._param_index(name)
        if index is None:
            return
        spec = PARAMS[index]
        value = float(msg.param_value)
        if spec.read_only:
            self._say(mavlink.MAV_SEVERITY_WARNING, f"{name} is read only")
        elif not (math.isfinite(value) and spec.lo <= value <= spec.hi):
            self._say(mavlink.MAV_SEVERITY_WARNING, f"{name} {value:g} outside {spec.lo:g}..{spec.hi:g}")
        else:
            if name == "FS_GCS_ENABLE":
                value = float(round(value))
            if name == "SYSID_MYGCS":
                value = float(int(value))
            self.params[name] = value
            if name == "SR0_POSITION":
                self._pose_every = Every(value)
            elif name == "LDR_RATE_HZ":
                self._scan_every = Every(value)
        self._send_param(index)

    # ------------------------------------------------------------------ summary
    def counts(self) -> dict[str, object]:
        """Counters: commands, acks by result, targets, failsafes, scans, link and signing."""
        s = self.stats
        return {
            "commands": s.commands,
            "acks": dict(s.acks),
            "targets_accepted": s.targets_accepted,
            "targets_refused": s.targets_refused,
            "targets_ignored": s.targets_ignored,
            "targets_stale": s.targets_stale,
            "failsafes": s.failsafes,
            "scans_sent": s.scans_sent,
            "scans_failed": s.scans_failed,
            **self.mav.counts(),
        }
