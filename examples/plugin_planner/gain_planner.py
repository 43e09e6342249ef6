"""An example planner plug-in for horizon-fleet: greedy next-best-view by frontier gain.

It meets ``planning.protocol.Planner`` from scratch (it does not derive from our planners),
to show what a plug-in has to do; it uses the toolbox every planner may use: perception of
a scan (``perception.visibility``), the explored map (``planning.ExploredMap``), safe moves
(``planning.free_space``) and frontier cells (``planning.work_left.frontier_mask``).

Run it by module path from this folder, or, once this folder is installed
(``pip install examples/plugin_planner``), by its registered name::

    fleet run --world fig6 --planner gain_planner:GainPlanner
    fleet run --world fig6 --planner gain

How it chooses: every robot looks at candidate vantage points on rays from where it
stands (every 15 degrees, at 0.25 m steps), keeps those it can reach by a straight move
that stays ``setup.buffer_m`` clear of every boundary seen so far, and scores each by
``gain / (1 + distance_m)``, where the gain is the number of frontier cells (seen free
cells next to unseen ones) within ``view_radius_m`` of it. It goes to the best; a robot
with no candidate of positive gain holds (DONE). Frontier cells within ``view_radius_m`` of
a vantage point that are still frontier once its scan is in the map are dropped for good
(the robot stood where their gain was counted and did not see them), so every move uses up
the gain it went for and the planner ends. The planner is done once every robot holds
(``done_reason`` "no gain left": it does not judge whether anything reachable is left, as
our planners do, so it does not claim "finished") or at the step cap. Teammates: hits
within ``footprint_radius_m + 0.05`` of where another robot stood when a scan was taken are
its chassis, not a boundary, and are left out of the map. Turns: concurrent (everyone
decides from one snapshot once all have observed) or sequential (one robot at a time, in
order, when nobody is moving).
"""

from __future__ import annotations

import math
from collections.abc import Collection

import numpy as np

import perception
from planning import Decision, DecisionKind, ExploredMap, Mode
from planning.free_space import segment_is_safe
from planning.work_config import WorkConfig
from planning.work_left import frontier_mask

#: Explored-map cell size, metres.
RESOLUTION_M = 0.05


