"""What the station knows about each robot, and the events it reports."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from fleet.mavlink_profile import RoverMode
from fleet.station.telemetry import PoseSample
from perception.scan import Scan

#: The resolution of a pose's time (``time_boot_ms``), seconds.
POSE_TIME_QUANTUM_S = 1e-3


class EventKind(str, Enum):
    """What a :class:`StationEvent` reports."""

    DISCOVERED = "discovered"
    MODE = "mode"
    ARMED = "armed"
    COMMAND_RETRY = "command_retry"
    COMMAND_FAILED = "command_failed"
    COMMAND_REJECTED = "command_rejected"
    TARGET_SENT = "target_sent"
    TARGET_ACCEPTED = "target_accepted"
    TARGET_REFUSED = "target_refused"
    ARRIVED = "arrived"
    STALLED = "stalled"
    OBSERVED = "observed"
    DECISION = "decision"
    FAILSAFE = "failsafe"
    LOST = "lost"
    REJOINED = "rejoined"
    VEHICLE_TEXT = "vehicle_text"
    DONE = "done"


@dataclass(frozen=True)
class StationEvent:
    """Something the station saw or did: sim time, kind, robot index (or None), text."""

    t_s: float
    kind: EventKind
    robot: int | None
    text: str
    decision: Any = None
    level: str = "INFO"


class Phase(str, Enum):
    """Where a robot is in the observe / plan / move cycle."""

    AWAIT_SCAN = "await_scan"
    READY = "ready"
    MOVING = "moving"
    LOST = "lost"


@dataclass
class Pending:
    """A command waiting for its answer."""

    sysid: int
    key: tuple  # ("cmd", command id) or ("target", x, y)
    msg: Any
    last_sent_s: float
    tries: int = 1


@dataclass
class RobotTrack:
    """What the station knows about one robot."""

    sysid: int
    robot: int
    phase: Phase = Phase.AWAIT_SCAN
    mode: int | None = None
    armed: bool = False
    last_heartbeat_s: float = 0.0
    pose: PoseSample | None = None
    scan: Scan | None = None
    observation: Scan | None = None  # accepted, not yet handed to the planner
    arrived_s: float = -math.inf  # vehicle clock: the pose sample that showed arrival
    await_since_s: float = 0.0  # station clock: when the wait for a scan began
    decision: Any = None
    waypoints: list[np.ndarray] = field(default_factory=list)
    target_sent: bool = False
    target_accepted: bool = False
    rest_since_s: float | None = None
    observations: int = 0
    settle_until_s: dict[int, float] = field(default_factory=dict)
    scan_requested_s: float = -math.inf
    moved_s: float = -math.inf  # vehicle clock: when it took the current target
    rest_xy: np.ndarray | None = None
    fresh: bool = False  # a teammate came to rest since: wait for a pose received after that
    unrestorable: bool = False  # lost, and the planner cannot take it back

    @property
    def goal(self) -> np.ndarray | None:
        return self.waypoints[0] if self.waypoints else None

    @property
    def guided_and_armed(self) -> bool:
        return self.armed and self.mode == RoverMode.GUIDED


def mode_name(number: int) -> str:
    try:
        return RoverMode(number).name
    except ValueError:
        return str(number)
