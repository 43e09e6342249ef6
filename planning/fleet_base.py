"""Book-keeping shared by every planner: robots, turns, the explored map, step counts.

Subclasses implement :meth:`FleetPlanner._decide` (one robot's next decision from the
current snapshot) and :meth:`FleetPlanner._finished`. This class applies the turn mode:

* concurrent -- decisions are made only when every live robot is ready and has observed
  since its last move; all of them are made from that one snapshot, in robot order, each
  seeing the targets committed before it in the same round (so no two robots take the same
  horizon and targets keep their separation);
* sequential -- one robot at a time in ``order``; a robot's turn comes only when no robot
  is still on its way, so it plans with the scans of every move before it. Robots with
  nothing to do get DONE and the turn passes on within the same call.

Every observation goes into the explored map through :class:`planning.teammates.TeammateBodies`
(``teammate_radius_m``; None: off), told of every move sent and every robot removed, so
that returns from teammates' chassis are no boundary of the map.

**How a planner ends** (:attr:`FleetPlanner.done_reason`). What is left to see is judged on
the planner's own map by :mod:`planning.work_left`, the same way for every planner: the run
is ``finished`` only when no work is left, ``unreachable`` when work is left that no
robot's body can get to see (or that robots were sent to see and could not), ``step cap``
when every robot has used its steps. A planner's own end (:meth:`FleetPlanner._finished`:
Algorithm 1's list of horizons is empty) is not the end while reachable work is left, for
a planner that goes on (``goes_on``: it then takes frontier steps, :mod:`planning.cover`);
one that does not (Algorithm 1 as printed) ends with ``horizon list empty``, which says
that reachable work was left.
"""

from __future__ import annotations

import logging
from collections.abc import Collection
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from perception import visibility
from planning.baseline_config import BaselineConfig
from planning.explored_map import ExploredMap
from planning.fleet_work import FleetWork
from planning.teammates import TeammateBodies
from planning.trail import Trails
from planning.types import Decision, DecisionKind, Mode
from planning.work_config import WorkConfig
from planning.work_left import FINISHED, UNREACHABLE, WorkTracker, end_reason

if TYPE_CHECKING:
    from perception import Scan, Visibility

log = logging.getLogger(__name__)


#: :attr:`FleetPlanner.done_reason` values (with ``FINISHED`` and ``UNREACHABLE`` of
#: :mod:`planning.work_left`).
STEP_CAP = "step cap"
NO_ROBOTS = "no robots"
#: Algorithm 1 as printed stopped (its list of horizons is empty) with reachable work left.
LIST_EMPTY = "horizon list empty"
#: Every robot holds while the map has reachable work no move could be planned to.
STUCK = "no move to reachable work"
END_REASONS = (FINISHED, UNREACHABLE, STEP_CAP, NO_ROBOTS, LIST_EMPTY, STUCK)


@dataclass
class RobotState:
    """What a planner knows about one robot."""

    alive: bool = True
    vis: Visibility | None = None
    position: np.ndarray = field(default_factory=lambda: np.zeros(2))
    heading: float = 0.0
    awaiting: bool = False  # a move was sent and not yet observed
    idle_since: int = -1  # observation count at which it last got DONE (-1: not idle)
    target: np.ndarray | None = None  # committed target while awaiting


