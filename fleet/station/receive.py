"""What the station does with each message it receives."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fleet.frames import ned_to_enu
from fleet.mavlink_profile import VEHICLE_COMPID, RoverMode, mavlink
from fleet.station.base import StationBase
from fleet.station.telemetry import PoseSample
from fleet.station.track import POSE_TIME_QUANTUM_S, EventKind, Phase, RobotTrack, mode_name
from perception.scan import Scan


class ReceiveMixin(StationBase):
    """Heartbeats, answers, status texts, poses and scans, for :class:`fleet.station.Station`."""

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        sysid = msg.get_srcSystem()
        if kind == "HEARTBEAT":
            self._heartbeat(msg)
            return
        track = self.robots.get(sysid)
        if track is None or track.phase == Phase.LOST:
            return
        for sample in self.decoder.feed(msg):
            if isinstance(sample, PoseSample):
                track.pose = sample
                if track.fresh:
                    track.fresh = False
                    track.arrived_s = max(track.arrived_s, sample.t_s)
                self._progress(track, sample)
            else:
                self._scan(track, sample.scan)
        if kind == "COMMAND_ACK":
            if msg.target_system not in (0, self.config.sysid):
                return
            p = self._resolve(sysid, "cmd", lambda p: p.key[1] == msg.command)
            if p is not None and msg.result == mavlink.MAV_RESULT_ACCEPTED:
                # Believe the ack until the next heartbeats confirm it, and do not reissue
                # the command meanwhile.
                track.settle_until_s[msg.command] = self._t_s + self.config.command_timeout_s
                if msg.command == mavlink.MAV_CMD_DO_SET_MODE and track.mode != int(p.msg.param2):
                    track.mode = int(p.msg.param2)
                    self._event(EventKind.MODE, track.robot, f"{mode_name(track.mode)} (acknowledged)")
                elif msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and track.armed != bool(p.msg.param1):
                    track.armed = bool(p.msg.param1)
                    self._event(EventKind.ARMED, track.robot, "armed (acknowledged)" if track.armed else "disarmed")
            elif p is not None:
                self._counts["command_rejections"] += 1
                self._event(EventKind.COMMAND_REJECTED, track.robot,
                            f"command {msg.command} result {msg.result}", level="WARN")
        elif kind == "POSITION_TARGET_LOCAL_NED":
            x, y = (float(c) for c in ned_to_enu(np.array([msg.x, msg.y])))
            p = self._resolve(sysid, "target",
                              lambda p: math.hypot(p.key[1] - x, p.key[2] - y) < 0.01)
            if p is not None:
                track.target_accepted = True
                track.moved_s = msg.time_boot_ms / 1000.0  # the vehicle's clock
                self._counts["targets_accepted"] += 1
                self._event(EventKind.TARGET_ACCEPTED, track.robot, f"({x:.2f}, {y:.2f})")
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else bytes(msg.text).decode("ascii", "replace")
            self._event(EventKind.VEHICLE_TEXT, track.robot, text)
            if text.startswith("Stopped short") and track.phase == Phase.MOVING and track.pose is not None:
                self._counts["stalls"] += 1
                self._event(EventKind.STALLED, track.robot, text, level="WARN")
                self._finish_move(track, track.pose.t_s)
            if text.startswith("Target refused"):
                p = self._resolve(sysid, "target", lambda p: True)
                if p is not None and track.phase == Phase.MOVING:
                    self._counts["targets_refused"] += 1
                    self._event(EventKind.TARGET_REFUSED, track.robot, text, level="WARN")
                    track.target_sent = False
                    if "GUIDED" in text or "disarmed" in text:
                        # it fell back to HOLD (failsafe) or was disarmed: the target is
                        # sent again once the vehicle is GUIDED and armed again
                        track.mode = None if "GUIDED" in text else track.mode
                        track.armed = False if "disarmed" in text else track.armed
                    else:
                        self._abandon_move(track, "target refused")

    def _heartbeat(self, msg: Any) -> None:
        sysid = msg.get_srcSystem()
        if msg.type == mavlink.MAV_TYPE_GCS or msg.get_srcComponent() != VEHICLE_COMPID:
            return
        if not 1 <= sysid <= 254:
            return
        n = self.config.n_robots
        if n is not None and sysid > n:
            return
        track = self.robots.get(sysid)
        if track is None:
            if self._planning and n is None:
                return  # late arrivals are not added to a running plan
            track = RobotTrack(sysid=sysid, robot=sysid - 1, last_heartbeat_s=self._t_s,
                               await_since_s=self._t_s)
            self.robots[sysid] = track
            self._event(EventKind.DISCOVERED, track.robot, f"system {sysid} type {msg.type}")
            # ArduPilot streams telemetry only when asked; simulated vehicles ignore this.
            self._send(mavlink.MAVLink_request_data_stream_message(
                sysid, VEHICLE_COMPID, mavlink.MAV_DATA_STREAM_ALL, 10, 1))
        if track.phase == Phase.LOST:
            back = self._rejoin(track)
            if back is None:
                return
            track = back
        track.last_heartbeat_s = self._t_s
        armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if msg.custom_mode != track.mode:
            was_guided = track.mode == RoverMode.GUIDED
            track.mode = int(msg.custom_mode)
            name = mode_name(track.mode)
            self._event(EventKind.MODE, track.robot, name)
            if was_guided and track.phase == Phase.MOVING:
                self._event(EventKind.FAILSAFE, track.robot, f"left GUIDED for {name}", level="WARN")
                track.target_sent = False  # resend once it is GUIDED again
        if armed != track.armed:
            track.armed = armed
            self._event(EventKind.ARMED, track.robot, "armed" if armed else "disarmed")
            if not armed and track.phase == Phase.MOVING:
                track.target_sent = False

    def _rejoin(self, track: RobotTrack) -> RobotTrack | None:
        """A lost robot is heard again: a fresh track that waits for its scan where it
        stands (the vehicle may have restarted, its clock with it), the planner told it is
        back; None when the planner cannot take robots back (it stays lost)."""
        if track.unrestorable:
            return None
        restore = getattr(self.planner, "restore_robot", None)
        if restore is None or restore(track.robot) is False:
            track.unrestorable = True
            self._event(EventKind.VEHICLE_TEXT, track.robot,
                        "heard again, but the planner cannot take a lost robot back", level="WARN")
            return None
        self.decoder.forget(track.sysid)
        back = RobotTrack(sysid=track.sysid, robot=track.robot, last_heartbeat_s=self._t_s,
                          await_since_s=self._t_s, observations=track.observations)
        self.robots[track.sysid] = back
        self._asked = None
        self._counts["rejoins"] += 1
        silent = self._t_s - track.last_heartbeat_s
        self._event(EventKind.REJOINED, track.robot, "heard again" + (
            f" after {silent:.1f} s" if math.isfinite(silent) else " (never heard before)")
            + "; it observes where it stands, then takes work")
        return back

    def _scan(self, track: RobotTrack, scan: Scan) -> None:
        track.scan = scan
        # The first complete scan taken at rest, where the robot came to rest, no earlier
        # (on the vehicle's clock) than the pose that showed the arrival: which scan that is
        # depends on the vehicle's messages alone, not on how they were batched in transit.
        # (pose times come in whole milliseconds, scan times in microseconds)
        if track.phase != Phase.AWAIT_SCAN or track.fresh or scan.t_s < track.arrived_s - POSE_TIME_QUANTUM_S:
            return
        pose = self.decoder.pose_at(track.sysid, scan.t_s)
        if pose is None or not self._at_rest(pose):
            return
        if track.rest_xy is not None and float(np.hypot(*(pose.xy - track.rest_xy))) > self.config.arrival_tolerance_m:
            return
        track.observation = scan
        track.phase = Phase.READY
        self._event(EventKind.OBSERVED, track.robot, f"scan at {scan.t_s:.2f} s from ({scan.pose[0]:.2f}, {scan.pose[1]:.2f})")
