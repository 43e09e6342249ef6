"""What a run has done so far: the record the summary is built from.

Both drivers (the in-process one and the one over vehicles, links and station) fill the same
:class:`RunState`, so the summary and the metrics do not depend on how robots were driven.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class RobotRecord:
    """One robot's history.

    Attributes
    ----------
    index : int
        Robot index 0..n-1 (MAVLink system id ``index + 1``).
    pose : (3,) float64
        Latest known pose (x m, y m, yaw rad).
    path_length_m : float
        Distance travelled so far, metres.
    vantages : list of (x, y, yaw)
        Poses at which the planner observed a scan, in order.
    steps : int
        Vantage points the robot has observed from, the start included (the paper's and
        the planner's count: a robot that explores from where it stands took 1 step).
    moves : int
        Moves the robot was sent on.
    """

    index: int
    pose: np.ndarray
    path_length_m: float = 0.0
    vantages: list[tuple[float, float, float]] = field(default_factory=list)
    steps: int = 0
    moves: int = 0

    def move_to(self, x: float, y: float, yaw: float) -> None:
        """Accumulate the straight distance to ``(x, y)`` and take the new pose."""
        self.path_length_m += math.hypot(x - self.pose[0], y - self.pose[1])
        self.pose = np.array([x, y, yaw], dtype=float)


@dataclass
class RunState:
    """Everything the summary needs, updated by the driver as the run goes."""

    robots: list[RobotRecord]
    max_range_m: float = math.inf
    sim_time_s: float = 0.0
    ticks: int = 0
    ended: str = "interrupted"
    decisions: int = 0
    events: list[dict[str, Any]] = field(default_factory=list)
    link: dict[str, Any] = field(default_factory=dict)
    planner: Any = None

    def event(self, text: str, level: str = "INFO", recorder: Any = None) -> None:
        self.events.append({"t_s": round(self.sim_time_s, 6), "level": level, "text": text})
        if recorder is not None:
            recorder.log_event(self.sim_time_s, text, level=level)

    @property
    def total_steps(self) -> int:
        return sum(r.steps for r in self.robots)

    @property
    def max_robot_steps(self) -> int:
        return max((r.steps for r in self.robots), default=0)

    def vantage_xy(self) -> np.ndarray:
        """``(v, 2)`` every vantage point of every robot, metres."""
        pts = [v[:2] for r in self.robots for v in r.vantages]
        return np.asarray(pts, dtype=float).reshape(-1, 2)
