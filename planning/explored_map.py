"""The explored map: the union of visibility over every vantage point, on a grid.

Each observation adds the visibility indicator of eq. (3),
``Xi_j(y) = rho_j(theta(y)) - |y - x_j|`` (metres), and the map keeps
``phi = max_j Xi_j`` on the cell centres (eq. 7: joint visibility is the max). The hit
points of every scan (the originators of the binned rho, eq. 2) are kept as the
reconstructed obstacle boundary.

Cells are classified as

================  =====================================================================
mask              meaning
================  =====================================================================
``occupied_mask`` the cell holds at least one reconstructed boundary point
``free_mask``     ``phi >= 0`` (seen from some vantage point) and not occupied
``unknown_mask``  neither: never seen (shadows, obstacle interiors, beyond range)
================  =====================================================================

``is_seen`` and ``xi`` answer exactly, from the stored visibility functions, not from the
grid; the grid serves path search, frontiers, recording and post-processing.

Hit points that are no boundary of the environment (a teammate's chassis, see
:mod:`planning.teammates`) can be taken out of the reconstructed boundary afterwards with
:meth:`ExploredMap.drop_boundary`; the visibility functions keep them (what lay behind was
not seen).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from planning.boundary_store import BoundaryStore
from planning.visibility_stack import VisibilityStack

if TYPE_CHECKING:
    from perception import Visibility

Bounds = tuple[float, float, float, float]


def check_bounds(bounds: Bounds, where: str = "bounds") -> Bounds:
    """Validate ``(xmin, ymin, xmax, ymax)`` in metres and return it as floats."""
    try:
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{where} must be (xmin, ymin, xmax, ymax), got {bounds!r}") from err
    if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax)):
        raise ValueError(f"{where} must be finite, got {bounds!r}")
    if not (xmax > xmin and ymax > ymin):
        raise ValueError(f"{where} must have xmax > xmin and ymax > ymin, got {bounds!r}")
    return xmin, ymin, xmax, ymax


class ExploredMap:
    """Accumulated visibility of a fleet on a Cartesian grid.

    Parameters
    ----------
    bounds : (xmin, ymin, xmax, ymax), metres
        The rectangle the grid covers (the arena).
    resolution_m : float
        Cell size, metres. Cell ``(i, j)`` (row ``i`` along y, column ``j`` along x) has its
        centre at ``(xmin + (j + 1/2) res, ymin + (i + 1/2) res)``.

    Attributes
    ----------
    diagonal : float
        Length of the diagonal of ``bounds``, metres (the longest range inside the arena).
    """

    def __init__(self, bounds: Bounds, resolution_m: float) -> None:
        self.bounds = check_bounds(bounds, "ExploredMap bounds")
        if not (resolution_m > 0) or not math.isfinite(resolution_m):
            raise ValueError(f"ExploredMap resolution_m must be > 0, got {resolution_m!r}")
        xmin, ymin, xmax, ymax = self.bounds
        self.resolution_m = float(resolution_m)
        self.nx = max(1, int(math.ceil((xmax - xmin) / resolution_m - 1e-9)))
        self.ny = max(1, int(math.ceil((ymax - ymin) / resolution_m - 1e-9)))
        self.diagonal = math.hypot(xmax - xmin, ymax - ymin)  # metres
        self._unseen = -self.diagonal
        self._phi = np.full((self.ny, self.nx), self._unseen)
        self._centres = self.cell_centres().reshape(-1, 2)
        self._visibilities: list[Visibility] = []
        self._store = BoundaryStore(self.bounds, self.resolution_m)
        self._stacks: dict[int, VisibilityStack] = {}  # by bin count
        self._rows: list[tuple[int, int]] = []  # (bin count, row) of each visibility
        self._origins: np.ndarray | None = None
        self._open_edge_cache: tuple[int, np.ndarray] | None = None
        self.version = 0

    # ------------------------------------------------------------------ grid helpers
    @property
    def shape(self) -> tuple[int, int]:
        """``(ny, nx)``."""
        return (self.ny, self.nx)

    def x_centres(self) -> np.ndarray:
        """``(nx,)`` x of the cell centres, metres."""
        return self.bounds[0] + (np.arange(self.nx) + 0.5) * self.resolution_m

    def y_centres(self) -> np.ndarray:
        """``(ny,)`` y of the cell centres, metres."""
        return self.bounds[1] + (np.arange(self.ny) + 0.5) * self.resolution_m

    def cell_centres(self) -> np.ndarray:
        """``(ny, nx, 2)`` cell centres ``(x, y)``, metres."""
        xx, yy = np.meshgrid(self.x_centres(), self.y_centres())
        return np.stack((xx, yy), axis=-1)

    def cell_of(self, points: np.ndarray) -> np.ndarray:
        """``(k, 2)`` int ``(row, col)`` of the cells holding ``points`` (clipped to the grid)."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        col = np.floor((pts[:, 0] - self.bounds[0]) / self.resolution_m).astype(int)
        row = np.floor((pts[:, 1] - self.bounds[1]) / self.resolution_m).astype(int)
        return np.column_stack((np.clip(row, 0, self.ny - 1), np.clip(col, 0, self.nx - 1)))

    def centre_of(self, cells: np.ndarray) -> np.ndarray:
        """``(k, 2)`` world ``(x, y)`` of the centres of ``(row, col)`` cells."""
        rc = np.atleast_2d(np.asarray(cells))
        return np.column_stack(
            (
                self.bounds[0] + (rc[:, 1] + 0.5) * self.resolution_m,
                self.bounds[1] + (rc[:, 0] + 0.5) * self.resolution_m,
            )
        )

    def in_bounds(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` bool: the points lie inside ``bounds``."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        xmin, ymin, xmax, ymax = self.bounds
        return (pts[:, 0] >= xmin) & (pts[:, 0] <= xmax) & (pts[:, 1] >= ymin) & (pts[:, 1] <= ymax)

    # ------------------------------------------------------------------ accumulate
    def add(self, vis: Visibility) -> int:
        """Union one visibility function into the map (``phi = max(phi, Xi)``); returns its
        index (its position in :attr:`visibilities`)."""
        xi = np.asarray(vis.xi(self._centres), dtype=float).reshape(self.ny, self.nx)
        np.maximum(self._phi, np.where(np.isfinite(xi), xi, self._unseen), out=self._phi)
        pts = np.asarray(vis.originators, dtype=float).reshape(-1, 2)
        self._store.add(pts[np.all(np.isfinite(pts), axis=1)])
        rho = np.asarray(vis.rho_tv, dtype=float)
        stack = self._stacks.setdefault(rho.shape[0], VisibilityStack())
        self._rows.append((rho.shape[0], stack.n))
        stack.add(np.asarray(vis.origin, dtype=float), rho)
        self._visibilities.append(vis)
        self.version += 1
        return len(self._visibilities) - 1

    @property
    def dedup_m(self) -> float:
        """Side of the fine cells of :meth:`boundary_points` (one point each), metres."""
        return self._store.dedup_m

    def drop_boundary(self, index: int, drop: np.ndarray) -> None:
        """Leave out of the reconstructed boundary the hit points of visibility ``index``
        flagged in ``drop`` (``(k,)`` bool over :meth:`raw_boundary_of`; cumulative: points
        dropped before stay dropped). The visibility function itself is unchanged."""
        self._store.drop(index, drop)
        self.version += 1

    def raw_boundary_of(self, index: int) -> np.ndarray:
        """``(k, 2)`` every finite hit point of visibility ``index``, metres."""
        return self._store.raw(index)

    def boundary_of(self, index: int) -> np.ndarray:
        """``(k, 2)`` the hit points of visibility ``index`` kept as boundary, metres."""
        return self._store.kept(index)

    # ------------------------------------------------------------------ read out
    @property
    def phi(self) -> np.ndarray:
        """``(ny, nx)`` float64, metres: ``max_j Xi_j`` at the cell centres (read-only).

        Cells no vantage point has seen hold minus the diagonal of ``bounds``.
        """
        view = self._phi.view()
        view.setflags(write=False)
        return view

    @property
    def occupied_mask(self) -> np.ndarray:
        """``(ny, nx)`` bool: cells holding a reconstructed boundary point."""
        return self._store.hit_count > 0

    @property
    def free_mask(self) -> np.ndarray:
        """``(ny, nx)`` bool: seen (``phi >= 0``) and not occupied."""
        return (self._phi >= 0.0) & (self._store.hit_count == 0)

    @property
    def unknown_mask(self) -> np.ndarray:
        """``(ny, nx)`` bool: neither free nor occupied."""
        return (self._phi < 0.0) & (self._store.hit_count == 0)

    @property
    def visibilities(self) -> tuple[Visibility, ...]:
        """Every visibility function added, in order."""
        return tuple(self._visibilities)

    def vantage_points(self) -> np.ndarray:
        """``(m, 2)`` the origins of every added visibility, metres (read-only)."""
        if self._origins is None or self._origins.shape[0] != len(self._visibilities):
            self._origins = np.array([np.asarray(v.origin, dtype=float) for v in self._visibilities]).reshape(-1, 2)
            self._origins.setflags(write=False)
        return self._origins

    def boundary_points(self) -> np.ndarray:
        """``(k, 2)`` the reconstructed boundary (scan hits, one per fine cell:
        :mod:`planning.boundary_store`), metres."""
        return self._store.points()

    def explored_fraction(self) -> float:
        """Fraction of cells that are free or occupied, in ``[0, 1]``."""
        return float(np.mean((self._phi >= 0.0) | (self._store.hit_count > 0)))

    def xi(self, points: np.ndarray, *, exclude: int | None = None) -> np.ndarray:
        """``(k,)`` joint visibility ``max_j Xi_j(points)``, metres, exact.

        ``exclude`` leaves out the visibility with that index (its position in
        :attr:`visibilities`); ``-inf`` when nothing is left.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.full(pts.shape[0], -np.inf)
        for index, vis in enumerate(self._visibilities):
            if index == exclude:
                continue
            np.maximum(out, np.asarray(vis.xi(pts), dtype=float), out=out)
        return out

    def xi_binned(self, points: np.ndarray, *, exclude: int | None = None) -> np.ndarray:
        """``(k,)`` joint visibility at ``points (k, 2)`` with each observation's binned
        ``rho`` (eq. 3 with eq. 2's piecewise-constant range, :mod:`planning.visibility_stack`),
        metres: one compiled pass over every observation, for tests that tolerate a bin's
        arc. ``exclude`` as in :meth:`xi`."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.full(pts.shape[0], -np.inf)
        skip = self._rows[exclude] if exclude is not None and -len(self._rows) <= exclude < len(self._rows) else None
        for m, stack in self._stacks.items():
            row = skip[1] if skip is not None and skip[0] == m else None
            np.maximum(out, stack.xi(pts, row), out=out)
        return out

    def is_seen(self, points: np.ndarray, *, tol_m: float = 0.0, exclude: int | None = None) -> np.ndarray:
        """``(k,)`` bool: ``Xi_j(p) >= -tol_m`` for some vantage point ``j``.

        Exact; asks the most recent visibility functions first and stops as soon as every
        point is seen.
        """
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        seen = np.zeros(pts.shape[0], dtype=bool)
        pending = np.arange(pts.shape[0])
        for index in range(len(self._visibilities) - 1, -1, -1):
            if index == exclude:
                continue
            xi = np.asarray(self._visibilities[index].xi(pts[pending]), dtype=float)
            hit = xi >= -tol_m
            seen[pending[hit]] = True
            pending = pending[~hit]
            if pending.size == 0:
                break
        return seen

    def horizon_seen(self, vis: Visibility, horizon: object, *, radius_m: float | None = None,
                     tol_m: float = 0.02, tol_sigmas: float | None = None) -> bool:
        """Whether what ``horizon`` (found in ``vis``) hides has been seen from elsewhere.

        The test of :mod:`planning.edge_book`: reconstructed boundary points from other
        vantage points lie hidden behind the occluding point and next to the far point
        (within ``radius_m``, default two cells), with no shadow deeper than a bin between
        the occluding point, and the far point, and the nearest of the points around each
        (:func:`planning.horizon_sides.gap_depth`), or the horizon is an arena wall seen edge-on.
        ``tol_m`` and ``tol_sigmas`` (default :data:`planning.horizon_sides.SHADOW_TOL_SIGMAS`)
        set how deep in the shadow such a point must lie (:meth:`planning.edge_book.EdgeBook.shadow_tol`).
        """
        from planning.edge_book import EdgeBook
        from planning.horizon_sides import SHADOW_TOL_SIGMAS

        radius = 2.0 * self.resolution_m if radius_m is None else float(radius_m)
        own = next((i for i, v in enumerate(self._visibilities) if v is vis), None)
        near = np.asarray(horizon.near, dtype=float)  # type: ignore[attr-defined]
        far = horizon.far  # type: ignore[attr-defined]
        near_pts, seers = self.boundary_near_seen_from(near, radius, exclude=own)
        far_pts = self.boundary_near(np.asarray(far, dtype=float), radius, exclude=own) if far is not None else near_pts[:0]
        book = EdgeBook(self, radius, radius, tol_m,
                        shadow_tol_sigmas=SHADOW_TOL_SIGMAS if tol_sigmas is None else float(tol_sigmas))
        near_ok, far_ok = book._sides_seen(vis, horizon, near_pts, far_pts, seers)  # type: ignore[arg-type]
        return bool(near_ok and far_ok)

    def open_unknown_near(self, point: np.ndarray, radius_m: float) -> bool:
        """Whether some unknown cell within ``radius_m`` of ``point (2,)`` (metres) shares
        an edge with a free cell: the only place where surface no scan has shown can
        still lie. Unknown cells walled off from free space by occupied ones (an
        obstacle's inside behind its seen boundary) do not count. A cell counts when its
        centre lies within ``radius_m``."""
        res = self.resolution_m
        x, y = float(point[0]), float(point[1])
        col = min(max(math.floor((x - self.bounds[0]) / res), 0), self.nx - 1)  # :meth:`cell_of`
        row = min(max(math.floor((y - self.bounds[1]) / res), 0), self.ny - 1)
        k = int(np.ceil(radius_m / res)) + 1
        r0, r1 = max(row - k, 0), min(row + k + 1, self.ny)
        c0, c1 = max(col - k, 0), min(col + k + 1, self.nx)
        edge = self._open_edge()[r0:r1, c0:c1]
        if not edge.any():
            return False
        ys = self.bounds[1] + (np.arange(r0, r1) + 0.5) * res
        xs = self.bounds[0] + (np.arange(c0, c1) + 0.5) * res
        near = np.hypot(xs[None, :] - x, ys[:, None] - y) <= radius_m
        return bool(np.any(edge & near))

    def _open_edge(self) -> np.ndarray:
        """``(ny, nx)`` bool: unknown cells 4-adjacent to a free cell, for this
        :attr:`version` of the map (computed once per version: the random walk's horizon
        book asks :meth:`open_unknown_near` dozens of times a step)."""
        if self._open_edge_cache is not None and self._open_edge_cache[0] == self.version:
            return self._open_edge_cache[1]
        unknown, free = self.unknown_mask, self.free_mask
        touch = np.zeros_like(unknown)
        touch[1:, :] |= free[:-1, :]
        touch[:-1, :] |= free[1:, :]
        touch[:, 1:] |= free[:, :-1]
        touch[:, :-1] |= free[:, 1:]
        edge = unknown & touch
        self._open_edge_cache = (self.version, edge)
        return edge

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` distance from each point to the nearest reconstructed boundary point, m.

        ``inf`` while no boundary has been seen.
        """
        return self._store.clearance(points)

    def boundary_near(self, point: np.ndarray, radius_m: float, *, exclude: int | None = None) -> np.ndarray:
        """``(k, 2)`` reconstructed boundary points within ``radius_m`` of ``point``.

        ``exclude`` leaves out the points the visibility with that index put there.
        """
        return self._store.near(point, radius_m, exclude)[0]

    def boundary_near_seen_from(self, point: np.ndarray, radius_m: float, *,
                                exclude: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``((k, 2), (k, 2))``: :meth:`boundary_near` and, for each point, the vantage
        point of the observation that put it there, metres."""
        pts, owners = self._store.near(point, radius_m, exclude)
        origins = self.vantage_points()
        seers = origins[owners] if owners.size else np.zeros((0, 2))
        return pts, seers

    def clearance_grid(self, exact_to_m: float = 0.0) -> np.ndarray:
        """``(ny, nx)`` distance of each cell centre to the nearest reconstructed boundary
        point, metres (``inf`` before any boundary). Read-only. Exact up to
        :data:`planning.boundary_store.GRID_CLEARANCE_CAP_M` and that value beyond (kept
        up to date as scans arrive), or exact everywhere when ``exact_to_m`` reaches that
        cap (the point clearances of every centre, asked anew: a test against a distance
        that large)."""
        if exact_to_m >= self._store.grid_cap_m:
            view = self.clearance(self._centres).reshape(self.shape)
        else:
            view = self._store.clearance_grid(self._centres).view()
        view.setflags(write=False)
        return view

    def traversable_mask(self, clearance_m: float) -> np.ndarray:
        """``(ny, nx)`` bool: free cells at least ``clearance_m`` from every reconstructed
        boundary point and from the edges of :attr:`bounds` (the arena's walls are known
        before they are seen)."""
        far = self.clearance_grid(exact_to_m=clearance_m) >= clearance_m
        return self.free_mask & far & (self.wall_distance() >= clearance_m)

    def wall_distance(self) -> np.ndarray:
        """``(ny, nx)`` distance of each cell centre to the nearest edge of :attr:`bounds`,
        metres."""
        xmin, ymin, xmax, ymax = self.bounds
        x = self.x_centres()[None, :]
        y = self.y_centres()[:, None]
        return np.minimum(np.minimum(x - xmin, xmax - x), np.minimum(y - ymin, ymax - y))
