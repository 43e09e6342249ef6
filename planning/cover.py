"""A move that shows unknown space: the frontier step shared by the planners.

When Algorithm 1's list of horizons is empty (or holds only horizons no robot can get
past) while the map still has reachable work (:mod:`planning.work_left`), the horizon
planner goes on with this step, as the frontier baseline does at every step.

**Choice of the vantage point.** For each reachable item of one robot, the candidate
vantage cells are the cells of the robot's component it may stand on (traversable and
``lambda`` from every unknown cell, :func:`planning.work_left.standing_cells`: a vantage on
the very edge of unknown space may stand within the buffer of a surface not yet seen) that
see one of the item's frontier cells along a straight line of free cells (rays cast from
a few of them, :func:`planning.work_left.grid_view`). A
cell within a cell's width of a vantage point already observed from is skipped (what it
shows is in the map already), and so is one within ``separation_m`` of another robot's
target; an item whose cells another robot is already sent to see is left to it.

Of those, the :data:`CANDIDATES` nearest by path through known free space (Dijkstra over
the traversable cells) and as many spread over the rest are scored by the unknown space
they would show, ``gain - PATH_COST * path``: ``gain`` is the area of open unknown cells
on straight lines from the cell through free and open unknown cells (the usual optimistic
estimate of frontier exploration: unknown space is taken to be free), in square metres;
``path`` is in metres. Seeing the frontier cells themselves is a poor measure: from just
outside a doorway the whole frontier across it is in view while a step through it shows a
room. Ties go to the shorter path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planning.explored_map import ExploredMap
from planning.free_space import free_path, point_is_safe
from planning.grid_path import distances_from
from planning.work_left import (RAY_SOURCES, WorkItem, WorkLeft, grid_view, observed_cells, open_unknown,
                                 reachable_components, spread, standing_cells)

#: Vantage cells scored per item (the nearest half by path, the rest spread over the others).
CANDIDATES = 24
#: Square metres of unknown space a metre of path is worth (see the module docstring).
PATH_COST = 0.05
#: Candidate vantage points, best first, given the exact path test before a step gives up.
PLAN_TRIES = 8


@dataclass(frozen=True, eq=False)
class CoverStep:
    """The frontier step of one robot.

    Attributes
    ----------
    target : (2,) float64, metres
    waypoints : (k, 2) float64, metres, ending at ``target``
    aimed : (j, 2) int
        The item's frontier cells the target sees (tried once the robot observes there).
    item : WorkItem
    path_m : float
        Length of the path to the target, metres.
    gain_m2 : float
        Unknown area the target may show, square metres (see the module docstring).
    """

    target: np.ndarray
    waypoints: np.ndarray
    aimed: np.ndarray
    item: WorkItem
    path_m: float
    gain_m2: float

    def reason(self, work: WorkLeft) -> str:
        c = self.item.centre
        return (f"{work.describe()}: to {self.target.round(3).tolist()} to see the frontier "
                f"at ({c[0]:.2f}, {c[1]:.2f}) (up to {self.gain_m2:.2f} m^2 of unknown space in "
                f"view), path {self.path_m:.2f} m, {self.waypoints.shape[0]} waypoint(s)")


def _candidates(cells: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Up to :data:`CANDIDATES` of ``cells (k, 2)`` with finite ``dist``: the nearest half
    and the rest spread over the others by distance."""
    d = dist[cells[:, 0], cells[:, 1]]
    ok = np.isfinite(d)
    cells, d = cells[ok], d[ok]
    if cells.shape[0] <= CANDIDATES:
        return cells[np.argsort(d, kind="stable")]
    order = np.argsort(d, kind="stable")
    half = CANDIDATES // 2
    rest = order[half:]
    pick = rest[np.linspace(0, rest.size - 1, CANDIDATES - half).round().astype(int)]
    return cells[np.concatenate((order[:half], pick))]


