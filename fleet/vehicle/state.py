"""What every part of a vehicle shares: its state, counters, and sending."""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import Every, RoverMode, mavlink
from fleet.vehicle.body import Body
from fleet.vehicle.config import VehicleConfig
from perception.scan import Scan

log = logging.getLogger(__name__)

STATUSTEXT_HISTORY = 100
"""Status texts a vehicle keeps (``Vehicle.statustexts``, newest last): memory stays bounded
whatever a sender provokes (10,000 refused targets kept 0.6 MB); every text is still sent,
and ``statustext_count`` counts them all."""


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



class VehicleBase:
    """The state the parts of :class:`fleet.vehicle.Vehicle` share (set up by its
    ``__init__``), with the helpers they all use."""

    sysid: int
    body: Body
    config: VehicleConfig
    mav: MavEndpoint
    params: dict[str, float]
    mode: RoverMode
    armed: bool
    failsafe: bool
    target_xy: np.ndarray | None
    last_gcs_heartbeat_s: float | None
    last_gcs_packet_s: float | None
    stats: VehicleStats
    statustexts: deque[tuple[float, int, str]]
    statustext_count: int
    _t_s: float
    _home: np.ndarray | None
    _pose_every: Every
    _scan_every: Every
    _latest_scan: Scan | None
    _report_arrival_after: float | None
    _last_sent_scan: Scan | None
    _latest_scan_body: tuple[float, float, float] | None
    _last_sent_body: tuple[float, float, float] | None
    _target_stamps: dict[int, int]

    def _send(self, msg: mavlink.MAVLink_message) -> None:
        self.mav.send(msg, self._t_s)

    def _say(self, severity: int, text: str) -> None:
        self.statustexts.append((self._t_s, severity, text))
        self.statustext_count += 1
        log.info("vehicle %d: %s", self.sysid, text)
        self._send(mavlink.MAVLink_statustext_message(severity, text[:50].encode("ascii", "replace")))

    def _stop(self) -> None:
        self.target_xy = None
        self.body.hold()
