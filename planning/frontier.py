"""Frontier-based exploration baseline (Yamauchi 1997).

Frontier cells are free cells of the explored grid 4-adjacent to unknown cells; occupied
cells are first grown by one cell so that the never-seen interior of an obstacle, walled in
by its reconstructed boundary, makes no frontier through gaps between boundary samples.
Frontier cells are grouped into 8-connected clusters; clusters of fewer than
``min_cluster_cells`` are ignored. The robot goes to the nearest cluster by path length
through known free space: to the traversable cell (free, ``lambda`` from every occupied
cell) within ``frontier_reach_m`` of the cluster with the smallest Dijkstra distance.
Frontier cells that are still frontier after a robot has stood within reach of them are
dropped for good (they cannot be seen from where a footprint can go). Exploration ends when
no cluster is left.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from planning.baseline_config import BaselineConfig
from planning.fleet_base import BaselinePlanner
from planning.free_space import point_is_safe, segment_is_safe
from planning.grid_path import distances_from, shortcut, walk_back
from planning.types import Decision, DecisionKind

if TYPE_CHECKING:
    from perception import Visibility


def frontier_cells(free: np.ndarray, unknown: np.ndarray, occupied: np.ndarray) -> np.ndarray:
    """``(ny, nx)`` bool: free cells 4-adjacent to unknown cells not next to occupied ones."""
    grown = ndimage.binary_dilation(occupied, structure=np.ones((3, 3), bool))
    unk = unknown & ~grown
    four = ndimage.generate_binary_structure(2, 1)
    return free & ~grown & ndimage.binary_dilation(unk, structure=four)


class FrontierPlanner(BaselinePlanner):
    """Nearest-frontier exploration; see the module docstring."""

    def __init__(self, n_robots: int, config: BaselineConfig, rng: np.random.Generator) -> None:
        super().__init__(n_robots, config, rng)
        self._dropped = np.zeros(self._map.shape, dtype=bool)
        self._visited: list[np.ndarray] = []
        self._cache: tuple[int, np.ndarray, int] | None = None

    def _after_observe(self, robot: int, vis: Visibility) -> None:
        self._visited.append(np.asarray(vis.origin, dtype=float).copy())

    def frontier_clusters(self) -> tuple[np.ndarray, int]:
        """``(labels (ny, nx) int, count)`` of the current, not dropped frontier clusters."""
        if self._cache is not None and self._cache[0] == self._map.version:
            return self._cache[1], self._cache[2]
        m = self._map
        front = frontier_cells(m.free_mask, m.unknown_mask, m.occupied_mask) & ~self._dropped
        labels, n = ndimage.label(front, structure=np.ones((3, 3), bool))
        if n:
            sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, n + 1))
            small = np.flatnonzero(sizes < self.config.min_cluster_cells) + 1
            labels[np.isin(labels, small)] = 0
            # frontier cells a robot has already stood within reach of cannot be seen from
            # where a footprint can go: drop them (and clusters left too small)
            centres = m.cell_centres()
            for p in self._visited:
                near = np.hypot(centres[..., 0] - p[0], centres[..., 1] - p[1]) <= self.config.reach + 0.5 * m.resolution_m
                self._dropped |= near & (labels > 0)
            self._visited.clear()
            front &= ~self._dropped
            labels, n = ndimage.label(front, structure=np.ones((3, 3), bool))
            if n:
                sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(1, n + 1))
                small = np.flatnonzero(sizes < self.config.min_cluster_cells) + 1
                labels[np.isin(labels, small)] = 0
                kept = np.unique(labels[labels > 0])
                remap = np.zeros(labels.max() + 1, dtype=int)
                remap[kept] = np.arange(1, kept.size + 1)
                labels, n = remap[labels], int(kept.size)
        self._cache = (m.version, labels, n)
        return labels, n

    def _finished(self) -> bool:
        return self.frontier_clusters()[1] == 0

    def _decide(self, r: int) -> Decision:
        cfg = self.config
        m = self._map
        labels, n = self.frontier_clusters()
        if n == 0:
            return self._hold(r, "no frontier left")
        st = self._robots[r]
        mask = m.traversable_mask(cfg.buffer_m)
        start = tuple(m.cell_of(st.position)[0])
        dist, pred = distances_from(mask, start, m.resolution_m)
        reach_cells = max(1, int(math.ceil(cfg.reach / m.resolution_m)))
        yy, xx = np.mgrid[-reach_cells : reach_cells + 1, -reach_cells : reach_cells + 1]
        disc = (xx**2 + yy**2) * m.resolution_m**2 <= cfg.reach**2
        others = self._others_points(r)
        best = None
        for lab in range(1, n + 1):
            near = ndimage.binary_dilation(labels == lab, structure=disc) & mask & np.isfinite(dist)
            if not near.any():
                continue
            cells = np.argwhere(near)
            d = dist[near]
            order = np.argsort(d)
            for k in order[:20]:
                c = cells[k]
                p = m.centre_of(c[None, :])[0]
                if others.size and np.min(np.hypot(*(others - p).T)) < 2 * cfg.buffer_m:
                    continue
                if best is None or d[k] < best[0]:
                    best = (float(d[k]), lab, tuple(c), p)
                break
        if best is None:
            return self._hold(r, f"{n} frontier cluster(s), none reachable")
        dmin, lab, cell, p = best
        chain = walk_back(pred, cell)
        pts = m.centre_of(chain)
        pts[0] = st.position
        if not point_is_safe(m, p, cfg.buffer_m):
            return self._hold(r, f"frontier cluster {lab}: goal cell not safe")

        def clear(a: np.ndarray, b: np.ndarray) -> bool:
            return segment_is_safe(m, a, b, cfg.buffer_m)

        wps = shortcut(pts, clear)[1:] if pts.shape[0] > 1 else p[None, :]
        if wps.shape[0] == 0:
            wps = p[None, :]
        target = wps[-1].copy()
        size = int(np.sum(labels == lab))
        reason = (f"nearest frontier cluster {lab} of {n} ({size} cells) at path length "
                  f"{dmin:.2f} m, {wps.shape[0]} waypoint(s)")
        return Decision(r, target, wps, DecisionKind.FRONTIER, reason, None, self._steps[r])
