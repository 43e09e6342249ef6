"""Random-walk baseline (Section 3.3.2, Fig. 5 (c)).

Each step the next vantage point is drawn uniformly from the region currently visible from
the robot (``Xi >= 0`` of its latest scan, inside the arena), among the points that keep the
buffer ``lambda`` to every seen boundary and that the robot can reach by a straight safe
move (rejection sampling over the bounding box of the visible polygon; the reachability
filter is the only departure from plain uniformity, and removes only points a footprint could
not go to). The walk stops at the step cap (400 in the paper) or once the boundary is
explored, judged as for Algorithm 1: no listed horizon still hides unseen surface
(:mod:`planning.edge_book`; the walk never goes for one) and the map holds no work a robot
can get to see (:mod:`planning.work_left`).

The walk keeps its book of horizons lazily. Its moves never read the book, and its stopping
test needs the book only once the map shows no frontier a robot can reach, so observations
wait in a queue until then (or until :attr:`RandomWalkPlanner.left_open` is read). Bringing
the book up to date first tests the horizons listed before against the points of each
queued observation (:meth:`~planning.edge_book.EdgeBook.prune`), then lists each queued
observation's horizons, in order, against the whole map as it is now
(:meth:`~planning.edge_book.EdgeBook.ingest`). A horizon is then tested once, against
surface seen after it as well as before, where an eager book tests it on arrival and again
after every later scan: the same point tests over the same points; the tests that read the
map itself (the room test of :attr:`~planning.edge_book.EdgeBook.drop_without_room`, the
joint shadow's depth at the far side) see the later map. Why: the book's side tests took
more than a third of a walk's step (on ``fig5@2``, 345 steps), and most of a walk is spent
with frontier left. The walks are the same; where they stop may differ: on ``fig5@0-39``
(point observer) 39 of 40 stopped at the same step, and ``fig5@38`` walked 82 steps to all
of the boundary where the eager book had stopped it at 48 steps and 99.6 %.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planning.baseline_config import BaselineConfig
from planning.edge_book import EdgeBook
from planning.fleet_base import BaselinePlanner
from planning.free_space import segment_is_safe
from planning.types import Decision, DecisionKind

if TYPE_CHECKING:
    from perception import Visibility


class RandomWalkPlanner(BaselinePlanner):
    """Random walk in the visible region; see the module docstring."""

    follows_trails = False  # its moves go where it sees, never back along its way

    def __init__(self, n_robots: int, config: BaselineConfig, rng: np.random.Generator) -> None:
        super().__init__(n_robots, config, rng)
        self.book = EdgeBook(self._map, config.probe, config.merge, config.shadow_tol_m,
                             shadow_tol_sigmas=config.shadow_tol_sigmas, refresh_matches=False,
                             drop_without_room=True)
        self._queued: list[tuple[int, Visibility, int]] = []  # (robot, observation, map index)

    def _after_observe(self, robot: int, vis: Visibility) -> None:
        self._queued.append((robot, vis, len(self._map.visibilities) - 1))

    def _book_now(self) -> EdgeBook:
        """The book brought up to date with every observation (the module docstring)."""
        queued, self._queued = self._queued, []
        for _, vis, _ in queued:
            self.book.prune(vis)
        for robot, vis, index in queued:
            self.book.ingest(robot, vis, index)
        return self.book

    def _finished(self) -> bool:
        return not self._has_reachable_work(quick=True) and not self._book_now().open

    @property
    def left_open(self) -> int:
        return len(self._book_now().open)

    def _decide(self, r: int) -> Decision:
        cfg = self.config
        st = self._robots[r]
        vis = st.vis
        assert vis is not None
        poly = np.asarray(vis.polygon(), dtype=float)
        xmin, ymin, xmax, ymax = cfg.bounds
        lo = np.maximum(poly.min(axis=0), [xmin, ymin])
        hi = np.minimum(poly.max(axis=0), [xmax, ymax])
        others = self._others_points(r)
        drawn = 0
        batch = 64
        while drawn < cfg.samples:
            cand = self.rng.uniform(lo, hi, size=(batch, 2))
            drawn += batch
            ok = np.asarray(vis.xi(cand), dtype=float) >= 0.0
            ok &= self._map.clearance(cand) >= cfg.buffer_m
            if others.size:
                ok &= np.min(np.hypot(cand[:, None, 0] - others[None, :, 0],
                                      cand[:, None, 1] - others[None, :, 1]), axis=1) >= 2 * cfg.buffer_m
            for p in cand[ok]:
                if segment_is_safe(self._map, st.position, p, cfg.buffer_m):
                    reason = f"uniform draw in the visible region ({drawn} drawn)"
                    return Decision(r, p, p[None, :], DecisionKind.RANDOM, reason, None, self._steps[r])
        return self._hold(r, f"no reachable point in the visible region after {drawn} draws")
