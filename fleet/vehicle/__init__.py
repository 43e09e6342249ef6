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
Once a ground station heartbeat (from ``SYSID_MYGCS``) has been heard, ``FS_GCS_TIMEOUT``
seconds without one switch the vehicle to HOLD and stop the body (unless
``FS_GCS_ENABLE`` is 0). It stays in HOLD until commanded to GUIDED again. All times are
sim time. The names and the 5 s default are those of current ArduPilot vehicles (Copter,
Sub: ``FS_GCS_TIMEOUT``, "GCS failsafe timeout", 5 s); Rover up to 4.6 times its GCS
failsafe with ``FS_TIMEOUT``, 1.5 s, which one late heartbeat of a ground station sending
at 1 Hz (MAVProxy) on a loaded machine trips. Set ``FS_GCS_TIMEOUT`` to 1.5 for the
earlier behaviour, unchanged.

Parameters (``PARAM_REQUEST_LIST`` / ``PARAM_REQUEST_READ`` / ``PARAM_SET``, REAL32)
-------------------------------------------------------------------------------------
==============  =========  ============  ================================================
name            default    range         meaning
==============  =========  ============  ================================================
WP_SPEED        0.5        0.01..5       cruise speed handed to the body, m/s
WP_RADIUS       0.1        0.01..10      arrival radius the station is told about, m
FS_GCS_TIMEOUT  5          0.1..120      ground station heartbeat timeout, s
FS_GCS_ENABLE   1          0..1          1: the failsafe is on (HOLD), 0: off
LDR_RATE_HZ     2          0.1..50       scans sent per second
SR0_POSITION    10         0.1..50       LOCAL_POSITION_NED / ATTITUDE rate, Hz
SYSID_MYGCS     255        1..255        system id whose heartbeat feeds the failsafe
SYSID_THISMAV   sysid      read only     this vehicle's system id
==============  =========  ============  ================================================
A ``PARAM_SET`` outside the range, or of a read-only parameter, leaves the value unchanged
and is answered with the current value and a ``STATUSTEXT``; unknown names are ignored.
"""


from fleet.vehicle.body import Body, BodyState
from fleet.vehicle.config import PARAMS, Param, VehicleConfig
from fleet.vehicle.core import Vehicle
from fleet.vehicle.state import VehicleStats
from fleet.vehicle.targets import STALE_TARGET_WINDOW_MS

__all__ = [
    "PARAMS",
    "STALE_TARGET_WINDOW_MS",
    "Body",
    "BodyState",
    "Param",
    "Vehicle",
    "VehicleConfig",
    "VehicleStats",
]
