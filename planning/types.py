"""Decisions, their kinds, and the enums that select planner modes.

A :class:`Decision` is what a planner hands to the fleet for one robot: where to go next,
which waypoints lead there through known free space, why, and for which horizon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from perception import Horizon


class DecisionKind(str, Enum):
    """What a decision does.

    ============  ============================================================================
    kind          meaning
    ============  ============================================================================
    APPROACH      a single move past a horizon when no half step is inserted (the observer is
                  already within the tangent length of it), or a target-finding step
    HALF_STEP     Algorithm 1 step 21: the intermediate vantage point x_{k+1/2}
    OVERSHOOT     Algorithm 1 step 25: x_{k+1} beyond the horizon, from x_{k+1/2}
    BACKTRACK     Algorithm 1 step 14: return to the vantage point an open horizon was seen from
    ORTHOGONAL    Algorithm 2 step 10: move orthogonal to the nearest other observer
    RANDOM        random-walk baseline: a point uniform in the visible region
    FRONTIER      a frontier step (:mod:`planning.cover`): the frontier baseline's every
                  step, and horizon chasing's once its list of horizons is empty
    SURVEY        horizon chasing, its list empty: a look into a slit of the seen surface that
                  no scan has filled (:mod:`planning.slits`)
    TARGET        target finding: march along the line of sight to the target
    DONE          nothing left to do for this robot: hold where it is
    ============  ============================================================================
    """

    APPROACH = "approach"
    HALF_STEP = "half_step"
    OVERSHOOT = "overshoot"
    BACKTRACK = "backtrack"
    ORTHOGONAL = "orthogonal"
    RANDOM = "random"
    SURVEY = "survey"
    FRONTIER = "frontier"
    TARGET = "target"
    DONE = "done"


class Mode(str, Enum):
    """How several observers take turns (Section 3.2).

    CONCURRENT: all observers plan from one snapshot of the map and move together.
    SEQUENTIAL: one observer moves at a time, in order; each plans with the scans of the moves
    before it.
    """

    CONCURRENT = "concurrent"
    SEQUENTIAL = "sequential"


class StopRule(str, Enum):
    """When horizon chasing stops.

    EXPLORED: when nothing a robot can get to see is left on the map (:mod:`planning.work_left`);
    once Algorithm 1's list of horizons is empty, frontier steps (:mod:`planning.cover`)
    see to the rest. HORIZONS: Algorithm 1 as printed: when the list of horizons is empty
    (the paper's figures, and a measure of what the list alone misses).
    """

    EXPLORED = "explored"
    HORIZONS = "horizons"


class EdgePolicy(str, Enum):
    """Which visible horizon Algorithm 1 step 9 approaches.

    NEAREST: the horizon whose occluding point is nearest the observer (the paper's default
    and the one its convergence proof uses). RIGHTMOST: the most clockwise horizon seen from
    the observer's heading, so that the robot circles obstacles counter-clockwise as on the
    platform of reference [9]. RANDOM: uniform among them ([16]). MAX_CURVATURE: the horizon
    with the largest ``|curvature|`` (smallest overshoot).
    """

    NEAREST = "nearest"
    RIGHTMOST = "rightmost"
    RANDOM = "random"
    MAX_CURVATURE = "max_curvature"


@dataclass(frozen=True, eq=False)
class Decision:
    """One planner decision for one robot.

    Attributes
    ----------
    robot : int
        Robot index, ``0 <= robot < n_robots``.
    target : (2,) float64, metres
        The next vantage point, world frame.
    waypoints : (k, 2) float64, metres
        A path through known free space that ends at ``target`` (``k >= 1``); the robot's
        current position is not included.
    kind : DecisionKind
    reason : str
        One human-readable sentence for the recording.
    edge : Horizon or None
        The horizon the move is about, if any.
    step : int
        The robot's vantage-point count when the decision was made.
    """

    robot: int
    target: np.ndarray
    waypoints: np.ndarray
    kind: DecisionKind
    reason: str
    edge: Horizon | None = None
    step: int = 0

    def __post_init__(self) -> None:
        if self.robot < 0:
            raise ValueError(f"Decision.robot must be >= 0, got {self.robot}")
        target = np.asarray(self.target, dtype=float).reshape(-1)
        if target.shape != (2,) or not np.all(np.isfinite(target)):
            raise ValueError(f"Decision.target must be 2 finite numbers, got {self.target!r}")
        wps = np.asarray(self.waypoints, dtype=float)
        if wps.ndim != 2 or wps.shape[1] != 2 or wps.shape[0] < 1:
            raise ValueError(f"Decision.waypoints must have shape (k>=1, 2), got {wps.shape}")
        if not np.all(np.isfinite(wps)):
            bad = int(np.flatnonzero(~np.isfinite(wps).all(axis=1))[0])
            raise ValueError(f"Decision.waypoints[{bad}] is not finite")
        if math.dist(wps[-1], target) > 1e-9:
            raise ValueError(
                f"Decision.waypoints must end at the target {target.tolist()}, "
                f"ends at {wps[-1].tolist()}"
            )
        if not isinstance(self.kind, DecisionKind):
            raise ValueError(f"Decision.kind must be a DecisionKind, got {self.kind!r}")
        for name, arr in (("target", target), ("waypoints", wps)):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def moves(self) -> bool:
        """Whether the robot is asked to go somewhere (every kind but DONE)."""
        return self.kind is not DecisionKind.DONE
