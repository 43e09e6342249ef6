"""The ground side: discovers vehicles, turns telemetry into scans, runs a planner, commands.

``Station(planner, link_end, config)``; call ``station.update(t_s)`` with sim time (as often
as the vehicles, or at 50 Hz or more). It speaks only MAVLink over ``link_end``, so the same
station drives simulated vehicles on a :class:`fleet.link.SimLink` or real ones over a
:class:`fleet.link.UrlLink`.

Robot index ``r`` of the planner is vehicle system id ``r + 1``.

What it does each update
------------------------
1. Reads telemetry: heartbeats (discovery, mode, armed), ``COMMAND_ACK``,
   ``POSITION_TARGET_LOCAL_NED`` (a target was accepted), ``STATUSTEXT``, and poses and scans
   through :class:`TelemetryDecoder`.
2. Sends its own heartbeat at 1 Hz as system 255.
3. Per robot: declares it lost when its heartbeat has been silent ``lost_timeout_s``
   (``planner.remove_robot``); puts it in GUIDED and arms it (``COMMAND_LONG``, retried);
   sends targets (``SET_POSITION_TARGET_LOCAL_NED``, ``MAV_FRAME_LOCAL_NED``, type mask 3580),
   one waypoint at a time when ``follow_waypoints``.
4. On each pose sample as it is decoded (not once an update), and only on samples the
   vehicle took after its answer to the current target (``time_boot_ms``): intermediate
   waypoints are passed within ``waypoint_tolerance_m``; the robot has arrived within
   ``arrival_tolerance_m`` of the final target and at rest; a robot at rest short of its
   target for ``stall_timeout_s`` of the vehicle's time, or one that reports "Stopped
   short", is treated as arrived where it stands.
5. After arrival it waits for a complete scan taken at rest where the robot came to rest,
   no earlier than the arriving pose on the vehicle's clock (asking the vehicle every
   ``scan_request_s`` to send its newest scan again, which fills in messages lost on the
   way), and marks the robot ready. When a robot comes to rest, the others' scans not yet
   handed over are set aside for ones taken after it (``wait_for_teammates``). Once no
   live robot is on its way or waiting for its scan, the accepted scans go to ``planner.observe`` in robot order
   (``observe_together``), and ``planner.next_targets(ready)`` is asked after every new
   observation and lost robot.

Times of the vehicles (poses, scans, target answers) are never compared with the
station's own clock: behind a real link the two start at different moments. So which
scan is a robot's observation, and what the planner is told in which order, depend only on
what each vehicle sent, not on how its messages were delayed or batched on the way.

A vehicle that refuses a target because it is not GUIDED or not armed (a failsafe HOLD)
is put back in GUIDED, armed, and sent the target again; any other refusal ends the move
where the robot stands (it observes from there and the planner decides again). A robot
declared lost is still listened for: when its heartbeat is heard again it rejoins (put back
in GUIDED and armed where it stands, it observes from there and the planner, given it back
with ``restore_robot``, gives it work); with every robot lost, the station gives up after
``no_robots_timeout_s``.

Every command is resent after ``command_timeout_s`` without its answer, up to
``command_tries`` sends in all (the MAVLink command protocol's 1.5 s and 5 tries); targets
count as answered by the vehicle's ``POSITION_TARGET_LOCAL_NED`` echo, or refused by a
``STATUSTEXT`` starting with "Target refused". What happened is appended to
:attr:`Station.events` (:class:`StationEvent`).
"""

from fleet.station.config import StationConfig
from fleet.station.core import Station
from fleet.station.end import describe_end, done_text, planner_end
from fleet.station.telemetry import PoseSample, ScanSample, TelemetryDecoder
from fleet.station.track import POSE_TIME_QUANTUM_S, EventKind, Phase, RobotTrack, StationEvent

__all__ = [
    "POSE_TIME_QUANTUM_S",
    "EventKind",
    "Phase",
    "PoseSample",
    "RobotTrack",
    "ScanSample",
    "Station",
    "StationConfig",
    "StationEvent",
    "TelemetryDecoder",
    "describe_end",
    "done_text",
    "planner_end",
]
