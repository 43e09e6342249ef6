"""The station itself: its state, its update step, discovery and planning (see
:mod:`fleet.station` for what it does)."""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import STATION_COMPID, Every, mavlink
from fleet.station.commands import CommandsMixin
from fleet.station.config import StationConfig
from fleet.station.end import done_text
from fleet.station.motion import MotionMixin
from fleet.station.receive import ReceiveMixin
from fleet.station.telemetry import TelemetryDecoder
from fleet.station.track import EventKind, Pending, Phase, RobotTrack, StationEvent
from fleet.tlog import TlogWriter

log = logging.getLogger(__name__)


class Station(ReceiveMixin, MotionMixin, CommandsMixin):
    """The ground station (see :mod:`fleet.station`).

    Parameters
    ----------
    planner : planning.Planner
        Any planner (``observe``, ``next_targets``, ``remove_robot``, ``done``).
    link_end : Link
        The station's end of the link.
    config : StationConfig or None
    tlog : TlogWriter or None
        Every packet sent and every well-formed packet received is written to it.
    """

    def __init__(self, planner: Any, link_end: object, config: StationConfig | None = None,
                 *, tlog: TlogWriter | None = None) -> None:
        self.planner = planner
        self.config = config or StationConfig()
        self.mav = MavEndpoint(link_end, self.config.sysid, STATION_COMPID,
                               signing=self.config.signing, tlog=tlog)
        self.decoder = TelemetryDecoder()
        self.robots: dict[int, RobotTrack] = {}
        self.events: list[StationEvent] = []
        self._pending: list[Pending] = []
        self._t_s = 0.0
        self._start_s: float | None = None
        self._hb = Every(self.config.heartbeat_rate_hz)
        self._planning = False
        self._asked: frozenset[int] | None = None
        self._done_reported = False
        self._all_lost_since: float | None = None
        self.heartbeats_sent = 0
        self._counts = dict.fromkeys(
            ("commands_sent", "command_retries", "command_failures", "command_rejections",
             "targets_sent", "targets_accepted", "targets_refused", "observations",
             "decisions", "arrivals", "stalls", "scan_requests", "observations_retaken",
             "rejoins"), 0)

    # ------------------------------------------------------------------ public
    @property
    def done(self) -> bool:
        """The planner is done, or every robot has been lost for ``no_robots_timeout_s``
        (while some robot may still come back, the station waits for it)."""
        if self._all_lost_since is not None:
            return self._t_s - self._all_lost_since >= self.config.no_robots_timeout_s
        return bool(self._planning and self.planner.done)

    @property
    def t_s(self) -> float:
        return self._t_s

    def live_robots(self) -> list[int]:
        return sorted(r.robot for r in self.robots.values() if r.phase != Phase.LOST)

    def lost_robots(self) -> list[int]:
        return sorted(r.robot for r in self.robots.values() if r.phase == Phase.LOST)

    def stats(self) -> dict[str, Any]:
        """Counters of commands, targets, observations, scans and the link endpoint."""
        return {
            **self._counts,
            "robots_seen": len(self.robots),
            "robots_lost": len(self.lost_robots()),
            **self.decoder.counts(),
            **self.mav.counts(),
        }

    def send_heartbeat(self) -> None:
        """Send the station's heartbeat now (stamped with its current time). Safe from a
        second thread (:class:`fleet.run.shared_link.HeartbeatKeeper`)."""
        self.mav.send(mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3),
            self._t_s)
        self.heartbeats_sent += 1

    def update(self, t_s: float) -> None:
        """One station step at sim time ``t_s``."""
        self._t_s = t = float(t_s)
        for msg in self.mav.poll(t):
            self._handle(msg)
        if self._hb.due(t):
            self.send_heartbeat()
        self._retry()
        self._check_discovery()
        for track in list(self.robots.values()):
            self._manage(track)
        everyone_lost = self._planning and bool(self.robots) and all(
            r.phase == Phase.LOST for r in self.robots.values())
        if not everyone_lost:
            self._all_lost_since = None
        elif self._all_lost_since is None:
            self._all_lost_since = t
        self._plan()
        if not self._done_reported and self.done:
            self._done_reported = True
            self._event(EventKind.DONE, None, done_text(self.planner) if self._all_lost_since is None
                        else f"no robots: every robot lost for {self.config.no_robots_timeout_s:g} s")

    def _check_discovery(self) -> None:
        if self._planning:
            return
        n = self.config.n_robots
        if self._start_s is None:
            if not self.robots:
                return
            self._start_s = self._t_s  # the first vehicle heard starts the discovery wait
        waited = self._t_s - self._start_s
        if n is not None and len(self.robots) == n:
            self._planning = True
        elif waited >= self.config.discovery_timeout_s and self.robots:
            self._planning = True
            if n is not None:
                for sysid in range(1, n + 1):
                    if sysid not in self.robots:
                        track = RobotTrack(sysid=sysid, robot=sysid - 1, phase=Phase.LOST,
                                           last_heartbeat_s=-math.inf)
                        self.robots[sysid] = track
                        self.planner.remove_robot(track.robot)
                        self._event(EventKind.LOST, track.robot, "never heard", level="WARN")

    # ------------------------------------------------------------------ planning
    def _hand_over(self) -> None:
        """Give the planner the observations accepted so far, in robot order."""
        live = sorted((r for r in self.robots.values() if r.phase != Phase.LOST), key=lambda r: r.robot)
        if self.config.observe_together and any(r.phase in (Phase.MOVING, Phase.AWAIT_SCAN) for r in live):
            return
        for track in live:
            if track.observation is not None:
                self.planner.observe(track.robot, track.observation)
                track.observation = None
                track.observations += 1
                self._counts["observations"] += 1
                self._asked = None  # a new observation: ask the planner again

    def _plan(self) -> None:
        if not self._planning:
            return
        self._hand_over()
        if self.planner.done:
            return
        ready = frozenset(r.robot for r in self.robots.values()
                          if r.phase == Phase.READY and r.observation is None)
        if not ready or ready == self._asked:
            return
        self._asked = ready
        decisions = self.planner.next_targets(ready)
        for robot, decision in decisions.items():
            track = self.robots.get(robot + 1)
            if track is None or track.phase != Phase.READY:
                log.warning("planner gave a decision for robot %d, which is not ready", robot)
                continue
            self._counts["decisions"] += 1
            self._event(EventKind.DECISION, robot, f"{decision.kind.value}: {decision.reason}", decision=decision)
            if not decision.moves:
                continue
            track.decision = decision
            wps = np.asarray(decision.waypoints, dtype=float)
            if not self.config.follow_waypoints or wps.shape[0] == 0:
                wps = np.asarray(decision.target, dtype=float).reshape(1, 2)
            track.waypoints = [w.copy() for w in wps]
            track.phase = Phase.MOVING
            track.target_sent = False
            self._follow(track)
