r"""What is left to see on an explored map, and whether a robot's body can get to see it.

A run may say ``finished`` only when nothing reachable is left to see. This module decides
that from the planner's own explored map (never from ground truth), the same way for every
planner.

**Work.** Unseen boundary always lies in unknown space, and unknown space can only come
into view across its border with known free space. So the work left is the *frontier*: the
free cells (``phi >= 0``, no boundary point) 4-adjacent to *open* unknown cells. An unknown
cell is open unless it lies within ``seal_m`` of a reconstructed boundary point: an unknown
cell that close to seen surface is the inside of an obstacle (or the sliver a binned
``rho`` cannot resolve at a surface), not space the sensor could look into. The cells in
the shadow a horizon casts lie along the ray past its occluding point, away from any seen
surface, and stay open: the frontier along that ray is what the horizon hides. Frontier
cells are grouped into 8-connected clusters, one :class:`WorkItem` each; a cluster whose
open unknown neighbours all belong to components of fewer than ``min_unknown_cells`` cells
is below the map's resolution and is not work.

**Reachable.** A body of buffer ``lambda`` moves over *traversable* cells: free, at least
``lambda`` from every reconstructed boundary point, 4-connected to a robot's cell (4-
connectivity is what Dijkstra's 8 moves without corner cutting reach). It *stands* (takes
a vantage point) only on traversable cells that are also ``lambda`` from every unknown
cell: what is unknown may hide a surface within the buffer. A work item is reachable
when some such cell of a robot's component sees one of its frontier cells along a
straight line of free cells within the sensor's range (found by casting
:data:`GRID_RAYS` rays over the grid from a few of the item's cells,
:mod:`planning.grid_rays`). A view that reaches a frontier cell carries on into the unknown
cell beside it: that cell comes into view, or a surface is found there, which seals it.

A cell a robot has already observed from (within a cell's width) is no vantage: its view
is in the map, and frontier cells that only it sees on the grid were in view there and
stayed unknown (the grid's straight line runs through a shadow the scan resolved).

**Attempts.** :class:`WorkTracker` remembers, per robot, the frontier cells its last
frontier move was meant to show; once the robot has observed from there, cells that are
still frontier have been looked at from where the body can go and are *tried*: they are
no longer offered as work, and count among the work that cannot be done. Each frontier
move tries at least one cell that was not tried before, so frontier moves end.

The end reasons (:func:`end_reason`): ``finished`` when no work is left, reachable or not;
``unreachable`` when work is left but none of it can be reached or all of it was tried
(:meth:`WorkLeft.describe` says how much and where).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy import ndimage

from planning.explored_map import ExploredMap
from planning.grid_rays import first_reach, view_mask

#: Rays cast over the grid from a frontier cell to find where a body could see it from.
GRID_RAYS = 256
#: Frontier cells of one item from which rays are cast (spread along the item).
RAY_SOURCES = 6

_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True, eq=False)
class WorkItem:
    """One cluster of frontier cells.

    Attributes
    ----------
    cells : (k, 2) int
        Its frontier cells ``(row, col)``.
    centre : (2,) float64, metres
        The mean of their centres.
    unknown_cells : int
        Open unknown cells in the components next to it.
    vantages : (j, 2) int
        Traversable, reachable cells that see one of its cells (empty when unreachable):
        its own cells a robot can stand on, or else the first such cell the rays from a
        few of its cells reach.
    robots : tuple of int
        Robots whose component holds those vantages.
    tried : bool
        Every cell of it was looked at already (see the module docstring).
    """

    cells: np.ndarray
    centre: np.ndarray
    unknown_cells: int
    vantages: np.ndarray
    robots: tuple[int, ...]
    tried: bool = False

    @property
    def reachable(self) -> bool:
        return not self.tried and self.vantages.shape[0] > 0


@dataclass(frozen=True, eq=False)
class WorkLeft:
    """Every :class:`WorkItem` of an explored map at one moment.

    Attributes
    ----------
    items : tuple of WorkItem
    resolution_m : float
        The map's cell size, metres (for areas and lengths).
    hidden : (h, 2) float64, metres
        Occluding points of horizons whose hidden side robots were sent to see and did not
        (surface the planner's list of horizons knows to be unseen, :meth:`planning.edge_book.EdgeBook.hidden_left`).
    """

    items: tuple[WorkItem, ...]
    resolution_m: float
    hidden: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def reachable(self) -> tuple[WorkItem, ...]:
        return tuple(i for i in self.items if i.reachable)

    @property
    def unreachable(self) -> tuple[WorkItem, ...]:
        return tuple(i for i in self.items if not i.reachable)

    def frontier_m(self, items: tuple[WorkItem, ...] | None = None) -> float:
        """Length of frontier of ``items`` (default all), metres (cells times the cell size)."""
        items = self.items if items is None else items
        return float(sum(i.cells.shape[0] for i in items) * self.resolution_m)

    def describe(self) -> str:
        """One line: how much frontier is left, how much of it unreachable, and where; and
        the horizons whose hidden side no move showed."""
        parts = []
        if not self.items:
            parts.append("no unknown space next to known free space")
        else:
            out = self.unreachable
            parts.append(f"{len(self.items)} frontier cluster(s), {self.frontier_m():.2f} m of frontier")
            if out:
                where = "; ".join(f"({i.centre[0]:.2f}, {i.centre[1]:.2f}) {self.frontier_m((i,)):.2f} m"
                                  + (" tried" if i.tried else "") for i in out[:6])
                more = f" and {len(out) - 6} more" if len(out) > 6 else ""
                parts.append(f"{len(out)} unreachable: {where}{more}")
        if self.hidden.shape[0]:
            at = "; ".join(f"({x:.2f}, {y:.2f})" for x, y in self.hidden[:6])
            more = f" and {self.hidden.shape[0] - 6} more" if self.hidden.shape[0] > 6 else ""
            parts.append(f"{self.hidden.shape[0]} horizon(s) whose hidden side no move showed: {at}{more}")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready summary: counts, frontier lengths (m) and unreachable centres (m)."""
        out = self.unreachable
        return {
            "clusters": len(self.items),
            "frontier_m": round(self.frontier_m(), 6),
            "reachable_clusters": len(self.items) - len(out),
            "unreachable_clusters": len(out),
            "unreachable_frontier_m": round(self.frontier_m(out), 6),
            "unreachable_at": [[round(float(v), 4) for v in i.centre] for i in out],
            "hidden_horizons": int(self.hidden.shape[0]),
            "hidden_at": [[round(float(v), 4) for v in p] for p in self.hidden],
        }


def open_unknown(emap: ExploredMap, seal_m: float) -> np.ndarray:
    """``(ny, nx)`` bool: unknown cells farther than ``seal_m`` from every reconstructed
    boundary point (see the module docstring)."""
    unknown = emap.unknown_mask
    clear = emap.clearance_grid(exact_to_m=seal_m)
    if seal_m > 0 and np.isfinite(clear).any():
        unknown &= clear > seal_m
    return unknown


def frontier_mask(emap: ExploredMap, seal_m: float, min_unknown_cells: int = 1,
                  tried: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(frontier, open)``: the frontier cells (free, 4-adjacent to an open unknown
    component of at least ``min_unknown_cells`` cells, not ``tried``) and the open unknown
    cells, both ``(ny, nx)`` bool."""
    unk = open_unknown(emap, seal_m)
    if min_unknown_cells > 1 and unk.any():
        labels, n = ndimage.label(unk, structure=_EIGHT)
        sizes = np.bincount(labels.reshape(-1), minlength=n + 1)
        big = sizes >= min_unknown_cells
        big[0] = False
        unk = big[labels]
    front = emap.free_mask & ndimage.binary_dilation(unk, structure=_FOUR)
    if tried is not None:
        front &= ~tried
    return front, unk


def standing_cells(emap: ExploredMap, lam: float) -> np.ndarray:
    """``(ny, nx)`` bool: cells whose centre lies at least ``lam`` from every point of every
    unknown cell (where a body of that buffer may take a vantage point, among the
    traversable ones): centre distances of ``lam`` plus half a cell's diagonal."""
    res = emap.resolution_m
    return ndimage.distance_transform_edt(~emap.unknown_mask) * res >= lam + 0.5 * math.sqrt(2.0) * res


def observed_cells(emap: ExploredMap) -> np.ndarray:
    """``(ny, nx)`` bool: cells whose centre lies within a cell's width of a vantage point
    already observed from (what a robot there sees is in the map already)."""
    out = np.zeros(emap.shape, dtype=bool)
    been = emap.vantage_points()
    if been.shape[0] == 0:
        return out
    res = emap.resolution_m
    base = emap.cell_of(been)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            cells = np.clip(base + (di, dj), 0, np.array(emap.shape) - 1)
            near = np.hypot(*(emap.centre_of(cells) - been).T) < res
            out[cells[near, 0], cells[near, 1]] = True
    return out


def reachable_components(emap: ExploredMap, positions: np.ndarray, lam: float) -> tuple[np.ndarray, list[int]]:
    """``(labels, per robot)``: 4-connected components of the traversable cells, with each
    robot's own cell counted traversable (a robot closer than ``lam`` to a boundary may
    still move away), and the component label of each of ``positions (n, 2)`` (0: none)."""
    trav = emap.traversable_mask(lam)
    cells = emap.cell_of(np.asarray(positions, dtype=float).reshape(-1, 2))
    trav[cells[:, 0], cells[:, 1]] = True
    labels, _ = ndimage.label(trav, structure=_FOUR)
    return labels, [int(labels[r, c]) for r, c in cells]


def grid_view(emap: ExploredMap, clear: np.ndarray, cell: tuple[int, int], range_m: float,
              n_rays: int = GRID_RAYS, out: np.ndarray | None = None) -> np.ndarray:
    """``(ny, nx)`` bool: the cells seen from the centre of ``cell`` along straight lines of
    ``clear`` cells (``(ny, nx)`` bool: the cells a ray passes) within ``range_m``, the cell
    itself included (:func:`planning.grid_rays.view_mask`; marked into ``out`` when
    given)."""
    origin = emap.centre_of(np.asarray(cell)[None, :])[0]
    return view_mask(clear, origin, emap.bounds, emap.resolution_m, range_m, n_rays, out)


def any_reachable(emap: ExploredMap, positions: np.ndarray, *, lam: float, seal_m: float,
                  min_unknown_cells: int = 4, tried: np.ndarray | None = None) -> bool:
    """Whether some untried frontier cell lies in a robot's traversable component: a quick
    sign of reachable work that casts no rays (it does not look for a cell to stand on:
    True may be wrong near the end of a run, False says nothing; :func:`find_work`
    decides)."""
    front, _ = frontier_mask(emap, seal_m, min_unknown_cells, tried)
    if not front.any():
        return False
    comp, robot_comp = reachable_components(emap, positions, lam)
    wanted = [c for c in robot_comp if c > 0]
    return bool(wanted) and bool(np.isin(comp[front], wanted).any())


def spread(cells: np.ndarray, k: int) -> np.ndarray:
    """Up to ``k`` of ``cells (n, 2)`` spread along them (first, last, evenly between)."""
    if cells.shape[0] <= k:
        return cells
    idx = np.unique(np.linspace(0, cells.shape[0] - 1, k).round().astype(int))
    return cells[idx]


def find_work(emap: ExploredMap, positions: np.ndarray, *, lam: float, seal_m: float,
              range_m: float, min_unknown_cells: int = 4,
              tried: np.ndarray | None = None, with_vantages: bool = True) -> WorkLeft:
    """The :class:`WorkLeft` of ``emap`` for robots at ``positions (n, 2)`` metres.

    Parameters
    ----------
    lam : float
        The body's buffer, metres: vantage cells keep it to every seen boundary.
    seal_m : float
        Unknown cells this close to seen boundary are sealed, metres.
    range_m : float
        How far the sensor sees, metres (``inf``: the arena's diagonal).
    min_unknown_cells : int
        Smaller open unknown components are not work.
    tried : (ny, nx) bool or None
        Frontier cells already looked at (:class:`WorkTracker`).
    with_vantages : bool
        Cast rays for items no robot can stand on (False: only say whether one can; such
        items then read unreachable without the search).
    """
    front_all, unk = frontier_mask(emap, seal_m, min_unknown_cells)
    front = front_all & ~tried if tried is not None else front_all
    if not front_all.any():
        return WorkLeft((), emap.resolution_m)
    labels, n = ndimage.label(front_all, structure=_EIGHT)
    comp, robot_comp = reachable_components(emap, positions, lam)
    stand = standing_cells(emap, lam) & ~observed_cells(emap)
    unk_labels, _ = ndimage.label(unk, structure=_EIGHT)
    unk_sizes = np.bincount(unk_labels.reshape(-1))
    free = emap.free_mask
    items = []
    slices = ndimage.find_objects(labels)
    for k in range(1, n + 1):
        sl = slices[k - 1]
        sub = labels[sl] == k
        cells = np.argwhere(sub) + np.array([sl[0].start, sl[1].start])
        live = front[cells[:, 0], cells[:, 1]]
        centre = emap.centre_of(cells).mean(axis=0)
        touch = _touching_unknown(unk_labels, cells)
        n_unk = int(unk_sizes[touch].sum()) if touch.size else 0
        if not live.any():
            items.append(WorkItem(cells, centre, n_unk, np.zeros((0, 2), int), (), tried=True))
            continue
        todo = cells[live]
        vantages, robots = _vantages(emap, comp, robot_comp, free, stand, todo, range_m, with_vantages)
        items.append(WorkItem(cells, centre, n_unk, vantages, robots))
    return WorkLeft(tuple(items), emap.resolution_m)


def _touching_unknown(unk_labels: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Labels of the open unknown components 4-adjacent to ``cells (k, 2)``."""
    ny, nx = unk_labels.shape
    found = []
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        r = np.clip(cells[:, 0] + di, 0, ny - 1)
        c = np.clip(cells[:, 1] + dj, 0, nx - 1)
        found.append(unk_labels[r, c])
    lab = np.unique(np.concatenate(found))
    return lab[lab > 0]


def _vantages(emap: ExploredMap, comp: np.ndarray, robot_comp: list[int], free: np.ndarray,
              stand: np.ndarray, cells: np.ndarray, range_m: float,
              cast: bool) -> tuple[np.ndarray, tuple[int, ...]]:
    """Reachable cells a robot may stand on that see one of ``cells`` (the first such
    cell a ray from one of a few of them reaches), and the robots reaching them."""
    wanted = [c for c in robot_comp if c > 0]
    if cast and wanted:
        target = np.isin(comp, wanted) & stand
        hits = []
        for r, c in spread(cells, RAY_SOURCES):
            origin = emap.centre_of(np.array([[r, c]]))[0]
            hit = first_reach(free, target, origin, emap.bounds, emap.resolution_m, range_m, GRID_RAYS)
            if hit is not None:
                hits.append(hit)
        found = np.array(hits, dtype=np.int64).reshape(-1, 2)
    else:
        found = np.zeros((0, 2), dtype=np.int64)
    if found.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64), ()
    labs = set(int(v) for v in comp[found[:, 0], found[:, 1]])
    robots = tuple(r for r, c in enumerate(robot_comp) if c in labs)
    return found, robots


#: :attr:`planning.fleet_base.FleetPlanner.done_reason` when work is left that no robot's
#: body can get to see.
UNREACHABLE = "unreachable"
#: ... and when nothing is left.
FINISHED = "finished"


def end_reason(work: WorkLeft) -> str:
    """``finished`` when ``work`` holds no item and no hidden horizon, else
    ``unreachable`` (call it once no robot has reachable work)."""
    return FINISHED if not work.items and not work.hidden.shape[0] else UNREACHABLE


class WorkTracker:
    """Frontier cells each robot's last frontier move was meant to show, and those tried.

    Parameters
    ----------
    shape : (ny, nx)
        The explored map's grid.
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.tried = np.zeros(shape, dtype=bool)
        self._aimed: dict[int, np.ndarray] = {}

    def aimed(self, robot: int, cells: np.ndarray) -> None:
        """``robot`` was sent where it should see ``cells (k, 2)``."""
        self._aimed[int(robot)] = np.asarray(cells, dtype=np.int64).reshape(-1, 2)

    def observed(self, robot: int) -> None:
        """``robot`` observed from where it was sent: its aimed cells are tried."""
        cells = self._aimed.pop(int(robot), None)
        if cells is not None and cells.size:
            self.tried[cells[:, 0], cells[:, 1]] = True

    def aimed_cells(self) -> dict[int, np.ndarray]:
        """The cells each robot is on its way to see, by robot."""
        return dict(self._aimed)

    def forget(self, robot: int) -> None:
        """``robot`` is gone before it observed: nothing was tried."""
        self._aimed.pop(int(robot), None)
