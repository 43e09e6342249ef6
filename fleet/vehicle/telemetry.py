"""What a vehicle sends on its own: heartbeat, status, pose, home, scans."""

from __future__ import annotations

import logging
import math

import numpy as np

from fleet.frames import enu_to_ned, yaw_enu_to_ned
from fleet.mavlink_profile import (
    SENSORS_HEALTHY,
    SENSORS_PRESENT,
    Every,
    RoverMode,
    mavlink,
    scan_to_messages,
    time_boot_ms,
    time_usec,
)
from fleet.vehicle.state import VehicleBase
from perception.scan import Scan

log = logging.getLogger(__name__)


class TelemetryMixin(VehicleBase):
    """Telemetry messages and their schedule, for :class:`fleet.vehicle.Vehicle`."""

    _hb: Every
    _sys: Every
    _home_every: Every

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
        rejected = self.mav.bad_frames + (sum(self.mav.check.counts().values()) - self.mav.check.accepted
                                          if self.mav.check is not None else 0)
        return mavlink.MAVLink_sys_status_message(
            SENSORS_PRESENT, SENSORS_PRESENT, SENSORS_HEALTHY, 0, 12600, -1, -1, 0,
            min(rejected, 65535), 0, 0, 0, 0,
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
