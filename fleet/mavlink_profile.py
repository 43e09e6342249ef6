"""The project's MAVLink profile, and the one place that imports :mod:`pymavlink`.

Importing this module sets ``MAVLINK20=1`` in the process environment (only if it is not
set already) *before* :mod:`pymavlink.mavutil` is imported: pymavlink picks its wire
protocol from that variable when ``mavutil`` loads, and without it the MAVLink 1 dialect is
used. This is the only environment change the project makes; every other module reaches
pymavlink through the names exported here (``mavlink``, ``mavutil``).

Profile (each robot is an ArduPilot-Rover-like ground vehicle)
--------------------------------------------------------------
==========================  ====================================================
vehicle system id           1..N (robot index + 1), component 1 (autopilot)
station system id           255 (ArduPilot's default ground station id)
heartbeat                   1 Hz, ``MAV_TYPE_GROUND_ROVER``,
                            ``MAV_AUTOPILOT_ARDUPILOTMEGA``, Rover mode numbers
pose telemetry              ``LOCAL_POSITION_NED`` + ``ATTITUDE`` at 10 Hz
scan telemetry              ``OBSTACLE_DISTANCE``, 72 sectors a message (layout below);
                            ``MAV_CMD_REQUEST_MESSAGE`` for it sends the last scan again
commands                    ``COMMAND_LONG`` (answered by ``COMMAND_ACK``),
                            ``SET_POSITION_TARGET_LOCAL_NED`` (answered by
                            ``POSITION_TARGET_LOCAL_NED`` when accepted)
==========================  ====================================================
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from perception.scan import Scan, wrap_angle

# pymavlink reads MAVLINK20 when mavutil is first imported: set it before that import.
os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402

mavlink = mavutil.mavlink
"""The MAVLink 2 ``ardupilotmega`` dialect module (message classes and constants)."""

if float(mavlink.WIRE_PROTOCOL_VERSION) != 2.0:  # pragma: no cover - environment guard
    raise ImportError(
        "pymavlink loaded the MAVLink 1 dialect: MAVLINK20 was set to a false value before "
        "fleet.mavlink_profile was imported"
    )

STATION_SYSID = 255
"""System id of the ground station (ArduPilot's default ``SYSID_MYGCS``)."""
STATION_COMPID = mavlink.MAV_COMP_ID_MISSIONPLANNER
"""Component id the station sends from (190, what ground stations use)."""
VEHICLE_COMPID = mavlink.MAV_COMP_ID_AUTOPILOT1
"""Component id of every vehicle's autopilot (1)."""

SECTORS_PER_MESSAGE = 72
"""Range sectors carried by one ``OBSTACLE_DISTANCE`` message (fixed by the message)."""
DISTANCE_UNKNOWN = 65535
"""``OBSTACLE_DISTANCE`` sector value meaning 'no data for this sector' (UINT16_MAX)."""

TYPE_MASK_POSITION = 3576
"""Position-only type mask (velocity, acceleration, yaw and yaw rate ignored)."""
TYPE_MASK_POSITION_XY = 3580
"""Position-only type mask that also ignores z: what the station sends."""
POS_IGNORE = 0b111
VEL_IGNORE = 0b111 << 3
ACC_IGNORE = 0b111 << 6
FORCE_SET = 1 << 9
YAW_IGNORE = 1 << 10
YAW_RATE_IGNORE = 1 << 11

FORCE_ARM_MAGIC = 21196
"""``param2`` of ``MAV_CMD_COMPONENT_ARM_DISARM`` that forces arming/disarming."""

SENSORS_PRESENT = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_AHRS | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | mavlink.MAV_SYS_STATUS_SENSOR_PROXIMITY
)
"""``SYS_STATUS`` sensors a simulated rover has (present and enabled): the inertial sensors
behind its heading and yaw rate, its attitude estimate, motors, position control and the
LIDAR (proximity)."""
SENSORS_HEALTHY = SENSORS_PRESENT | (
    mavlink.MAV_SYS_STATUS_GEOFENCE | mavlink.MAV_SYS_STATUS_TERRAIN | mavlink.MAV_SYS_STATUS_LOGGING
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
)
"""``SYS_STATUS`` health bits: the sensors present, and the subsystems a rover does not have
but that have not failed. MAVLink has no "not applicable": like ArduPilot, which reports an
absent fence as healthy, the bit says "no failure", because ground stations test health
bits alone (MAVProxy's fence module announced a fence breach when the geofence bit was
clear, and its warning module checks the compass, airspeed, terrain and logging bits)."""