def _vantage_pool(emap: ExploredMap, free: np.ndarray, comp: np.ndarray, label: int,
                  item: WorkItem, range_m: float) -> np.ndarray:
    """``(j, 2)`` cells of component ``label`` that see one of ``item``'s cells: its own
    cells in the component and the cells rays from a few of them reach."""
    if label <= 0:
        return np.zeros((0, 2), dtype=np.int64)
    seen = np.zeros(free.shape, dtype=bool)
    for r, c in spread(item.cells, RAY_SOURCES):
        grid_view(emap, free, (int(r), int(c)), range_m, out=seen)
    v = item.vantages.reshape(-1, 2)
    seen[v[:, 0], v[:, 1]] = True
    return np.argwhere(seen & (comp == label))


def plan_cover(emap: ExploredMap, work: WorkLeft, robot: int, position: np.ndarray, *,
               lam: float, seal_m: float, range_m: float, others: np.ndarray, separation_m: float,
               claimed: np.ndarray | None = None) -> CoverStep | None:
    """The frontier step of ``robot`` at ``position (2,)`` (see the module docstring), or
    None when none of its reachable items can be planned to.

    Parameters
    ----------
    seal_m : float
        The sealing distance of :func:`planning.work_left.open_unknown`, metres.
    others : (m, 2) float64, metres
        Where the other robots are or are going.
    claimed : (ny, nx) bool or None
        Frontier cells other robots are already sent to see.
    """
    items = [it for it in work.reachable if robot in it.robots]
    if not items:
        return None
    mask = emap.traversable_mask(lam)
    start = tuple(int(v) for v in emap.cell_of(position)[0])
    dist, _ = distances_from(mask, start, emap.resolution_m)
    comp, mine = reachable_components(emap, np.asarray(position, dtype=float)[None, :], lam)
    free = emap.free_mask
    unk = open_unknown(emap, seal_m)
    clear = free | unk
    res = emap.resolution_m
    away = standing_cells(emap, lam)
    been = observed_cells(emap)
    ranked: list[tuple[float, float, float, WorkItem, np.ndarray, np.ndarray]] = []
    for item in items:
        if claimed is not None and claimed[item.cells[:, 0], item.cells[:, 1]].any():
            continue
        pool = _vantage_pool(emap, free, comp, mine[0], item, range_m)
        pool = pool[away[pool[:, 0], pool[:, 1]]]
        targets = np.zeros(free.shape, dtype=bool)
        targets[item.cells[:, 0], item.cells[:, 1]] = True
        for cell in _candidates(pool, dist):
            if been[cell[0], cell[1]]:
                continue  # its view is in the map already
            p = emap.centre_of(cell[None, :])[0]
            if others.size and float(np.min(np.hypot(*(others - p).T))) < separation_m:
                continue
            here = (int(cell[0]), int(cell[1]))
            aimed = np.argwhere(grid_view(emap, free, here, range_m) & targets)
            if aimed.shape[0] == 0 and (item.vantages == cell).all(axis=1).any():
                # a ray from one of the item's cells found it: lines over the grid are not
                # symmetric, and the view from here can miss the cells that see it
                aimed = item.cells
            if aimed.shape[0] == 0:
                continue
            gain = float(np.count_nonzero(grid_view(emap, clear, here, range_m) & unk)) * res * res
            path_m = float(dist[cell[0], cell[1]])
            ranked.append((PATH_COST * path_m - gain, path_m, gain, item, p, aimed))
    # the best first; the grid's distances are those of cell centres, so the exact path
    # test can refuse a candidate (too close to a boundary point, or no safe polyline):
    # the next is tried rather than no step at all
    ranked.sort(key=lambda c: (c[0], c[1]))
    for _, path_m, gain, item, target, aimed in ranked[:PLAN_TRIES]:
        if not point_is_safe(emap, target, min(lam, float(emap.clearance(target)[0]))):
            continue
        waypoints = free_path(emap, position, target, lam)
        if waypoints is None:
            continue
        length = float(np.sum(np.hypot(*np.diff(np.vstack((position, waypoints)), axis=0).T)))
        return CoverStep(target.copy(), waypoints, aimed, item,
                         length if math.isfinite(length) else path_m, gain)
    return None
