"""What every part of the station shares: its state, its event list and its sending."""

from __future__ import annotations

import logging
from typing import Any

from fleet.link.endpoint import MavEndpoint
from fleet.station.config import StationConfig
from fleet.station.telemetry import PoseSample, TelemetryDecoder
from fleet.station.track import EventKind, Pending, RobotTrack, StationEvent

log = logging.getLogger(__name__)


class StationBase:
    """The state the parts of :class:`fleet.station.Station` share (set up by its
    ``__init__``), with the helpers they all use."""

    config: StationConfig
    planner: Any
    mav: MavEndpoint
    decoder: TelemetryDecoder
    robots: dict[int, RobotTrack]
    events: list[StationEvent]
    _pending: list[Pending]
    _t_s: float
    _planning: bool
    _asked: frozenset[int] | None
    _counts: dict[str, int]

    def _event(self, kind: EventKind, robot: int | None, text: str, *, decision: Any = None,
               level: str = "INFO") -> None:
        self.events.append(StationEvent(self._t_s, kind, robot, text, decision, level))
        log.info("t=%.2f robot %s %s: %s", self._t_s, robot, kind.value, text)

    def _send(self, msg: Any) -> None:
        self.mav.send(msg, self._t_s)

    def _at_rest(self, pose: PoseSample) -> bool:
        return pose.speed < self.config.rest_speed_mps and abs(pose.omega) < self.config.rest_omega_radps
