"""Random-walk baseline (Section 3.3.2, Fig. 5 (c)).

Each step the next vantage point is drawn uniformly from the region currently visible from
the robot (``Xi >= 0`` of its latest scan, inside the arena), among the points that keep the
buffer ``lambda`` to every seen boundary and that the robot can reach by a straight safe
move (rejection sampling over the bounding box of the visible polygon; the reachability
filter is the only departure from plain uniformity, and removes only points a footprint could
not go to). The walk stops at the step cap (400 in the paper) or once the boundary is
explored, judged exactly as for Algorithm 1: no listed horizon still hides unseen surface
(:mod:`planning.edge_book`, kept up to date from every observation; the walk never goes
for one) and the map holds no work a robot can get to see (:mod:`planning.work_left`).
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

    def __init__(self, n_robots: int, config: BaselineConfig, rng: np.random.Generator) -> None:
        super().__init__(n_robots, config, rng)
        self.book = EdgeBook(self._map, config.probe, config.merge, config.shadow_tol_m,
                             shadow_tol_sigmas=config.shadow_tol_sigmas, refresh_matches=False,
                             drop_without_room=True)

    def _after_observe(self, robot: int, vis: Visibility) -> None:
        self.book.prune(vis)
        self.book.ingest(robot, vis)

    def _finished(self) -> bool:
        return not self.book.open and not self._has_reachable_work(quick=True)

    @property
    def left_open(self) -> int:
        return len(self.book.open)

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
