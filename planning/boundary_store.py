"""The reconstructed obstacle boundary of an explored map, kept at a bounded size.

Every scan adds its hit points (the originators of the binned ``rho``, eq. 2). A fleet
that looks at the same surface a hundred times adds the same points a hundred times, so a
set that kept them all would grow with the length of the run, and with it every query on
it (clearance, the search for hidden surface behind a horizon). The store therefore keeps

* the *raw* points of every observation (what :meth:`BoundaryStore.raw` returns, what a
  teammate's body mask is applied to), and
* one *representative* per fine cell of side ``dedup_m`` (default a fifth of the map's
  cell, 1 cm on the fleet's 5 cm grid): the first kept point that fell into an empty fine
  cell. The representatives are what geometric queries see (:meth:`points`, :meth:`near`,
  clearances). Their number is bounded by the length of the boundary over ``dedup_m``
  (times the width of the noise band over ``dedup_m`` for a noisy sensor), whatever the
  number of scans.

A point is *kept* until :meth:`drop` takes it out (a teammate's body return); a fine cell
counts its kept points and its representative goes when the count reaches zero (a later
point in an emptied cell becomes its new representative). Coarse cells (the map's own
grid) count their kept in-bounds points: a cell is occupied while its count is positive.

The cost of a query is bounded by the representatives, not by the scans: the cost of a
run's step stays flat in the run's length. What is given up: a representative stands for
its fine cell, so distances are exact to within ``dedup_m * sqrt(2)`` of the raw points
(1.4 cm at the default).

Point clearances (:meth:`clearance`) are answered from square buckets of side
``bucket_m`` (two map cells by default) that list the representatives lying in them, a
list each representative joins when it is made: nothing is rebuilt as scans arrive, and a
removed representative is skipped. A query searches the rings of buckets about its point
until no unsearched bucket can hold a nearer representative
(:func:`planning.boundary_kernels.nearest_kernel`); the distance is the one a k-d tree
over the live representatives gives, bit for bit. Two k-d trees did this before (one
rebuilt rarely, one over the representatives added since, rebuilt at every scan): with
those builds and the trees' fixed cost per query, clearances were a tenth of a step of
either planner on Fig. 5. The boundary near a point (:meth:`near`, the side tests of a
horizon) comes from the same buckets; a k-d tree over all of them was rebuilt after every
scan for it.

Clearance of the map's cell centres (:meth:`clearance_grid`) is updated incrementally:
each new representative lowers the distances of the cells within ``grid_cap_m`` of it,
over the square window of cells that holds that disc (:func:`lower_clearance_kernel`);
the grid is recomputed from scratch only after a representative was removed. Distances
beyond ``grid_cap_m`` are stored as ``grid_cap_m`` (the buffers asked of it are far
smaller).
"""

from __future__ import annotations

import math

import numpy as np

from planning.boundary_kernels import ball_kernel, link_points, lower_clearance_kernel, nearest_kernel

#: Clearance of cell centres is exact up to this distance, metres (see the module
#: docstring): above the buffers and sealing distances the planners ask of it with the
#: library's bodies and sensors (0.1-0.25 m); a larger ask goes to the point clearances.
#: The cost of each new representative grows with its square.
GRID_CLEARANCE_CAP_M = 0.5
#: Side of the clearance buckets, in map cells (see the module docstring).
BUCKET_CELLS = 2


