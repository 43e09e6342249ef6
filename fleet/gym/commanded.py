"""The environment's planner: it keeps the map and the horizons like ours, and asks the agent.

:class:`CommandedPlanner` is a :class:`planning.fleet_base.FleetPlanner` in concurrent mode:
it observes every scan (perception, explored map, teammates' bodies) and lists the open
horizons as our planners do (:class:`planning.edge_book.EdgeBook`, a horizon leaving the list
once what it hides has been seen). When every live robot has observed, it asks the agent for
one :class:`Command` per robot and turns each into a :class:`planning.Decision`:

- **hold** (no target, or a target within ``hold_radius_m`` of the robot): DONE, the robot
  stays where it is and takes no new scan;
- **a target**: a path through known free space keeping the buffer ``lambda`` to every seen
  boundary, from :func:`planning.free_space.free_path` (a vantage point a robot has
  observed from is returned to with ``min(lambda, its clearance)``, as a backtrack of
  Algorithm 1 does), so that a target one of our planners chose gets the path that planner
  would send; a target that is unseen, inside the buffer, or not reachable is replaced by
  the reachable point (cell centre, buffer kept, see :meth:`CommandedPlanner.route`)
  nearest to it, and a robot that can reach nowhere holds. A planner agent's own path to
  its target, offered with :meth:`fleet.gym.core.ExploreCore.offer_routes`, is taken as it
  is, so that the robot moves as that planner would move it under ``fleet run`` (in
  teleport motion a tank faces along its last segment, which shows in its next scan).

Ending: the planner is done as every planner is
(:attr:`planning.fleet_base.FleetPlanner.done_reason`), its own end being the horizon
planner's: no listed horizon is left. Then ``finished`` when the map also holds nothing a
robot could get to see (a slit of the seen surface no scan has filled, :mod:`planning.slits`,
counts as something to see while a robot can get in front of it and until one has observed
from there, as the horizon planner's look does), ``unreachable`` when what is left no robot's body can get to (both
judged by :mod:`planning.work_left` on the planner's own map, never ground truth); ``no
move to reachable work`` when every robot was held in a round while work was left (the
agent stopped the fleet: holding again would change nothing); ``no robots``.
:func:`exploration_over` tells which of these end the episode (all of them: a cap or a
stop truncates it instead). Choice: while a listed horizon is open the episode goes on even
if the work rule finds nothing reachable, as the horizon planner does -- so that planner,
driven through the environment, ends where it ends under ``fleet run``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fleet.gym.episode import STOP
from planning.config import HorizonConfig
from planning.edge_book import EdgeBook, OpenEdge
from planning.fleet_base import NO_ROBOTS, STUCK, FleetPlanner
from planning.free_space import free_path
from planning.grid_path import distances_from
from planning.slits import slit_book
from planning.types import Decision, DecisionKind, Mode
from planning.work_left import FINISHED, UNREACHABLE

if TYPE_CHECKING:
    from perception import Scan, Visibility


#: The ``done_reason`` values that terminate an episode.
TERMINAL_REASONS = (FINISHED, UNREACHABLE, STUCK, NO_ROBOTS)


def exploration_over(reason: str | None) -> bool:
    """Whether a planner's ``done_reason`` ends the episode (terminated): nothing reachable
    is left to see (``finished``, ``unreachable``), the agent held every robot (``no move
    to reachable work``: an absorbing state) or no robot is left -- as opposed to a cap or
    a stop (truncated) or not done at all. The one place the environment reads the
    planners' end reasons (:data:`planning.fleet_base.END_REASONS`)."""
    return reason in TERMINAL_REASONS


@dataclass(frozen=True)
class Command:
    """The agent's order for one robot: go to ``target`` ((2,) float64, metres), or hold
    (``target`` None); ``route`` ((k, 2) float64, metres, ending at ``target``), when
    given, is the path to take instead of the one :meth:`CommandedPlanner.route` would
    find (a planner agent's own path, :mod:`fleet.gym.planner_agent`)."""

    target: np.ndarray | None = None
    route: np.ndarray | None = None


