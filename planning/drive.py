"""Run a planner to completion headless, moving robots by teleport.

This is the paper's simulation loop, without physics, links or recording: every decision's
target is taken as reached exactly (the robot's heading becomes the direction of its last
waypoint leg), the robot scans there with ``sense(robot, pose)``, and the planner observes.
The fleet does the same through MAVLink; tests and quick studies use this.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planning.types import Decision

if TYPE_CHECKING:
    from perception import Scan
    from planning.protocol import Planner

Sense = Callable[[int, np.ndarray], "Scan"]


@dataclass
class DriveResult:
    """What happened in a headless run.

    Attributes
    ----------
    paths : list of (k_r, 2) float64 arrays, metres
        Vantage points of each robot in order, the start first.
    decisions : list of Decision
        Every decision in the order it was made (DONE included).
    rounds : int
        Calls of ``next_targets`` that returned something.
    finished : bool
        ``planner.done`` at the end (False when ``max_rounds`` ran out).
    """

    paths: list[np.ndarray]
    decisions: list[Decision] = field(default_factory=list)
    rounds: int = 0
    finished: bool = False

    def steps(self) -> list[int]:
        return [int(p.shape[0]) for p in self.paths]


def drive(
    planner: Planner,
    sense: Sense,
    starts: Sequence[Sequence[float]],
    *,
    max_rounds: int = 2000,
    arrive: Callable[[int, np.ndarray], np.ndarray] | None = None,
    on_decision: Callable[[Decision, np.ndarray], None] | None = None,
) -> DriveResult:
    """Observe at ``starts`` (``(x, y, yaw)`` each), then follow decisions until done.

    ``sense(robot, pose)`` returns the robot's scan at ``pose`` (``(3,)`` x, y, yaw).
    ``arrive(robot, target)`` may return where the robot really ends up (``(2,)``; default:
    exactly at the target), to imitate physics motion. ``on_decision(decision, pose)`` is
    called with each decision and the robot's pose before it moves.
    """
    poses = [np.asarray(s, dtype=float).reshape(-1).copy() for s in starts]
    for i, p in enumerate(poses):
        if p.shape != (3,):
            raise ValueError(f"starts[{i}] must be (x, y, yaw), got shape {p.shape}")
    paths: list[list[np.ndarray]] = [[p[:2].copy()] for p in poses]
    for r, p in enumerate(poses):
        planner.observe(r, sense(r, p))
    result = DriveResult([])
    rounds = 0
    while not planner.done and rounds < max_rounds:
        decisions = planner.next_targets(set(range(len(poses))))
        if not decisions:
            break
        rounds += 1
        for r, d in decisions.items():
            result.decisions.append(d)
            if on_decision is not None:
                on_decision(d, poses[r].copy())
            if not d.moves:
                continue
            prev = poses[r][:2] if d.waypoints.shape[0] == 1 else d.waypoints[-2]
            leg = d.target - prev
            yaw = float(np.arctan2(leg[1], leg[0])) if np.hypot(*leg) > 1e-12 else poses[r][2]
            end = d.target if arrive is None else np.asarray(arrive(r, d.target.copy()), dtype=float)
            poses[r] = np.array([end[0], end[1], yaw])
            paths[r].append(end.copy())
            planner.observe(r, sense(r, poses[r]))
    result.paths = [np.array(p) for p in paths]
    result.rounds = rounds
    result.finished = bool(planner.done)
    return result