class FleetPlanner(FleetWork):
    """Base class; see the module docstring (the work left: :class:`planning.fleet_work.FleetWork`)."""

    def __init__(
        self,
        n_robots: int,
        *,
        bounds: tuple[float, float, float, float],
        resolution_m: float,
        mode: Mode,
        order: tuple[int, ...] | None,
        step_cap: int,
        visibility_config: object | None,
        teammate_radius_m: float | None = None,
        lam: float,
        separation_m: float,
        work: WorkConfig | None = None,
        goes_on: bool = True,
    ) -> None:
        if n_robots < 1:
            raise ValueError(f"n_robots must be >= 1, got {n_robots}")
        self.n_robots = int(n_robots)
        self._map = ExploredMap(bounds, resolution_m)
        self._robots = [RobotState() for _ in range(n_robots)]
        self._steps = {r: 0 for r in range(n_robots)}
        self._mode = Mode(mode)
        order = tuple(range(n_robots)) if order is None else tuple(order)
        if sorted(order) != list(range(n_robots)):
            raise ValueError(f"order must be a permutation of 0..{n_robots - 1}, got {order}")
        self._order = order
        self._turn = 0
        self._step_cap = int(step_cap)
        self._vis_config = visibility_config
        if teammate_radius_m is not None and not (teammate_radius_m > 0):
            raise ValueError(f"teammate_radius_m must be > 0 or None, got {teammate_radius_m!r}")
        self._teammate_radius = teammate_radius_m
        self.bodies = TeammateBodies(self._map, n_robots, teammate_radius_m)
        self._observations = 0
        self.decisions: list[Decision] = []
        self._lam = float(lam)
        self._separation = float(separation_m)
        self._work_cfg = work or WorkConfig()
        self.goes_on = bool(goes_on)
        self.tracker = WorkTracker(self._map.shape)
        self.trails = Trails(n_robots)
        self._work_cache: tuple[tuple, WorkLeft] | None = None
        self._reach_cache: dict[bool, tuple[tuple, bool]] = {}

    # ---------------------------------------------------------------- protocol
    @property
    def explored_map(self) -> ExploredMap:
        return self._map

    @property
    def steps(self) -> dict[int, int]:
        return dict(self._steps)

    @property
    def live(self) -> list[int]:
        return [r for r, s in enumerate(self._robots) if s.alive]

    def observe(self, robot: int, scan: Scan) -> Visibility:
        self._check_robot(robot)
        vis = visibility(scan, self._vis_config) if self._vis_config is not None else visibility(scan)
        self.observe_visibility(robot, vis, heading=float(scan.pose[2]))
        return vis

    def observe_visibility(self, robot: int, vis: Visibility, *, heading: float = 0.0) -> None:
        """Like :meth:`observe` for an already computed visibility function."""
        self._check_robot(robot)
        st = self._robots[robot]
        if not st.alive:
            raise ValueError(f"robot {robot} was removed and cannot observe")
        if st.awaiting or st.vis is None:
            self._steps[robot] += 1
        st.awaiting = False
        st.target = None
        st.vis = vis
        st.position = np.asarray(vis.origin, dtype=float).copy()
        st.heading = heading
        self.trails.add(robot, st.position)
        self.bodies.observed(robot, vis)
        self.tracker.observed(robot)
        self._observations += 1
        self._after_observe(robot, vis)

    def remove_robot(self, robot: int) -> None:
        self._check_robot(robot)
        st = self._robots[robot]
        if st.alive:
            st.alive = False
            st.awaiting = False
            self.bodies.lost(robot)
            self.tracker.forget(robot)
            self.trails.forget(robot)
            self._on_removed(robot)
            log.info("robot %d removed", robot)

    def restore_robot(self, robot: int) -> None:
        """``robot``, removed, is back (its station hears it again): it takes part again
        from its next observation, which counts as a vantage point of its own."""
        self._check_robot(robot)
        st = self._robots[robot]
        if not st.alive:
            st.alive, st.awaiting, st.target, st.idle_since = True, True, None, -1
            self.bodies.restored(robot)
            log.info("robot %d restored", robot)

    @property
    def done(self) -> bool:
        return self.done_reason is not None

    @property
    def done_reason(self) -> str | None:
        """Why the planner is done (one of :data:`END_REASONS`, or a subclass's own task
        end), None while it is not; see the module docstring."""
        live = self.live
        if not live:
            return NO_ROBOTS
        if any(self._robots[r].vis is None or self._robots[r].awaiting for r in live):
            return None
        if all(self._steps[r] >= self._step_cap for r in live):
            return STEP_CAP
        task = self._task_end()
        if task is not None:
            return task
        own_end = self._finished()
        holding = all(self._robots[r].idle_since == self._observations for r in live)
        if not (own_end or holding):
            return None
        if self._has_reachable_work():
            if own_end and not self.goes_on:
                return LIST_EMPTY
            return STUCK if holding else None
        return end_reason(self.work_left())

    @property
    def left_open(self) -> int | None:
        """How many listed horizons are still unexplored (None for a planner that lists
        none)."""
        return None

    def next_targets(self, ready: Collection[int]) -> dict[int, Decision]:
        live = self.live
        can = [r for r in live if r in set(ready) and not self._robots[r].awaiting
               and self._robots[r].vis is not None]
        if not live or self.done:
            return {}
        out: dict[int, Decision] = {}
        if self._mode is Mode.CONCURRENT:
            if len(can) != len(live):
                return {}
            for r in live:
                out[r] = self._commit(r)
            return out
        # sequential: nobody may be on the way
        if any(self._robots[r].awaiting for r in live):
            return {}
        for _ in range(self.n_robots):
            r = self._order[self._turn % self.n_robots]
            if not self._robots[r].alive:
                self._turn += 1
                continue
            if r not in can:
                return out
            self._turn += 1
            d = self._commit(r)
            out[r] = d
            if d.moves:
                return out
        return out

    # ---------------------------------------------------------------- helpers
    def _commit(self, r: int) -> Decision:
        st = self._robots[r]
        if self._steps[r] >= self._step_cap:
            d = self._hold(r, f"step cap {self._step_cap} reached")
        else:
            d = self._decide(r)
        if d.moves:
            st.awaiting = True
            st.target = d.target.copy()
            self.trails.add(r, d.waypoints[:-1])
            self.bodies.commanded(r, d.waypoints)
            st.idle_since = -1
        else:
            st.idle_since = self._observations
        self.decisions.append(d)
        log.debug("robot %d: %s %s", r, d.kind.value, d.reason)
        return d

    def _hold(self, r: int, reason: str) -> Decision:
        pos = self._robots[r].position.copy()
        return Decision(r, pos, pos[None, :], DecisionKind.DONE, reason, None, self._steps[r])

    def _others_points(self, r: int) -> np.ndarray:
        """``(k, 2)`` where the other live robots are or are going, metres."""
        pts = []
        for i in self.live:
            if i == r:
                continue
            st = self._robots[i]
            pts.append(st.target if st.target is not None else st.position)
        return np.array(pts) if pts else np.zeros((0, 2))

    def _check_robot(self, robot: int) -> None:
        if not (0 <= int(robot) < self.n_robots):
            raise ValueError(f"robot index {robot} outside 0..{self.n_robots - 1}")

    # ---------------------------------------------------------------- to override
    def _after_observe(self, robot: int, vis: Visibility) -> None:
        pass

    def _on_removed(self, robot: int) -> None:
        pass

    def _finished(self) -> bool:
        """The planner's own end (Algorithm 1: its list of horizons is empty)."""
        raise NotImplementedError

    def _surface_to_see(self) -> bool:
        """Whether the planner knows of unseen surface a robot has not yet been sent to
        see (horizon chasing: closed horizons whose hidden side is unseen)."""
        return False

    def _hidden_left(self) -> np.ndarray:
        """``(h, 2)`` occluding points of unseen surface robots were sent to see in vain."""
        return np.zeros((0, 2))

    def _surface_version(self) -> object:
        """Changes whenever :meth:`_surface_to_see` or :meth:`_hidden_left` may."""
        return 0

    def _task_end(self) -> str | None:
        """A task's own end that does not depend on the work left (target finding: the
        target is in view), or None."""
        return None

    def _decide(self, r: int) -> Decision:
        raise NotImplementedError


class BaselinePlanner(FleetPlanner):
    """Common set-up of the baseline planners (random walk, frontier) from a
    :class:`planning.baseline_config.BaselineConfig`."""

    def __init__(self, n_robots: int, config: BaselineConfig, rng: np.random.Generator) -> None:
        if not isinstance(config, BaselineConfig):
            raise ValueError(f"config must be a BaselineConfig, got {type(config).__name__}")
        super().__init__(n_robots, bounds=config.bounds, resolution_m=config.resolution_m,
                         mode=config.mode, order=None, step_cap=config.step_cap,
                         visibility_config=config.visibility,
                         teammate_radius_m=config.buffer_m if config.teammates_visible else None,
                         lam=config.buffer_m,
                         separation_m=2.0 * config.buffer_m, work=config.work)
        self.config = config
        self.rng = rng
