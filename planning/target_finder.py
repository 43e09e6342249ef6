"""Target finding in an unknown environment (Section 3.3.4).

The target's coordinates are given; the observer must reach a point from which the target
is visible. Each step approaches, by the Algorithm 1 step (half step and overshoot, with the
same buffer and free-space rules), the open horizon whose occluding point is nearest the
target; with no horizon in view it backtracks to the open horizon nearest the target. It
stops as soon as the target is visible from a vantage point of the robot (``Xi >= 0`` of that
scan at the target). With ``march`` it then moves along the line of sight to the target,
stopping ``lambda`` short of any seen boundary (one TARGET decision).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planning.config import HorizonConfig
from planning.edge_book import OpenEdge
from planning.free_space import longest_safe_move
from planning.horizon_planner import HorizonPlanner, Phase
from planning.types import Decision, DecisionKind

if TYPE_CHECKING:
    from perception import Visibility


#: :attr:`TargetFinder.done_reason` once the target is in view (and marched to, if asked).
TARGET_VISIBLE = "target visible"


class TargetFinder(HorizonPlanner):
    """Horizon chasing towards a known target; see the module docstring.

    Parameters
    ----------
    n_robots : int
        Usually 1; with several, the first to see the target ends the search.
    config : HorizonConfig
    rng : numpy.random.Generator
    target : (2,) float64, metres
    march : bool
        Go to the target once it is visible.
    """

    def __init__(self, n_robots: int, config: HorizonConfig, rng: np.random.Generator, *,
                 target: np.ndarray, march: bool = False) -> None:
        super().__init__(n_robots, config, rng)
        t = np.asarray(target, dtype=float).reshape(-1)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise ValueError(f"TargetFinder target must be 2 finite numbers, got {target!r}")
        self.target = t
        self.march = bool(march)
        self.found_by: int | None = None
        self._marched = False

    def _after_observe(self, robot: int, vis: Visibility) -> None:
        super()._after_observe(robot, vis)
        if self.found_by is None and float(np.asarray(vis.xi(self.target[None, :]))[0]) >= 0.0:
            self.found_by = robot

    def target_visible(self) -> bool:
        """Whether some robot's vantage point sees the target."""
        return self.found_by is not None

    def _task_end(self) -> str | None:
        if self.found_by is not None and ((not self.march) or self._marched):
            return TARGET_VISIBLE
        return None

    def _choose(self, r: int, candidates: list[OpenEdge]) -> OpenEdge:
        return min(candidates, key=lambda e: float(np.hypot(*(e.near - self.target))))

    def _decide(self, r: int) -> Decision:
        if self.found_by is not None:
            if self.march and not self._marched and r == self.found_by:
                return self._march(r)
            return self._hold(r, "target visible")
        return super()._decide(r)

    def _backtrack(self, r: int) -> Decision | None:
        pool = [e for e in self.book.open.values() if e.claimed_by is None]
        pool.sort(key=lambda e: float(np.hypot(*(e.near - self.target))))
        return self._backtrack_in_order(r, pool)

    def _march(self, r: int) -> Decision:
        pos = self._robots[r].position
        d = self.target - pos
        dist = float(np.hypot(*d))
        self._marched = True
        if dist < 1e-9:
            return self._hold(r, "at the target")
        unit = d / dist
        length = longest_safe_move(self._map, pos, unit, dist, self.config.lam)
        if length <= 0:
            return self._hold(r, "target visible; no safe move towards it")
        target = pos + length * unit
        reason = f"target visible: march {length:.3f} m of {dist:.3f} m along the line of sight"
        self._work[r].phase = Phase.READY
        return Decision(r, target, target[None, :], DecisionKind.TARGET, reason, None, self._steps[r])