class RoverMode(IntEnum):
    """ArduPilot Rover's custom mode numbers (``HEARTBEAT.custom_mode``)."""

    MANUAL = 0
    ACRO = 1
    STEERING = 3
    HOLD = 4
    LOITER = 5
    FOLLOW = 6
    SIMPLE = 7
    DOCK = 8
    CIRCLE = 9
    AUTO = 10
    RTL = 11
    SMART_RTL = 12
    GUIDED = 15
    INITIALISING = 16


SUPPORTED_MODES = frozenset({RoverMode.MANUAL, RoverMode.HOLD, RoverMode.GUIDED})
"""Modes a simulated vehicle can enter. MANUAL has no RC input here, so it stops like HOLD."""


class Every:
    """A fixed-rate schedule on sim time (no drift; skips missed slots)."""

    def __init__(self, rate_hz: float) -> None:
        self.period_s = 1.0 / rate_hz
        self.next_s: float | None = None

    def due(self, t_s: float) -> bool:
        if self.next_s is None or t_s + 1e-9 >= self.next_s:
            base = t_s if self.next_s is None else self.next_s
            self.next_s = base + self.period_s
            if self.next_s <= t_s:
                self.next_s = t_s + self.period_s
            return True
        return False


def new_mav(sysid: int, compid: int) -> mavlink.MAVLink:
    """A MAVLink 2 encoder/decoder for ``(sysid, compid)`` with robust parsing on.

    Its ``file`` is ``None``: callers ``pack`` messages themselves and never call
    ``mav.send``. With ``robust_parsing`` a bad prefix, CRC or signature gives a
    ``BAD_DATA`` message instead of raising.
    """
    if not 0 <= sysid <= 255 or not 0 <= compid <= 255:
        raise ValueError(f"MAVLink ids must be in 0..255, got sysid={sysid} compid={compid}")
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.robust_parsing = True
    return mav


def time_boot_ms(t_s: float) -> int:
    """Sim time (s) as MAVLink ``time_boot_ms`` (uint32, wraps like a real autopilot's)."""
    return int(round(t_s * 1000.0)) & 0xFFFFFFFF


def time_usec(t_s: float) -> int:
    """Sim time (s) as MAVLink ``time_usec`` (uint64 microseconds)."""
    return max(0, int(round(t_s * 1e6)))


def is_for(msg: object, sysid: int, compid: int) -> bool:
    """Whether a message's target (if it has one) is us or the broadcast address 0.

    ArduPilot accepts broadcast targets (system 0, component 0), which is also what
    ground stations send before they know the vehicle.
    """
    target_system = getattr(msg, "target_system", None)
    if target_system is not None and target_system not in (0, sysid):
        return False
    target_component = getattr(msg, "target_component", None)
    if target_component is not None and target_component not in (0, compid):
        return False
    return True


# --------------------------------------------------------------------------------------
# Scans as OBSTACLE_DISTANCE
# --------------------------------------------------------------------------------------
#
# A scan is laid out on a whole turn of equal sectors, clockwise in the body FRD frame
# (angle = -CCW sensor angle), starting at the clockwise-first beam. Sector s of message k
# points at  angle_offset_k + s * increment_f  degrees, with angle_offset_k =
# angle_offset_0 + 72 k increment_f (not wrapped, so offsets increase through a scan). A
# turn has 360 / increment_f sectors (the increment must divide 360 degrees) and
# ceil(turn / 72) messages, all with the scan's time_usec; sectors without a beam (a
# limited field of view, the tail of the last message) are UINT16_MAX. The receiver knows
# from increment_f alone how many messages make a scan, so it can tell complete scans from
# incomplete ones. Ranges are centimetres; max_distance + 1 means "no return"; a sensor
# without a maximum range (inf) is sent with max_distance = 65533.