class GainPlanner:
    """Greedy next-best-view; see the module docstring.

    Parameters
    ----------
    n_robots : int
    setup : fleet.api.PlannerSetup
        Arena bounds, footprint, buffer, turn mode, step cap, perception settings.
    rng : numpy.random.Generator
        Unused: the planner is deterministic.
    view_radius_m : float
        Frontier cells within this distance of a candidate count as its gain, metres.
    """

    def __init__(self, n_robots: int, setup, rng: np.random.Generator,
                 view_radius_m: float = 1.0) -> None:
        self.setup = setup
        self.view_radius_m = float(view_radius_m)
        #: the protocol's ``explored_map``: a plain attribute does as well as a property
        self.explored_map = ExploredMap(setup.bounds, RESOLUTION_M)
        self._map = self.explored_map
        self._pos = np.zeros((n_robots, 2))
        self._steps = {r: 0 for r in range(n_robots)}
        self._live = set(range(n_robots))
        self._moving: set[int] = set()
        self._idle: set[int] = set()
        self._turn = 0
        self._dropped = np.zeros(self._map.shape, dtype=bool)
        vis_cfg = setup.visibility
        # unknown cells this close to a seen surface are an obstacle's inside: no frontier
        self._seal_m = WorkConfig().seal(RESOLUTION_M, vis_cfg.noise_sigma_m,
                                         vis_cfg.noise_sigma_rel, 0.5 * self._map.diagonal)
        self._unsorted: list[tuple[int, int]] = []  # (map index, robot) not yet cleaned

    # -- the protocol -------------------------------------------------------------------
    def observe(self, robot: int, scan: perception.Scan) -> perception.Visibility:
        vis = perception.visibility(scan, self.setup.visibility)
        self._unsorted.append((self._map.add(vis), robot))
        if robot in self._moving or self._steps[robot] == 0:
            self._steps[robot] += 1
        self._moving.discard(robot)
        self._pos[robot] = vis.origin
        return vis

    def next_targets(self, ready: Collection[int]) -> dict[int, Decision]:
        self._drop_teammates()
        if self.done or self._moving:
            return {}
        live = sorted(self._live)
        if self.setup.mode is Mode.CONCURRENT:
            if not set(live) <= set(ready):
                return {}
            return {r: self._decide(r) for r in live}
        r = live[self._turn % len(live)]  # sequential: one robot, in order
        if r not in ready:
            return {}
        self._turn += 1
        return {r: self._decide(r)}

    def remove_robot(self, robot: int) -> None:
        self._live.discard(robot)
        self._moving.discard(robot)
        self._idle.discard(robot)

    @property
    def done(self) -> bool:
        if not self._live:
            return True
        capped = all(self._steps[r] >= self.setup.step_cap for r in self._live)
        return capped or (not self._moving and self._live <= self._idle)

    @property
    def done_reason(self) -> str | None:
        if not self.done:
            return None
        return "step cap" if self._live - self._idle else "no gain left"

    @property
    def steps(self) -> dict[int, int]:
        return dict(self._steps)

    # -- choosing -----------------------------------------------------------------------
    def _frontier(self) -> np.ndarray:
        return frontier_mask(self._map, self._seal_m, min_unknown_cells=4)[0] & ~self._dropped

    def _drop_teammates(self) -> None:
        """Leave the teammates' chassis out of the scans observed since the last call (the
        robots stood still while those were taken: the station hands scans over when no
        robot is moving, and all have reported where), then drop the frontier cells those
        vantage points did not see."""
        radius = self.setup.footprint_radius_m + 0.05
        unsorted, self._unsorted = self._unsorted, []
        for index, robot in unsorted:
            others = np.array([self._pos[i] for i in self._live if i != robot]).reshape(-1, 2)
            hits = self._map.raw_boundary_of(index)
            if others.shape[0] and hits.shape[0]:
                near = np.hypot(hits[:, None, 0] - others[None, :, 0],
                                hits[:, None, 1] - others[None, :, 1]).min(axis=1)
                self._map.drop_boundary(index, near <= radius)
        for index, _ in unsorted:
            self._drop_seen_from(self._map.visibilities[index].origin)

    def _drop_seen_from(self, origin: np.ndarray) -> None:
        near = np.hypot(*(self._map.cell_centres() - origin).transpose(2, 0, 1))
        self._dropped |= (near <= self.view_radius_m) & self._frontier()

    def _decide(self, r: int) -> Decision:
        here = self._pos[r].copy()
        front = self._map.cell_centres()[self._frontier()]
        others = [self._pos[i] for i in self._live if i != r]
        best, best_score = None, 0.0
        if front.shape[0]:
            for p in self._candidates(here):
                if others and min(math.dist(p, o) for o in others) < 2 * self.setup.buffer_m:
                    continue
                gain = int(np.count_nonzero(np.hypot(*(front - p).T) <= self.view_radius_m))
                score = gain / (1.0 + math.dist(p, here))
                if score > best_score and segment_is_safe(self._map, here, p, self.setup.buffer_m):
                    best, best_score = p, score
        if best is None:
            self._idle.add(r)
            return Decision(r, here, here[None, :], DecisionKind.DONE,
                            "no reachable candidate sees a frontier", None, self._steps[r])
        self._idle.discard(r)
        self._moving.add(r)
        return Decision(r, best, best[None, :], DecisionKind.FRONTIER,
                        f"best frontier gain per metre ({best_score:.1f})", None, self._steps[r])

    def _candidates(self, here: np.ndarray) -> np.ndarray:
        """``(k, 2)`` points on rays from ``here``, inside the arena, metres."""
        angles = np.radians(np.arange(0.0, 360.0, 15.0))
        dists = np.arange(0.25, self._map.diagonal, 0.25)
        pts = here + (dists[None, :, None]
                      * np.stack((np.cos(angles), np.sin(angles)), axis=1)[:, None, :])
        pts = pts.reshape(-1, 2)
        xmin, ymin, xmax, ymax = self.setup.bounds
        inside = ((pts[:, 0] > xmin) & (pts[:, 0] < xmax)
                  & (pts[:, 1] > ymin) & (pts[:, 1] < ymax))
        pts = pts[inside]
        seen = self._map.is_seen(pts) & (self._map.clearance(pts) >= self.setup.buffer_m)
        return pts[seen]