class CommandedPlanner(FleetPlanner):
    """See the module docstring.

    Parameters
    ----------
    n_robots : int
    config : planning.HorizonConfig
        Bounds, map resolution, buffer ``lambda``, step cap, perception settings and the
        horizon book's tolerances (the mode is always concurrent).
    ask : callable
        ``ask() -> dict[int, Command] | STOP``, called once per round.
    hold_radius_m : float
        A target this close to the robot is a hold, metres.
    footprint_radius_m : float
        The robot's footprint radius, metres (0 for the point observer): no target closer
        than this to a seen boundary is taken.
    """

    def __init__(self, n_robots: int, config: HorizonConfig, ask: Any,
                 hold_radius_m: float, *, footprint_radius_m: float) -> None:
        super().__init__(n_robots, bounds=config.bounds, resolution_m=config.resolution_m,
                         mode=Mode.CONCURRENT, order=None, step_cap=config.step_cap,
                         visibility_config=config.visibility,
                         teammate_radius_m=config.lam if config.teammates_visible else None,
                         lam=config.lam, separation_m=config.separation, work=config.work)
        self.config = config
        self._ask = ask
        self.hold_radius_m = float(hold_radius_m)
        self.footprint_radius_m = float(footprint_radius_m)
        self.book = EdgeBook(self._map, config.probe, config.merge, config.shadow_tol_m,
                             shadow_tol_sigmas=config.shadow_tol_sigmas,
                             max_approaches=config.max_approaches, on_body=self.bodies.on_body)
        self.slits = slit_book(config)
        self._shown: list[tuple[OpenEdge, ...]] = [() for _ in range(n_robots)]
        self._commands: dict[int, Command] | None = None
        self.stopped: str | None = None
        #: ``(robot, scan)`` in the order observed since the last round (planner agents
        #: replay them into planners of their own).
        self.new_scans: list[tuple[int, Scan]] = []
        self.poses = np.zeros((n_robots, 3))
        #: per robot, the waypoints of its last move (from where it stood) or None.
        self.sent: list[np.ndarray | None] = [None] * n_robots
        self.rounds = 0

    # ---------------------------------------------------------------- observing
    def observe(self, robot: int, scan: Scan) -> Visibility:
        vis = super().observe(robot, scan)
        self.poses[robot] = np.asarray(scan.pose, dtype=float)
        self.new_scans.append((robot, scan))
        return vis

    def _after_observe(self, robot: int, vis: Visibility) -> None:
        index = self.bodies.index_of(vis)
        self.book.prune(vis, None if index is None else self._map.boundary_of(index))
        self.book.remark()
        self._shown[robot] = tuple(self.book.ingest(robot, vis))
        if self.slits is not None:
            self.slits.observe(vis, len(self._map.visibilities) - 1, self.bodies.on_body)

    def _finished(self) -> bool:
        return not self.book.open

    def _surface_to_see(self) -> bool:
        return self.slits is not None and self.slits.to_look(self._map, self._positions()).size > 0

    def _surface_version(self) -> int:
        return 0 if self.slits is None else self.slits.version

    @property
    def left_open(self) -> int:
        return len(self.book.open)

    @property
    def done_reason(self) -> str | None:
        return self.stopped or super().done_reason

    def open_horizons(self, robot: int) -> list[OpenEdge]:
        """The listed horizons robot ``robot``'s latest view shows, nearest first."""
        pos = self.poses[robot, :2]
        edges = [e for e in self._shown[robot] if e.id in self.book.open]
        return sorted(edges, key=lambda e: float(np.hypot(*(e.near - pos))))

    def latest_visibility(self, robot: int) -> Visibility | None:
        """The visibility function of ``robot``'s latest scan (None before its first)."""
        return self._robots[robot].vis

    def position(self, robot: int) -> np.ndarray:
        """``(2,)`` where ``robot`` last observed from, metres."""
        return self.poses[robot, :2].copy()

    # ---------------------------------------------------------------- deciding
    def next_targets(self, ready: Any) -> dict[int, Decision]:
        try:
            out = super().next_targets(ready)
        finally:
            self._commands = None
        if out:
            self.rounds += 1
            self.new_scans = []
        return out

    def _decide(self, r: int) -> Decision:
        if self._commands is None:
            answer = self._ask()
            if answer is STOP:
                self.stopped = "stopped"
                answer = {}
            self._commands = dict(answer)
            self.sent = [None] * self.n_robots
        if self.stopped:
            return self._hold(r, "the episode was stopped")
        command = self._commands.get(r, Command())
        target = command.target
        here = self.position(r)
        if target is None or math.dist(target, here) < self.hold_radius_m:
            return self._hold(r, "the agent holds this robot")
        route = command.route if command.route is not None else \
            self.route(here, np.asarray(target, dtype=float))
        if route is None:
            return self._hold(r, "no reachable point near the agent's target")
        self.sent[r] = route
        asked = "" if math.dist(route[-1], target) < 1e-9 else \
            f" (asked for {np.round(target, 3).tolist()}, not reachable)"
        return Decision(r, route[-1].copy(), route, DecisionKind.TARGET,
                        f"the agent's target{asked}, {len(route)} waypoint(s)", None,
                        self._steps[r])

    def route(self, start: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """``(k, 2)`` waypoints from ``start`` to ``target`` or to the reachable point
        nearest it (see the module docstring); None when nothing can be reached.

        A target must keep the buffer ``lambda`` to every seen boundary -- but a vantage
        point some robot has observed from may be returned to with what it keeps now, as
        Algorithm 1 backtracks -- so that a robot stays where the work rule
        (:mod:`planning.work_left`) counts it able to move on. Otherwise the point nearest
        the target is searched among the cells that keep ``lambda`` and can be reached; if
        the robot stands too close to a boundary to reach any, among those that keep
        ``min(lambda, c - h / 2)`` (``c`` its clearance, ``h`` the cell size, at least the
        footprint), so that it may leave again.
        """
        m = self._map
        lam = self.config.lam
        foot = self.footprint_radius_m
        target = np.clip(target, m.bounds[:2], m.bounds[2:])
        clear = float(m.clearance(target[None, :])[0])
        visited = m.vantage_points()
        been = visited.shape[0] > 0 and float(np.min(np.hypot(*(visited - target).T))) < 1e-9
        need = min(lam, clear) if been else lam
        if clear >= max(foot, need - 1e-12):
            path = free_path(m, start, target, need)
            if path is not None:
                return path
        here = float(m.clearance(start[None, :])[0])
        for need in (lam, min(lam, max(foot, here - 0.5 * m.resolution_m))):
            path = self._nearest_reachable(start, target, need)
            if path is not None:
                return path
        return None

    def _nearest_reachable(self, start: np.ndarray, target: np.ndarray,
                           need: float) -> np.ndarray | None:
        """A path to the cell nearest ``target`` among those ``need`` clear of every seen
        boundary and reachable from ``start`` through such cells, or None."""
        m = self._map
        mask = m.traversable_mask(need)
        dist, _ = distances_from(mask, tuple(m.cell_of(start)[0]), m.resolution_m)
        cells = np.argwhere(mask & np.isfinite(dist))
        if cells.shape[0] == 0:
            return None
        centres = m.centre_of(cells)
        off = np.hypot(*(centres - target).T)
        order = np.lexsort((dist[cells[:, 0], cells[:, 1]], off))
        for k in order[:8]:  # the nearest few: the path search may still refuse one
            path = free_path(m, start, centres[k], need)
            if path is not None:
                return path
        return None