NO_MAX_RANGE_CM = 65533

#: The range quantum of ``OBSTACLE_DISTANCE``: one centimetre, metres.
RANGE_QUANTUM_M = 0.01
#: The standard deviation of the rounding to it, ``RANGE_QUANTUM_M / sqrt(12)`` (an error
#: spread evenly over one quantum), metres: 2.9 mm, more than a good LIDAR's own noise,
#: and the whole noise of a scan from an ideal sensor once the link has carried it.
RANGE_QUANTUM_SIGMA_M = RANGE_QUANTUM_M / math.sqrt(12.0)


def _scan_layout(angles: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Beam order (clockwise), increment (deg) and sectors per turn of a uniform scan."""
    n = angles.shape[0]
    order = np.argsort(angles, kind="stable")[::-1]  # descending CCW = ascending clockwise
    if n == 1:
        return order, 360.0, 1
    steps = np.diff(angles[order[::-1]])
    inc = float(np.mean(steps))
    bad = np.flatnonzero(np.abs(steps - inc) > 1e-6 + 1e-4 * inc)
    if not inc > 0 or bad.size:
        i = int(bad[0]) if bad.size else 0
        raise ValueError(
            f"scan angles must be equally spaced to be sent as OBSTACLE_DISTANCE; "
            f"step {i} is {np.degrees(steps[i]):.6f} deg, the mean is {np.degrees(inc):.6f} deg"
        )
    inc_deg = float(np.degrees(inc))
    turn = int(round(360.0 / inc_deg))
    if abs(turn * inc_deg - 360.0) > 1e-3 * inc_deg or turn < n:
        raise ValueError(
            f"the scan increment {inc_deg:.6f} deg must divide 360 deg (and the scan fit in "
            f"one turn) to be sent as OBSTACLE_DISTANCE; got {n} beams"
        )
    return order, 360.0 / turn, turn


def scan_to_messages(scan: Scan, sensor_type: int | None = None) -> list[mavlink.MAVLink_obstacle_distance_message]:
    """Encode a :class:`perception.Scan` as ``OBSTACLE_DISTANCE`` messages (see above).

    Raises
    ------
    ValueError
        If the beams are not equally spaced or their increment does not divide 360 deg.
    """
    angles = np.asarray(scan.angles, dtype=float)
    if angles.size == 0:
        raise ValueError("scan_to_messages: the scan has no beams")
    order, inc_deg, turn = _scan_layout(angles)
    max_cm = NO_MAX_RANGE_CM if not math.isfinite(scan.max_range_m) else int(min(round(scan.max_range_m * 100), NO_MAX_RANGE_CM))
    min_cm = int(min(round(scan.min_range_m * 100), max_cm))
    r = np.asarray(scan.ranges, dtype=float)[order]
    cm = np.full(r.shape, max_cm + 1, dtype=np.int64)
    finite = np.isfinite(r) & (r * 100 <= max_cm + 0.5)
    cm[finite] = np.clip(np.round(r[finite] * 100), 0, max_cm).astype(np.int64)
    n_msgs = -(-turn // SECTORS_PER_MESSAGE)
    sectors = np.full(n_msgs * SECTORS_PER_MESSAGE, DISTANCE_UNKNOWN, dtype=np.int64)
    sectors[: cm.size] = cm
    base_deg = float(-np.degrees(angles[order[0]]))
    base_deg = (base_deg + 180.0) % 360.0 - 180.0
    t_us = time_usec(scan.t_s)
    kind = mavlink.MAV_DISTANCE_SENSOR_LASER if sensor_type is None else sensor_type
    out = []
    for k in range(n_msgs):
        chunk = sectors[k * SECTORS_PER_MESSAGE : (k + 1) * SECTORS_PER_MESSAGE]
        out.append(
            mavlink.MAVLink_obstacle_distance_message(
                t_us, kind, [int(v) for v in chunk], max(1, min(255, int(round(inc_deg)))),
                min_cm, max_cm, inc_deg, base_deg + k * SECTORS_PER_MESSAGE * inc_deg,
                mavlink.MAV_FRAME_BODY_FRD,
            )
        )
    return out


@dataclass(frozen=True)
class ScanSectors:
    """A reassembled scan without its pose: what ``OBSTACLE_DISTANCE`` carries.

    ``angles (k,)`` sensor-frame rad CCW, ascending in ``[-pi, pi)``; ``ranges (k,)`` metres
    (``inf`` = no return); ``t_s`` the scan's sim time; ``min_range_m``, ``max_range_m``.
    """

    angles: np.ndarray
    ranges: np.ndarray
    t_s: float
    min_range_m: float
    max_range_m: float


def messages_per_scan(msg: object) -> int:
    """How many ``OBSTACLE_DISTANCE`` messages make the scan ``msg`` belongs to."""
    inc = _increment_deg(msg)
    turn = int(round(360.0 / inc))
    return -(-turn // SECTORS_PER_MESSAGE)


def _increment_deg(msg: object) -> float:
    inc = float(getattr(msg, "increment_f", 0.0) or 0.0)
    if not inc > 0:
        inc = float(getattr(msg, "increment", 0))
    if not (math.isfinite(inc) and 0.0 < inc <= 360.0):
        raise ValueError(f"OBSTACLE_DISTANCE increment {inc!r} deg is not in (0, 360]")
    return 360.0 / round(360.0 / inc)


def messages_to_sectors(msgs: Sequence[object]) -> ScanSectors:
    """Reassemble one scan from all its ``OBSTACLE_DISTANCE`` messages (any order).

    Raises
    ------
    ValueError
        If the messages are not exactly one complete scan (wrong count, differing
        ``time_usec`` / increment / range limits, offsets not 72 sectors apart, frame not
        ``MAV_FRAME_BODY_FRD``).
    """
    if not msgs:
        raise ValueError("messages_to_sectors: no messages")
    first = msgs[0]
    inc = _increment_deg(first)
    need = messages_per_scan(first)
    if len(msgs) != need:
        raise ValueError(f"OBSTACLE_DISTANCE scan at {first.time_usec} us has {len(msgs)} of {need} messages")
    for m in msgs:
        if (m.time_usec, m.min_distance, m.max_distance) != (first.time_usec, first.min_distance, first.max_distance):
            raise ValueError(f"OBSTACLE_DISTANCE messages of one scan disagree ({m.time_usec} us)")
        if abs(_increment_deg(m) - inc) > 1e-9 or m.frame != mavlink.MAV_FRAME_BODY_FRD:
            raise ValueError(f"OBSTACLE_DISTANCE at {m.time_usec} us: increment or frame differs")
    ordered = sorted(msgs, key=lambda m: m.angle_offset)
    base = float(ordered[0].angle_offset)
    span = SECTORS_PER_MESSAGE * inc
    for k, m in enumerate(ordered):
        if abs(float(m.angle_offset) - (base + k * span)) > 1e-3:
            raise ValueError(f"OBSTACLE_DISTANCE at {m.time_usec} us: angle offsets are not {span} deg apart")
    turn = int(round(360.0 / inc))
    values = np.concatenate([np.asarray(m.distances, dtype=np.int64) for m in ordered])[:turn]
    max_cm = int(first.max_distance)
    keep = values != DISTANCE_UNKNOWN
    keep &= values <= max_cm + 1
    idx = np.flatnonzero(keep)
    ranges = values[idx].astype(float) / 100.0
    ranges[values[idx] == max_cm + 1] = np.inf
    cw_deg = base + idx * inc
    angles = wrap_angle(-np.radians(cw_deg))
    order = np.argsort(angles, kind="stable")
    return ScanSectors(
        angles=angles[order],
        ranges=ranges[order],
        t_s=first.time_usec / 1e6,
        min_range_m=int(first.min_distance) / 100.0,
        max_range_m=math.inf if max_cm >= NO_MAX_RANGE_CM else max_cm / 100.0,
    )
