"""Telemetry decoding: poses and scans from a vehicle's MAVLink messages (also used to
replay a telemetry.tlog)."""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleet.frames import ned_to_enu, yaw_ned_to_enu
from fleet.mavlink_profile import messages_per_scan, messages_to_sectors
from perception.scan import Scan

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PoseSample:
    """A vehicle pose from telemetry, ENU world frame.

    ``x, y`` m; ``yaw`` rad CCW from +x; ``vx, vy`` m/s; ``omega`` rad/s CCW; ``t_s`` the
    vehicle's sim time of the sample.
    """

    sysid: int
    t_s: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    omega: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def pose(self) -> np.ndarray:
        """``(3,)`` ``(x, y, yaw)``."""
        return np.array([self.x, self.y, self.yaw])


@dataclass(frozen=True)
class ScanSample:
    """A reassembled scan of vehicle ``sysid`` with the pose it was taken from."""

    sysid: int
    scan: Scan


class TelemetryDecoder:
    """Poses and scans from decoded MAVLink messages, for any number of vehicles.

    Feed it every message (from a link, or from ``mavutil.mavlink_connection("x.tlog")``);
    :meth:`feed` returns the :class:`PoseSample` / :class:`ScanSample` it completes.

    Poses combine ``LOCAL_POSITION_NED`` (position, velocity) and ``ATTITUDE`` (heading,
    yaw rate) of the nearest ``time_boot_ms`` (within ``match_s``). Scans are reassembled
    from ``OBSTACLE_DISTANCE`` messages sharing a ``time_usec`` (layout in
    :mod:`fleet.mavlink_profile`); a scan is emitted once all its messages are in (from one
    sending or several: a vehicle asked with ``MAV_CMD_REQUEST_MESSAGE`` sends its last scan
    again). Up to ``max_open`` scans per vehicle may be partly received at once; a scan is
    discarded (counted in ``incomplete_scans``) when it falls out of those, or when a newer
    one completes first; messages of a scan older than the last complete one are dropped. A scan gets the pose nearest its time (within
    ``match_s``), or is discarded (``scans_without_pose``).
    """

    def __init__(self, *, history: int = 64, match_s: float = 0.25, max_open: int = 3) -> None:
        self.match_s = match_s
        self.max_open = max_open
        self._history = history
        self._positions: dict[int, deque] = {}
        self._attitudes: dict[int, deque] = {}
        self._latest: dict[int, PoseSample] = {}
        self._open: dict[int, dict[int, dict[float, Any]]] = {}
        self._last_scan_us: dict[int, int] = {}
        self.complete_scans = 0
        self.incomplete_scans = 0
        self.malformed_scans = 0
        self.scans_without_pose = 0
        self.late_scan_messages = 0

    def latest_pose(self, sysid: int) -> PoseSample | None:
        return self._latest.get(sysid)

    def pose_at(self, sysid: int, t_s: float) -> PoseSample | None:
        """The pose sample nearest sim time ``t_s`` (``None`` if none within ``match_s``)."""
        pos = self._nearest(self._positions.get(sysid), t_s)
        if pos is None:
            return None
        att = self._nearest(self._attitudes.get(sysid), pos[0])
        if att is None:
            return None
        t, n, e, vn, ve = pos
        _, yaw_ned, yawspeed = att
        x, y = (float(c) for c in ned_to_enu(np.array([n, e])))
        vx, vy = (float(c) for c in ned_to_enu(np.array([vn, ve])))
        return PoseSample(sysid, t, x, y, float(yaw_ned_to_enu(yaw_ned)), vx, vy, -yawspeed)

    def _nearest(self, samples: deque | None, t_s: float) -> tuple | None:
        if not samples:
            return None
        best = min(samples, key=lambda s: abs(s[0] - t_s))
        return best if abs(best[0] - t_s) <= self.match_s else None

    def feed(self, msg: Any) -> list[PoseSample | ScanSample]:
        kind = msg.get_type()
        sysid = msg.get_srcSystem()
        if kind == "LOCAL_POSITION_NED":
            values = (msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.vx, msg.vy)
            if not all(math.isfinite(v) for v in values):
                return []
            self._positions.setdefault(sysid, deque(maxlen=self._history)).append(values)
            return self._refresh(sysid, values[0])
        if kind == "ATTITUDE":
            values = (msg.time_boot_ms / 1000.0, msg.yaw, msg.yawspeed)
            if not all(math.isfinite(v) for v in values):
                return []
            self._attitudes.setdefault(sysid, deque(maxlen=self._history)).append(values)
            return self._refresh(sysid, values[0])
        if kind == "OBSTACLE_DISTANCE":
            return self._scan_part(sysid, msg)
        return []

    def _refresh(self, sysid: int, t_s: float) -> list[PoseSample | ScanSample]:
        pose = self.pose_at(sysid, t_s)
        if pose is None:
            return []
        latest = self._latest.get(sysid)
        if latest is None or pose.t_s >= latest.t_s:
            self._latest[sysid] = pose
            return [pose]
        return []

    def _scan_part(self, sysid: int, msg: Any) -> list[PoseSample | ScanSample]:
        t_us = int(msg.time_usec)
        if t_us <= self._last_scan_us.get(sysid, -1):
            self.late_scan_messages += 1  # a duplicate, or a part of a scan already superseded
            return []
        groups = self._open.setdefault(sysid, {})
        parts = groups.get(t_us)
        if parts is None:
            parts = groups[t_us] = {}
            while len(groups) > self.max_open:
                del groups[min(groups)]
                self.incomplete_scans += 1
        parts.setdefault(float(msg.angle_offset), msg)
        try:
            need = messages_per_scan(msg)
        except ValueError:
            self.malformed_scans += 1
            del groups[t_us]
            return []
        if len(parts) < need:
            return []
        # complete: older scans still open can only be superseded now
        for old in [k for k in groups if k <= t_us]:
            if old != t_us:
                self.incomplete_scans += 1
            del groups[old]
        self._last_scan_us[sysid] = t_us
        try:
            sectors = messages_to_sectors(list(parts.values()))
        except ValueError as exc:
            log.debug("vehicle %d: scan at %d us discarded: %s", sysid, t_us, exc)
            self.malformed_scans += 1
            return []
        pose = self.pose_at(sysid, sectors.t_s)
        if pose is None:
            self.scans_without_pose += 1
            return []
        scan = Scan(
            angles=sectors.angles, ranges=sectors.ranges, pose=pose.pose, t_s=sectors.t_s,
            max_range_m=sectors.max_range_m, min_range_m=sectors.min_range_m,
        )
        self.complete_scans += 1
        return [ScanSample(sysid, scan)]

    def forget(self, sysid: int) -> None:
        """Drop what is known of ``sysid`` (a vehicle that went silent may come back
        restarted, its clock from 0): poses and scans start afresh."""
        for table in (self._positions, self._attitudes, self._latest, self._open, self._last_scan_us):
            table.pop(sysid, None)

    def open_scans(self, sysid: int) -> int:
        """How many scans of ``sysid`` are partly received."""
        return len(self._open.get(sysid, {}))

    def counts(self) -> dict[str, int]:
        return {
            "scans_complete": self.complete_scans,
            "scans_incomplete": self.incomplete_scans,
            "scans_malformed": self.malformed_scans,
            "scans_without_pose": self.scans_without_pose,
            "scan_messages_late": self.late_scan_messages,
        }
