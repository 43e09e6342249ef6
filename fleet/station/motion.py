"""The station's side of a move: mode and arming, targets and waypoints, arrival, stalls,
and the wait for the scan taken at rest."""

from __future__ import annotations

import math

import numpy as np

from fleet.frames import enu_to_ned
from fleet.mavlink_profile import TYPE_MASK_POSITION_XY, VEHICLE_COMPID, RoverMode, mavlink, time_boot_ms
from fleet.station.base import StationBase
from fleet.station.telemetry import PoseSample
from fleet.station.track import EventKind, Phase, RobotTrack


class MotionMixin(StationBase):
    """Per-robot management of a move, for :class:`fleet.station.Station`."""

    def _manage(self, track: RobotTrack) -> None:
        if track.phase == Phase.LOST:
            return
        cfg = self.config
        if self._t_s - track.last_heartbeat_s > cfg.lost_timeout_s:
            track.phase = Phase.LOST
            self._pending = [p for p in self._pending if p.sysid != track.sysid]
            self.planner.remove_robot(track.robot)
            self._asked = None
            self._event(EventKind.LOST, track.robot,
                        f"no heartbeat for {self._t_s - track.last_heartbeat_s:.1f} s", level="WARN")
            return
        if track.mode is None:
            return
        settle = track.settle_until_s
        if track.mode != RoverMode.GUIDED:
            if self._t_s >= settle.get(mavlink.MAV_CMD_DO_SET_MODE, -math.inf):
                self._command(track, ("cmd", mavlink.MAV_CMD_DO_SET_MODE), mavlink.MAVLink_command_long_message(
                    track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_DO_SET_MODE, 0,
                    mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(RoverMode.GUIDED), 0, 0, 0, 0, 0))
        elif not track.armed and self._t_s >= settle.get(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, -math.inf):
            self._command(track, ("cmd", mavlink.MAV_CMD_COMPONENT_ARM_DISARM), mavlink.MAVLink_command_long_message(
                track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        if track.phase == Phase.MOVING:
            self._follow(track)
        elif track.phase == Phase.AWAIT_SCAN:
            self._ask_for_scan(track)

    def _ask_for_scan(self, track: RobotTrack) -> None:
        pose = track.pose
        if pose is None or not self._at_rest(pose):
            return
        since = max(track.await_since_s, track.scan_requested_s)
        if self._t_s - since < self.config.scan_request_s:
            return
        track.scan_requested_s = self._t_s
        self._counts["scan_requests"] += 1
        self._send(mavlink.MAVLink_command_long_message(
            track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
            mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE, 0, 0, 0, 0, 0, 0))

    def _follow(self, track: RobotTrack) -> None:
        """Send the current waypoint when it has not been sent (or must be sent again)."""
        goal = track.goal
        if goal is not None and not track.target_sent and track.guided_and_armed:
            self._send_target(track, goal)

    def _progress(self, track: RobotTrack, pose: PoseSample) -> None:
        """Waypoints, arrival and stalls, judged on each pose sample as it is decoded.

        Only samples the vehicle took once it had the current target count (its answer's
        ``time_boot_ms``, on the vehicle's clock), so that a pose in flight when the target
        was sent never passes for progress, and each decision is a function of the
        vehicle's own telemetry stream, whatever its timing on the way.
        """
        goal = track.goal
        if track.phase != Phase.MOVING or goal is None or not track.target_accepted \
                or pose.t_s < track.moved_s:
            return
        cfg = self.config
        final = len(track.waypoints) == 1
        dist = float(np.hypot(*(pose.xy - goal)))
        rest = self._at_rest(pose)
        if not final and dist <= cfg.waypoint_tolerance_m:
            track.waypoints.pop(0)
            track.target_sent = False
            self._send_target(track, track.waypoints[0])
            return
        if final and dist <= cfg.arrival_tolerance_m and rest:
            self._counts["arrivals"] += 1
            self._event(EventKind.ARRIVED, track.robot, f"({pose.x:.2f}, {pose.y:.2f}), {dist:.3f} m off")
            self._finish_move(track, pose.t_s)
            return
        if rest:
            if track.rest_since_s is None:
                track.rest_since_s = pose.t_s
            elif pose.t_s - track.rest_since_s >= cfg.stall_timeout_s:
                self._counts["stalls"] += 1
                self._event(EventKind.STALLED, track.robot,
                            f"at rest {dist:.2f} m from ({goal[0]:.2f}, {goal[1]:.2f})", level="WARN")
                self._finish_move(track, pose.t_s)
        else:
            track.rest_since_s = None

    def _send_target(self, track: RobotTrack, goal: np.ndarray) -> None:
        x, y = float(goal[0]), float(goal[1])
        north, east = (float(c) for c in enu_to_ned(np.array([x, y])))
        msg = mavlink.MAVLink_set_position_target_local_ned_message(
            time_boot_ms(self._t_s), track.sysid, VEHICLE_COMPID, mavlink.MAV_FRAME_LOCAL_NED,
            TYPE_MASK_POSITION_XY, north, east, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._pending = [p for p in self._pending if not (p.sysid == track.sysid and p.key[0] == "target")]
        self._command(track, ("target", x, y), msg)
        track.target_sent = True
        track.target_accepted = False
        track.moved_s = math.inf  # until the vehicle answers with its own time
        track.rest_since_s = None
        self._counts["targets_sent"] += 1
        self._event(EventKind.TARGET_SENT, track.robot, f"({x:.2f}, {y:.2f})")

    def _finish_move(self, track: RobotTrack, arrived_s: float) -> None:
        """Wait for a scan taken no earlier than ``arrived_s`` (vehicle clock)."""
        track.phase = Phase.AWAIT_SCAN
        track.arrived_s = arrived_s
        track.await_since_s = self._t_s
        track.rest_xy = track.pose.xy if track.pose is not None else None
        track.waypoints = []
        track.target_sent = False
        track.rest_since_s = None
        self._pending = [p for p in self._pending if not (p.sysid == track.sysid and p.key[0] == "target")]
        if self.config.wait_for_teammates:
            self._teammate_came_to_rest(track)

    def _teammate_came_to_rest(self, track: RobotTrack) -> None:
        """The scans of the others that are waiting to be handed over may show ``track``
        still on its way: each of them must come from a scan taken no earlier than its
        first pose received from now on."""
        for other in self.robots.values():
            if other is track or other.phase not in (Phase.AWAIT_SCAN, Phase.READY):
                continue
            if other.phase == Phase.READY:
                if other.observation is None:
                    continue  # already with the planner: an earlier round
                other.observation = None
                other.phase = Phase.AWAIT_SCAN
                other.await_since_s = self._t_s
                self._counts["observations_retaken"] += 1
            other.fresh = True

    def _abandon_move(self, track: RobotTrack, why: str) -> None:
        pose = track.pose
        self._finish_move(track, pose.t_s if pose is not None else -math.inf)