class BoundaryStore:
    """Raw and deduplicated boundary points over a rectangle; see the module docstring.

    Parameters
    ----------
    bounds : (xmin, ymin, xmax, ymax), metres
    resolution_m : float
        The map's cell size, metres (coarse occupancy counts are kept per cell).
    dedup_m : float or None
        Side of the fine cells that hold one representative each, metres (default
        ``resolution_m / 5``).
    grid_cap_m : float
        Cell-centre clearances beyond this are stored as this, metres.
    bucket_m : float or None
        Side of the buckets of point clearances, metres (default
        ``BUCKET_CELLS * resolution_m``).
    """

    def __init__(self, bounds: tuple[float, float, float, float], resolution_m: float,
                 dedup_m: float | None = None, grid_cap_m: float = GRID_CLEARANCE_CAP_M,
                 bucket_m: float | None = None) -> None:
        self.bounds = bounds
        self.resolution_m = float(resolution_m)
        self.dedup_m = float(dedup_m) if dedup_m is not None else self.resolution_m / 5.0
        if not (self.dedup_m > 0 and math.isfinite(self.dedup_m)):
            raise ValueError(f"BoundaryStore dedup_m must be > 0, got {dedup_m!r}")
        if not (grid_cap_m > 0):
            raise ValueError(f"BoundaryStore grid_cap_m must be > 0, got {grid_cap_m!r}")
        self.grid_cap_m = float(grid_cap_m)
        xmin, ymin, xmax, ymax = bounds
        self.nx = max(1, int(math.ceil((xmax - xmin) / resolution_m - 1e-9)))
        self.ny = max(1, int(math.ceil((ymax - ymin) / resolution_m - 1e-9)))
        self.fnx = max(1, int(math.ceil((xmax - xmin) / self.dedup_m - 1e-9)))
        self.fny = max(1, int(math.ceil((ymax - ymin) / self.dedup_m - 1e-9)))
        self.hit_count = np.zeros((self.ny, self.nx), dtype=np.int32)
        self._fine_count = np.zeros(self.fny * self.fnx, dtype=np.int32)
        self._fine_rep = np.full(self.fny * self.fnx, -1, dtype=np.int64)  # row in _reps
        self._reps = np.zeros((0, 2))  # representatives, rows may be dead
        self._rep_owner = np.zeros(0, dtype=np.int64)  # observation that put it there
        self._rep_alive = np.zeros(0, dtype=bool)
        self._raw: list[np.ndarray] = []
        self._keep: list[np.ndarray] = []
        self._fine: list[np.ndarray] = []  # fine cell of every raw point
        self._coarse: list[np.ndarray] = []  # coarse flat cell, -1 when out of bounds
        self.bucket_m = float(bucket_m) if bucket_m is not None else BUCKET_CELLS * self.resolution_m
        if not (self.bucket_m > 0 and math.isfinite(self.bucket_m)):
            raise ValueError(f"BoundaryStore bucket_m must be > 0, got {bucket_m!r}")
        # one bucket of margin all round: a wall's returns fall a little past the bounds
        self._bucket_origin = (xmin - self.bucket_m, ymin - self.bucket_m)
        self.bnx = max(1, int(math.ceil((xmax - xmin) / self.bucket_m - 1e-9))) + 2
        self.bny = max(1, int(math.ceil((ymax - ymin) / self.bucket_m - 1e-9))) + 2
        self._bucket_head = np.full(self.bnx * self.bny, -1, dtype=np.int64)
        self._bucket_next = np.zeros(0, dtype=np.int64)  # per row of _reps
        self._off_buckets = np.zeros(0, dtype=np.int64)  # rows lying off the buckets
        self._live: np.ndarray | None = None  # rows of _reps alive
        self._grid: np.ndarray | None = None  # (ny, nx) clearance of cell centres
        self._grid_rows = 0  # representatives already folded into _grid
        self._grid_stale = False  # a representative died: recompute from scratch

    # ------------------------------------------------------------------ indexing
    def _fine_index(self, pts: np.ndarray) -> np.ndarray:
        xmin, ymin = self.bounds[0], self.bounds[1]
        col = np.clip(np.floor((pts[:, 0] - xmin) / self.dedup_m).astype(np.int64), 0, self.fnx - 1)
        row = np.clip(np.floor((pts[:, 1] - ymin) / self.dedup_m).astype(np.int64), 0, self.fny - 1)
        return row * self.fnx + col

    def _coarse_index(self, pts: np.ndarray) -> np.ndarray:
        xmin, ymin, xmax, ymax = self.bounds
        inside = (pts[:, 0] >= xmin) & (pts[:, 0] <= xmax) & (pts[:, 1] >= ymin) & (pts[:, 1] <= ymax)
        col = np.clip(np.floor((pts[:, 0] - xmin) / self.resolution_m).astype(np.int64), 0, self.nx - 1)
        row = np.clip(np.floor((pts[:, 1] - ymin) / self.resolution_m).astype(np.int64), 0, self.ny - 1)
        return np.where(inside, row * self.nx + col, -1)

    # ------------------------------------------------------------------ updates
    def add(self, points: np.ndarray) -> int:
        """Add one observation's finite hit points ``(k, 2)`` metres; its index."""
        pts = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 2))
        index = len(self._raw)
        fine = self._fine_index(pts)
        coarse = self._coarse_index(pts)
        self._raw.append(pts)
        self._keep.append(np.ones(pts.shape[0], dtype=bool))
        self._fine.append(fine)
        self._coarse.append(coarse)
        self._count(index, np.ones(pts.shape[0], dtype=bool), +1)
        return index

    def drop(self, index: int, drop: np.ndarray) -> None:
        """Stop keeping the raw points of observation ``index`` flagged in ``drop (k,)``
        (cumulative: points dropped before stay dropped)."""
        raw = self.raw(index)
        flags = np.asarray(drop, dtype=bool).reshape(-1)
        if flags.shape[0] != raw.shape[0]:
            raise ValueError(f"drop_boundary: drop has {flags.shape[0]} flags, "
                             f"visibility {index} has {raw.shape[0]} hit points")
        newly = flags & self._keep[index]
        if not newly.any():
            return
        self._keep[index] &= ~flags
        self._count(index, newly, -1)

    def _count(self, index: int, which: np.ndarray, sign: int) -> None:
        fine = self._fine[index][which]
        coarse = self._coarse[index][which]
        coarse = coarse[coarse >= 0]
        np.add.at(self.hit_count.reshape(-1), coarse, sign)
        before = self._fine_count[fine] > 0
        np.add.at(self._fine_count, fine, sign)
        if sign > 0:
            # the first point of each fine cell that was empty becomes its representative
            uniq, first = np.unique(fine, return_index=True)
            empty = ~(before[first])
            new_cells = uniq[empty]
            if new_cells.size:
                pts = self._raw[index][which][first[empty]]
                start = self._reps.shape[0]
                self._reps = np.vstack((self._reps, pts))
                self._rep_owner = np.concatenate((self._rep_owner, np.full(new_cells.size, index)))
                self._rep_alive = np.concatenate((self._rep_alive, np.ones(new_cells.size, bool)))
                self._fine_rep[new_cells] = np.arange(start, start + new_cells.size)
                self._bucket(pts, start)
                self._changed()
        else:
            gone = np.unique(fine[self._fine_count[fine] == 0])
            if gone.size:
                self._rep_alive[self._fine_rep[gone]] = False
                self._fine_rep[gone] = -1
                self._grid_stale = True
                self._changed()

    def _bucket(self, pts: np.ndarray, start: int) -> None:
        """Link the new representatives ``pts (k, 2)``, rows from ``start``, into the
        clearance buckets (or the list of those off them)."""
        xmin, ymin = self._bucket_origin
        fx = (pts[:, 0] - xmin) / self.bucket_m
        fy = (pts[:, 1] - ymin) / self.bucket_m
        on = (fx >= 0) & (fx <= self.bnx) & (fy >= 0) & (fy <= self.bny)  # closed squares
        ix = np.minimum(np.floor(fx[on]).astype(np.int64), self.bnx - 1)
        iy = np.minimum(np.floor(fy[on]).astype(np.int64), self.bny - 1)
        rows = start + np.arange(pts.shape[0])
        self._bucket_next = np.concatenate((self._bucket_next, np.full(pts.shape[0], -1, np.int64)))
        link_points(self._bucket_head, self._bucket_next, iy * self.bnx + ix, rows[on])
        if not on.all():
            self._off_buckets = np.concatenate((self._off_buckets, rows[~on]))

    def _changed(self) -> None:
        self._live = None

    # ------------------------------------------------------------------ read out
    def __len__(self) -> int:
        return len(self._raw)

    def raw(self, index: int) -> np.ndarray:
        """``(k, 2)`` every finite hit point of observation ``index``, metres."""
        if not (-len(self._raw) <= index < len(self._raw)):
            raise ValueError(f"ExploredMap: no visibility with index {index} ({len(self._raw)} added)")
        return self._raw[index]

    def kept(self, index: int) -> np.ndarray:
        """``(k, 2)`` the hit points of observation ``index`` still kept, metres."""
        return self.raw(index)[self._keep[index]]

    def _live_rows(self) -> np.ndarray:
        if self._live is None:
            self._live = np.flatnonzero(self._rep_alive)
        return self._live

    def points(self) -> np.ndarray:
        """``(n, 2)`` the live representatives, metres (in the order they were added)."""
        return self._reps[self._live_rows()]

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` distance from each of ``points (k, 2)`` to the nearest representative,
        metres; ``inf`` while there is none (the module docstring)."""
        pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
        if not np.isfinite(pts).all():
            raise ValueError("BoundaryStore.clearance: points must be finite")
        out = np.empty(pts.shape[0])
        nearest_kernel(pts, self._reps, self._rep_alive, self._bucket_head, self._bucket_next,
                       self._off_buckets, *self._bucket_origin, self.bucket_m, self.bnx,
                       self.bny, out)
        return out

    def near(self, point: np.ndarray, radius_m: float, exclude: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``((j, 2), (j,))``: the representatives within ``radius_m`` of ``point`` and the
        observation that put each there, in no particular order; ``exclude`` leaves out
        that observation's."""
        p = np.asarray(point, dtype=float).reshape(2)
        if not (np.isfinite(p).all() and math.isfinite(radius_m)):
            raise ValueError(f"BoundaryStore.near: point {p} and radius {radius_m} must be finite")
        rows = ball_kernel(float(p[0]), float(p[1]), float(radius_m), self._reps, self._rep_alive,
                           self._bucket_head, self._bucket_next, self._off_buckets,
                           *self._bucket_origin, self.bucket_m, self.bnx, self.bny)
        owners = self._rep_owner[rows]
        if exclude is not None and rows.size:
            keep = owners != exclude
            rows, owners = rows[keep], owners[keep]
        return self._reps[rows].reshape(-1, 2), owners

    def clearance_grid(self, centres: np.ndarray) -> np.ndarray:
        """``(ny, nx)`` distance of each cell centre (``centres (ny*nx, 2)``) to the nearest
        representative, at most ``grid_cap_m`` (``inf`` before any); see the module
        docstring for the incremental update."""
        cap = self.grid_cap_m
        if self._grid is None or self._grid_stale:
            if not self._rep_alive.any():
                self._grid = None  # made afresh once there is a representative
                return np.full((self.ny, self.nx), np.inf)
            # cells beyond the cap of every representative read the cap
            self._grid = np.full((self.ny, self.nx), cap)
            self._grid_stale = False
            rows = self._live_rows()
        else:
            rows = np.arange(self._grid_rows, self._reps.shape[0])
            rows = rows[self._rep_alive[rows]]
        self._grid_rows = self._reps.shape[0]
        if rows.size == 0:
            return self._grid
        lower_clearance_kernel(self._grid, np.ascontiguousarray(centres.reshape(self.ny, self.nx, 2)),
                               np.ascontiguousarray(self._reps[rows]), float(self.bounds[0]),
                               float(self.bounds[1]), self.resolution_m, cap)
        return self._grid
