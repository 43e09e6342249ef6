"""Which telemetry scans a station handed to its planner: the rule, packet by packet.

The tlog of a :class:`fleet.station.Station` holds every packet it sent and received, in
order, stamped with the station time of sending / receipt. :class:`VantageRule` replays
the station's observe cycle on those packets (a choice: mirror the station as it decides,
rather than guess from the robot's motion alone):

1. One observation is due at the start and after each new target.
2. A robot's target is the station's last absolute (``MAV_FRAME_LOCAL_NED``)
   ``SET_POSITION_TARGET_LOCAL_NED`` command to it, known to the station the moment it is
   sent, whether or not the vehicle's answer gets through a lossy link. A robot that never
   gets such a command (a log of another ground station, commanding in body or offset
   frames) follows what its vehicle accepted: its ``POSITION_TARGET_LOCAL_NED`` answers.
   Resends of the same target are not new targets. The station's last *new* command for a
   robot is when it "moved".
3. The robot has arrived when a received pose is at rest (speed and yaw rate under
   ``rest_speed_mps`` / ``rest_omega_radps``) within ``arrival_tolerance_m`` of the target
   (or the latest pose already is when the target is sent: the station sees that in its
   next update);
   when it has been at rest short of it for ``stall_timeout_s``; or at once when the vehicle reports ``Stopped short`` or refuses the target
   (``Target refused``, unless for being out of GUIDED or disarmed).
4. The observation is the first scan received after the arrival, taken at rest no earlier
   than the robot moved, within ``arrival_tolerance_m`` of where it came to rest. (The
   station handles the packets of one update before it checks arrival from poses, so a
   scan received in the same update as the arriving pose does not count; one received
   after a ``STATUSTEXT`` in the same update does.)
5. Before any target (and in a log with no station) the observation is the first scan at
   rest after moving.

Times: packet stamps (station clock) for "received" and "moved", the vehicles' own clocks
(``time_boot_ms`` / ``time_usec``) for poses and scans; in a simulated run both are sim
time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleet.mavlink_profile import mavlink

TARGET_MSG = "SET_POSITION_TARGET_LOCAL_NED"
ECHO_MSG = "POSITION_TARGET_LOCAL_NED"
#: Targets closer than this to the last one are resends of it, metres.
SAME_TARGET_M = 1e-3


@dataclass(frozen=True)
class RuleConfig:
    """The station's thresholds (defaults: :class:`fleet.station.StationConfig`'s)."""

    arrival_tolerance_m: float
    rest_speed_mps: float
    rest_omega_radps: float
    stall_timeout_s: float
    station_sysid: int


@dataclass
class _Robot:
    awaiting: bool = True
    target: np.ndarray | None = None  # the accepted (or commanded) target, ENU metres
    commanded: np.ndarray | None = None  # the station's last new command
    moved_s: float = -math.inf  # station time of that command
    rest_since_s: float | None = None
    arrived_at: tuple[float, int] | None = None  # (received stamp, record index)
    same_update_ok: bool = False  # the arrival came from a message, not from _follow
    rest_xy: np.ndarray | None = None
    latest_pose: Any = None


def _text(msg: Any) -> str:
    text = msg.text
    return text if isinstance(text, str) else bytes(text).decode("ascii", "replace")


class VantageRule:
    """Feed it the tlog's messages in order; it says which scans are vantage scans.

    ``by_answer`` lists robots whose targets are their vehicles' answers (robots the
    station never commanded in the absolute frame).
    """

    def __init__(self, cfg: RuleConfig, by_answer: set[int]) -> None:
        self.cfg = cfg
        self.by_answer = set(by_answer)
        self._robots: dict[int, _Robot] = {}
        self.targets: dict[int, list[tuple[float, float, float]]] = {}

    def _robot(self, robot: int) -> _Robot:
        return self._robots.setdefault(robot, _Robot())

    def _at_rest(self, pose: Any) -> bool:
        return pose.speed < self.cfg.rest_speed_mps and abs(pose.omega) < self.cfg.rest_omega_radps

    def _arrive(self, r: _Robot, stamp: float, index: int, *, same_update_ok: bool) -> None:
        r.arrived_at = (stamp, index)
        r.same_update_ok = same_update_ok
        r.rest_xy = None if r.latest_pose is None else r.latest_pose.xy

    # ---------------------------------------------------------------- packets
    def message(self, msg: Any, stamp: float, index: int) -> None:
        """A non-telemetry packet: commands, answers, vehicle texts."""
        kind = msg.get_type()
        src = msg.get_srcSystem()
        if kind == TARGET_MSG and src == self.cfg.station_sysid:
            robot = int(msg.target_system) - 1
            if robot < 0 or msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
                return
            xy = np.array([float(msg.y), float(msg.x)])  # NED -> ENU
            r = self._robot(robot)
            if r.commanded is None or np.hypot(*(xy - r.commanded)) > SAME_TARGET_M:
                r.commanded = xy
                r.moved_s = stamp
                r.rest_since_s = None
                if robot not in self.by_answer:
                    self._new_target(robot, r, xy, msg.time_boot_ms / 1000.0, stamp, index)
        elif kind == ECHO_MSG and src != self.cfg.station_sysid:
            robot = int(src) - 1
            if robot not in self.by_answer:
                return
            xy = np.array([float(msg.y), float(msg.x)])
            r = self._robot(robot)
            if r.target is None or np.hypot(*(xy - r.target)) > SAME_TARGET_M:
                self._new_target(robot, r, xy, msg.time_boot_ms / 1000.0, stamp, index)
        elif kind == "STATUSTEXT" and src != self.cfg.station_sysid:
            robot = int(src) - 1
            r = self._robots.get(robot)
            if r is None or not r.awaiting or r.target is None or r.arrived_at is not None:
                return
            text = _text(msg)
            refused = text.startswith("Target refused") and not (
                "GUIDED" in text or "disarmed" in text)
            if (text.startswith("Stopped short") and r.latest_pose is not None) or refused:
                self._arrive(r, stamp, index, same_update_ok=True)

    def _new_target(self, robot: int, r: _Robot, xy: np.ndarray, t_s: float, stamp: float,
                    index: int) -> None:
        r.target = xy
        r.awaiting = True
        r.arrived_at = None
        r.rest_since_s = None
        self.targets.setdefault(robot, []).append((t_s, float(xy[0]), float(xy[1])))
        # The station checks arrival every update with the latest pose it has: a robot
        # already at rest at its new target has arrived in the next update.
        pose = r.latest_pose
        if pose is not None and self._at_rest(pose) and \
                math.hypot(pose.x - xy[0], pose.y - xy[1]) <= self.cfg.arrival_tolerance_m:
            self._arrive(r, stamp, index, same_update_ok=False)

    def pose(self, robot: int, pose: Any, stamp: float, index: int) -> None:
        """A pose the decoder completed from a received packet."""
        r = self._robot(robot)
        r.latest_pose = pose
        if not r.awaiting or r.target is None or r.arrived_at is not None:
            return
        rest = self._at_rest(pose)
        if rest and math.hypot(pose.x - r.target[0], pose.y - r.target[1]) <= self.cfg.arrival_tolerance_m:
            self._arrive(r, stamp, index, same_update_ok=False)
        elif rest:
            if r.rest_since_s is None:
                r.rest_since_s = stamp
            elif stamp - r.rest_since_s >= self.cfg.stall_timeout_s:
                self._arrive(r, stamp, index, same_update_ok=False)
        else:
            r.rest_since_s = None

    def scan(self, robot: int, scan: Any, pose_at_scan: Any, stamp: float, index: int) -> bool:
        """A scan the decoder completed; True when it is the robot's next vantage scan."""
        r = self._robot(robot)
        at_rest = pose_at_scan is not None and self._at_rest(pose_at_scan)
        if r.target is None:
            if not at_rest:
                r.awaiting = True
                return False
            if r.awaiting:
                r.awaiting = False
                return True
            return False
        if not (r.awaiting and r.arrived_at is not None and at_rest):
            return False
        got_stamp, got_index = r.arrived_at
        later = stamp > got_stamp or (r.same_update_ok and index > got_index)
        if not later or scan.t_s < r.moved_s:
            return False
        if r.rest_xy is not None and math.hypot(*(pose_at_scan.xy - r.rest_xy)) > self.cfg.arrival_tolerance_m:
            return False
        r.awaiting = False
        return True
