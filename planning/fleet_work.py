"""The work left on a fleet planner's map, and the moves that go to see it: the half of
:class:`planning.fleet_base.FleetPlanner` that asks :mod:`planning.work_left` what is left
and :mod:`planning.cover` (or, out of a pocket, :mod:`planning.trail`) how to go and see
it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from planning.cover import plan_cover
from planning.types import Decision, DecisionKind
from planning.work_left import WorkLeft, any_reachable, find_work

if TYPE_CHECKING:
    from planning.explored_map import ExploredMap
    from planning.fleet_base import RobotState
    from planning.trail import Trails
    from planning.work_config import WorkConfig
    from planning.work_left import WorkTracker


class FleetWork:
    """A mixin of :class:`planning.fleet_base.FleetPlanner`, which provides the map, the
    robots' states, the trails, the work tracker and the caches used here.

    Attributes
    ----------
    follows_trails : bool
        Work reachable through a robot's trail counts as reachable (:mod:`planning.trail`):
        the planner goes back along the trail to it. A planner whose moves cannot (the
        random walk) sets it False.
    """

    follows_trails: bool = True

    _map: ExploredMap
    _robots: list[RobotState]
    _steps: dict[int, int]
    _lam: float
    _separation: float
    _work_cfg: WorkConfig
    tracker: WorkTracker
    trails: Trails
    _work_cache: tuple[tuple, WorkLeft] | None
    _reach_cache: dict[bool, tuple[tuple, bool]]

    live: list[int]
    _others_points: Callable[[int], np.ndarray]
    _surface_to_see: Callable[[], bool]
    _hidden_left: Callable[[], np.ndarray]
    _surface_version: Callable[[], object]

    def _work_params(self) -> tuple[float, float]:
        """``(seal_m, range_m)`` of the work analysis, from the sensor of the latest
        observations (its noise figures and range)."""
        vis = next((st.vis for st in self._robots if st.vis is not None), None)
        half = 0.5 * self._map.diagonal
        if vis is None:
            return self._work_cfg.seal(self._map.resolution_m, 0.0, 0.0, half), self._map.diagonal
        cfg = vis.config
        seal = self._work_cfg.seal(self._map.resolution_m, cfg.noise_sigma_m, cfg.noise_sigma_rel, half)
        return seal, min(float(vis.max_range_m), self._map.diagonal)

    def _positions(self) -> np.ndarray:
        return np.array([self._robots[r].position for r in self.live]).reshape(-1, 2)

    def _reach_points(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points (m, 2), owner (m,))``: where the live robots are and the trails they
        came by (:meth:`planning.trail.Trails.reach_points`; ``owner`` indexes
        :attr:`live`)."""
        if not self.follows_trails:
            return self._positions(), np.arange(len(self.live), dtype=np.int64)
        return self.trails.reach_points(self.live, self._positions())

    def work_left(self) -> WorkLeft:
        """The work left on the map for the live robots (:func:`planning.work_left.find_work`
        from where they are and from their trails, :mod:`planning.trail`;
        :attr:`WorkItem.robots` index the live robots' list, :attr:`live`)."""
        key = self._work_key()
        if self._work_cache is not None and self._work_cache[0] == key:
            return self._work_cache[1]
        pts, owner = self._reach_points()
        seal, range_m = self._work_params()
        work = find_work(self._map, pts, lam=self._lam, seal_m=seal, range_m=range_m,
                         min_unknown_cells=self._work_cfg.min_unknown_cells, tried=self.tracker.tried)
        items = tuple(replace(i, robots=tuple(sorted({int(owner[k]) for k in i.robots}))) for i in work.items)
        work = replace(work, items=items, hidden=self._hidden_left())
        self._work_cache = (key, work)
        return work

    def _work_key(self) -> tuple:
        return (self._map.version, int(self.tracker.tried.sum()), self._reach_points()[0].tobytes(),
                self._surface_version())

    def _has_reachable_work(self, quick: bool = False) -> bool:
        """Whether some live robot can get to see some work; with ``quick`` a frontier
        cell in a robot's component is taken for a yes without casting rays
        (:func:`planning.work_left.any_reachable`: the random walk's stopping test, which
        may only go on too long). The answer is kept until the map, the tried cells or
        the robots change: the fleet asks at every station tick."""
        key = (quick,) + self._work_key()
        if self._reach_cache.get(quick, (None,))[0] == key:
            return self._reach_cache[quick][1]
        answer = self._surface_to_see()
        if not answer and quick:
            seal, _ = self._work_params()
            answer = any_reachable(self._map, self._reach_points()[0], lam=self._lam, seal_m=seal,
                                   min_unknown_cells=self._work_cfg.min_unknown_cells,
                                   tried=self.tracker.tried)
        answer = answer or bool(self.work_left().reachable)
        self._reach_cache[quick] = (key, answer)
        return answer

    def _cover(self, r: int, why: str) -> Decision | None:
        """A frontier step for robot ``r`` (:func:`planning.cover.plan_cover`), or None."""
        work = self.work_left()
        live = self.live
        claimed = np.zeros(self._map.shape, dtype=bool)
        for other, cells in self.tracker.aimed_cells().items():
            if other != r and cells.size:
                claimed[cells[:, 0], cells[:, 1]] = True
        seal, range_m = self._work_params()
        step = plan_cover(self._map, work, live.index(r), self._robots[r].position, lam=self._lam,
                          seal_m=seal, range_m=range_m, others=self._others_points(r),
                          separation_m=self._separation, claimed=claimed)
        if step is None:
            return self._way_back(r, work, why)
        self.tracker.aimed(r, step.aimed)
        return Decision(r, step.target, step.waypoints, DecisionKind.FRONTIER,
                        f"{why}; {step.reason(work)}", None, self._steps[r])

    def _way_back(self, r: int, work: WorkLeft, why: str) -> Decision | None:
        """Back along robot ``r``'s trail to where the grid reaches work that it cannot
        reach from where it is (:meth:`planning.trail.Trails.way_back`), or None (and the
        trail starts again where the robot is)."""
        mine = self.live.index(r)
        cells = [i.vantages for i in work.reachable if mine in i.robots]
        if not cells:
            return None
        pos = self._robots[r].position
        back = self.trails.way_back(self._map, r, pos, self._lam, np.vstack(cells))
        if back is None:
            # the way it came is closed on the map as it is now: what only the trail
            # reached is out of reach from here
            self.trails.forget(r)
            self.trails.add(r, pos)
            return None
        goal, waypoints = back
        return Decision(r, goal, waypoints, DecisionKind.FRONTIER,
                        f"{why}; {work.describe()}: back the way it came to {goal.round(3).tolist()}, "
                        f"{waypoints.shape[0]} waypoint(s): no path on the map leads from here to "
                        f"the work it can reach from there", None, self._steps[r])
