"""The vehicle itself: its state, its update step, the failsafe and its counters (see
:mod:`fleet.vehicle` for the protocol)."""

from __future__ import annotations

import logging
from collections import deque

import numpy as np

from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import VEHICLE_COMPID, Every, RoverMode, mavlink
from fleet.tlog import TlogWriter
from fleet.vehicle.body import Body
from fleet.vehicle.commands import CommandsMixin
from fleet.vehicle.config import VehicleConfig
from fleet.vehicle.parameters import ParametersMixin
from fleet.vehicle.state import STATUSTEXT_HISTORY, VehicleStats
from fleet.vehicle.targets import TargetsMixin
from fleet.vehicle.telemetry import TelemetryMixin
from perception.scan import Scan

log = logging.getLogger(__name__)


class Vehicle(CommandsMixin, TargetsMixin, TelemetryMixin, ParametersMixin):
    """One simulated robot's autopilot (see :mod:`fleet.vehicle` for the protocol).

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
        self.last_gcs_packet_s: float | None = None  # any packet from the station
        self.stats = VehicleStats()
        self.statustexts: deque[tuple[float, int, str]] = deque(maxlen=STATUSTEXT_HISTORY)
        self.statustext_count = 0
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
        if silent_s > self.params["FS_GCS_TIMEOUT"] and self.mode != RoverMode.HOLD:
            self.mode = RoverMode.HOLD
            self.failsafe = True
            self.stats.failsafes += 1
            self._stop()
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Failsafe: GCS heartbeat lost, HOLD")
            self._send(self._heartbeat())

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
            "statustexts": self.statustext_count,
            **self.mav.counts(),
        }
