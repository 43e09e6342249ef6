"""A transparent wrapper of the planner that records what passes through it.

The station calls the planner (``observe``, ``next_targets``) on its own schedule; wrapping
the planner is how the run learns of every vantage point, visibility and decision without
the station knowing about recordings or metrics.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any

from fleet.run.state import RunState


class ObservedPlanner:
    """Delegates the ``planning.Planner`` protocol to ``inner``; logs to ``recorder``.

    ``coverage`` (a :class:`fleet.metrics.CoverageTracker`, or None) adds each vantage
    point's ground-truth boundary coverage to the logged metrics; a run that records
    nothing passes None and pays nothing for it.

    Once a robot has observed from ``max_steps`` vantage points (or ``hold`` is set),
    ``next_targets`` returns nothing, so the fleet stops where it is and the run ends as
    ``step_cap`` (unless the planner is done at the same moment).
    """

    def __init__(self, inner: Any, state: RunState, recorder: Any,
                 max_steps: int | None = None, coverage: Any = None) -> None:
        self.inner = inner
        self.state = state
        self.recorder = recorder
        self.max_steps = max_steps
        self.coverage = coverage
        self.hold = False

    @property
    def capped(self) -> bool:
        return self.max_steps is not None and self.state.max_robot_steps >= self.max_steps

    # -- the protocol -------------------------------------------------------------------
    def observe(self, robot: int, scan: Any) -> Any:
        vis = self.inner.observe(robot, scan)
        rec = self.state.robots[robot]
        rec.vantages.append(tuple(float(v) for v in scan.pose))
        rec.steps = int(self.inner.steps.get(robot, len(rec.vantages)))
        t = float(scan.t_s)
        if math.isinf(self.state.max_range_m):  # a station run learns the range from scans
            self.state.max_range_m = float(scan.max_range_m)
        self.recorder.log_scan(robot, t, scan, vis)
        self.recorder.log_visibility(robot, rec.steps, t, vis)
        emap = self.inner.explored_map
        self.recorder.log_map(self.state.total_steps, t, emap)
        self.recorder.log_metrics(t, steps={robot: rec.steps},
                                  explored_fraction=float(emap.explored_fraction()),
                                  boundary_coverage=None if self.coverage is None else
                                  self.coverage.add(scan.pose[:2], self.state.max_range_m))
        return vis

    def next_targets(self, ready: Collection[int]) -> dict[int, Any]:
        if self.hold or self.capped:
            self.hold = True
            return {}
        decisions = self.inner.next_targets(ready)
        for robot, d in sorted(decisions.items()):
            rec = self.state.robots[robot]
            self.state.decisions += 1
            rec.moves += int(bool(d.moves))
            self.recorder.log_decision(robot, rec.steps, self.state.sim_time_s, d)
        return decisions

    def remove_robot(self, robot: int) -> None:
        self.state.event(f"robot {robot} lost; its open horizons return to the fleet", "WARN",
                         self.recorder)
        self.inner.remove_robot(robot)

    def restore_robot(self, robot: int) -> bool:
        """Give ``robot`` back to the planner; False when the planner cannot take it back."""
        restore = getattr(self.inner, "restore_robot", None)
        if restore is None:
            return False
        self.state.event(f"robot {robot} back; it plans again from its next scan", "INFO",
                         self.recorder)
        restore(robot)
        return True

    @property
    def done(self) -> bool:
        return bool(self.inner.done)

    @property
    def done_reason(self) -> str | None:
        return getattr(self.inner, "done_reason", None)

    @property
    def left_open(self) -> int | None:
        return getattr(self.inner, "left_open", None)

    def work_left(self) -> Any:
        """The inner planner's :meth:`~planning.fleet_base.FleetPlanner.work_left` (None
        for a planner that does not judge its work)."""
        judge = getattr(self.inner, "work_left", None)
        return judge() if callable(judge) else None

    @property
    def explored_map(self) -> Any:
        return self.inner.explored_map

    @property
    def steps(self) -> dict[int, int]:
        return self.inner.steps
