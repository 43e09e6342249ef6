r"""Path post-processing by illumination optimisation (Section 4, Problems 4.1 and 4.2).

For vantage points :math:`\gamma = \{z_k\}` on a known map (obstacles ``D`` given as an
occupancy grid, e.g. the explored map's), the total illumination of eq. (9) is
:math:`I(x;\gamma) = \sum_k H(\phi(x; z_k))`, the number of vantage points that see ``x``.
Problem 4.1 minimises (10),

.. math::

    E = \tfrac12 \sum_k |z_{k+1} - z_k|^2
      + \tfrac{\lambda}{2} \int_{\Omega\setminus D} (I - C)^2 w\,dx
      + \mu \sum_k \big(|z_{k+1} - z_k| - \rho_{z_k}(\theta_k)\big),

by the gradient flow (11) with the end points fixed,

.. math::

    \dot z_k = (z_{k+1} - 2 z_k + z_{k-1})
      - \lambda \int (I - C)\,\delta(\phi(x;z_k))\,\nabla_{z_k}\phi(x;z_k)\,w\,dx
      + \mu\,(\text{the crossing penalty, see below}),

with :math:`\hat u_k` the unit vector along :math:`z_{k+1} - z_k`. Problem 4.2 (eq. 12-13)
first inserts points along the segments, then flows with the regulariser
:math:`Z_{k+1} - 2Z_k + Z_{k-1} + ds\,[\hat u_{k-1} - \hat u_k]` in place of the first term.

How the terms are computed (choices, and why):

* **The illumination term exactly, on the shadow lines.** :math:`\delta(\phi)\nabla_z\phi`
  is a measure on the boundary of the region ``z`` sees, and only the *shadow lines* of that
  boundary move with ``z`` (obstacle outlines and walls stay put). A shadow line leaves the
  horizon point ``h`` at distance ``d = |h - z|`` along the view direction; when ``z`` moves
  by ``dz`` the line turns about ``h``, and its point at distance ``s`` beyond ``h`` moves
  into the shadow by :math:`-(s/d)\,dz\cdot n` (``n`` the unit normal towards the shadow).
  So the term is :math:`\lambda \sum_{\text{lines}} (n/d) \int_0^L s\,(I - C)\,w\,ds`, with
  ``I`` taken on the line as the other points' illumination plus one half (the smoothed
  Heaviside's value at 0). This is the paper's integral with a sharp Heaviside; it is
  smooth in ``z``, where finite differences of a rasterised ``phi`` are not. Shadow lines
  are found where the ranges of neighbouring rays (:func:`planning.grid_visibility.polar_ranges`
  on the map) jump by more than ``jump_cells`` cells.
* **The mu term, a penalty of the crossing constraint (choice).** The paper calls it the
  penalty that keeps the path from crossing obstacles, "equivalent to keeping
  :math:`|z_{k+1}-z_k| < \rho_{z_k}(\theta_k)`", but prints it without a threshold: taken
  literally, :math:`\mu\sum(|z_{k+1}-z_k| - \rho)` acts on every segment, and since the
  two parts cancel along the segment, what is left pulls each point towards the previous one
  at speed ``mu`` (1 in all of Figs. 10-14), whatever the illumination asks: measured on the
  two circles of ``fig10`` (Problem 4.2, 26 points, ``C = 100``, ``lambda = 0.001``), the path
  shrinks and its exposure ends 10 % lower at ``t = 3`` where the paper gains 7 %. So by default (:attr:`MuTerm.PENALTY`) it is the exact penalty of the
  constraint, :math:`\mu\sum\max(0, |z_{k+1}-z_k| - \rho_{z_k}(\theta_k))` over the
  clear segments, which acts only on a segment that reaches past the first obstacle along
  it (the hard constraints below keep that rare). :attr:`MuTerm.LITERAL` is the descent of
  the printed (10), :math:`\mu[\hat u_k - \hat u_{k-1} + \nabla_{z_k}\rho]`; the printed
  (11) has the opposite sign on :math:`\hat u_k - \hat u_{k-1}`, the *ascent* of
  :math:`\mu\sum|z_{k+1}-z_k|`, which contradicts (10) and is not offered. In both,
  :math:`\nabla_z\rho` holds ``theta`` as the paper does; it is :math:`-n/(u\cdot n)` at
  the point the ray hits (``n`` the outer normal there, from the map's distance field), not a
  finite difference: ``rho`` jumps where the ray grazes an edge, and a difference across the
  jump sends the point flying.
* **Units.** The flow runs in the paper's units, coordinates divided by ``length_scale_m``
  (metres per paper unit, the world's ``scale``), so that ``C``, ``lambda``, ``mu``, ``ds`` and
  ``dt`` mean what they mean in Figs. 10-14.
* **Hard constraints.** An update that would put a point in an occupied cell, closer than
  ``min_clearance_m`` to one, outside the free region, or make a path segment cross an
  occupied cell, is halved up to three times and otherwise dropped for that iteration, so
  that the path never leaves free space. A segment that already crosses the map at the
  start is a jump the robot made along waypoints (a backtrack of Algorithm 1): it is kept as
  a jump (no points inserted on it, not constrained).
* **When it stops.** The paper's flows "eventually reach a steady state"; so does this one:
  it stops when no point has moved faster than ``steady_speed`` (paper units per unit time)
  over the last ``steady_window`` of flow time, or at ``t_max``. Which of the two ended it
  is reported (:attr:`IlluminationResult.steady`).
* **Problem 4.2's spacing.** The paper sets ``ds`` "to be the actual arc length along the
  path" but prints ``ds = 0.01`` beside 26 and 71 points (Figs. 13, 14), which cannot both
  hold on paths several units long. With ``n_points``, the path is resampled to that many
  points (the original ones kept, the new ones shared among the clear segments by length)
  and ``ds`` defaults to their mean spacing, the arc length the paper describes; an explicit
  ``ds`` is used as given.
* **Exposure.** :math:`\int I(x;\gamma_t)\,dx / \int I(x;\gamma_0)\,dx` over the free
  region, cells counted with the sharp Heaviside (a cell is seen from ``z`` when its centre
  is within the ranges of the rays on both sides of its bearing,
  :func:`planning.grid_visibility.visible_mask`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy import ndimage

from planning.explored_map import check_bounds
from planning.grid_visibility import check_occupancy, march_ranges, polar_ranges, segment_clear, visible_mask


class MuTerm(str, Enum):
    """How the ``mu`` term of (10) is read (see the module docstring)."""

    PENALTY = "penalty"
    LITERAL = "literal"


#: Least ``|cos|`` of the angle between a ray and the surface it hits in ``grad rho``.
MIN_INCIDENCE = 0.2


@dataclass(frozen=True)
class IlluminationConfig:
    """Parameters of :func:`optimise_path` (paper units unless named ``_m``).

    Attributes
    ----------
    C : float
        Desired illumination level.
    lam, mu : float
        ``lambda`` and ``mu`` of (10)/(12).
    mu_term : MuTerm
        The crossing penalty (default) or the literal linear term.
    dt : float
        Time step of the explicit flow.
    t_max : float
        Flow time at which it stops if no steady state came first.
    steady_speed, steady_window : float
        The steady-state test: every point moved less than ``steady_speed * steady_window``
        over the last ``steady_window`` of flow time.
    n_iter : int or None
        Stop after this many iterations instead (a fixed run, e.g. for tests).
    ds : float or None
        Problem 4.2 with this spacing (``None`` and no ``n_points``: Problem 4.1).
    n_points : int or None
        Problem 4.2 with the path resampled to this many points.
    length_scale_m : float
        Metres per paper unit.
    n_rays : int
        Rays per visibility computation.
    jump_cells : float
        A range jump between neighbouring rays larger than this many cells is a shadow line.
    min_clearance_m : float
        Least distance of every point to an occupied cell, metres.
    """

    C: float = 15.0
    lam: float = 0.1
    mu: float = 1.0
    mu_term: MuTerm = MuTerm.PENALTY
    dt: float = 0.01
    t_max: float = 3.0
    steady_speed: float = 0.05
    steady_window: float = 0.1
    n_iter: int | None = None
    ds: float | None = None
    n_points: int | None = None
    length_scale_m: float = 1.0
    n_rays: int = 720
    jump_cells: float = 3.0
    min_clearance_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("C", "dt", "t_max", "steady_speed", "steady_window", "length_scale_m", "jump_cells"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"IlluminationConfig.{name} must be finite and > 0, got {v!r}")
        for name in ("lam", "mu", "min_clearance_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"IlluminationConfig.{name} must be finite and >= 0, got {v!r}")
        if self.ds is not None and not (math.isfinite(self.ds) and self.ds > 0):
            raise ValueError(f"IlluminationConfig.ds must be finite and > 0, got {self.ds!r}")
        if self.n_iter is not None and self.n_iter < 0:
            raise ValueError(f"IlluminationConfig.n_iter must be >= 0, got {self.n_iter}")
        if self.n_points is not None and self.n_points < 2:
            raise ValueError(f"IlluminationConfig.n_points must be >= 2, got {self.n_points}")
        object.__setattr__(self, "mu_term", MuTerm(self.mu_term))
        if self.n_rays < 16:
            raise ValueError(f"IlluminationConfig.n_rays must be >= 16, got {self.n_rays}")

    @property
    def problem(self) -> str:
        """``"4.1"`` or ``"4.2"``."""
        return "4.1" if self.ds is None and self.n_points is None else "4.2"


@dataclass(frozen=True)
class IlluminationResult:
    """Result of :func:`optimise_path`.

    Attributes
    ----------
    path : (M, 2) float64, metres
        The optimised vantage points (M = N for Problem 4.1; more for 4.2).
    initial : (M, 2) float64, metres
        The starting points of the flow (the resampled path for Problem 4.2).
    exposure_ratio : (n + 1,) float64
        ``int I(t) / int I(0)`` over the free region, per iteration.
    times : (n + 1,) float64
        Flow time of each entry (paper units).
    energy : (n + 1,) float64
        The functional (10) (or (12)) with the sharp Heaviside, paper units.
    steady : bool
        Whether the flow reached the steady state (else it stopped at ``t_max`` or
        ``n_iter``).
    rejected : int
        Point updates dropped by the hard constraints.
    clear_segments : (M - 1,) bool
        Which segments were free of the map at the start (and so stayed free).
    ds : float or None
        The spacing Problem 4.2 used, paper units.
    originals : (N,) int64
        Where the given points are in ``initial`` (all of them for Problem 4.1).
    """

    path: np.ndarray
    initial: np.ndarray
    exposure_ratio: np.ndarray
    times: np.ndarray
    energy: np.ndarray
    steady: bool
    rejected: int
    clear_segments: np.ndarray
    ds: float | None = None
    originals: np.ndarray | None = None


def resample(path: np.ndarray, spacing: float) -> np.ndarray:
    """Insert points along each segment so that consecutive points are at most ``spacing``
    apart; every original point is kept (``gamma`` is a subset of ``gamma~``)."""
    pts = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / spacing)))
        for i in range(1, n + 1):
            pts.append(a + (b - a) * i / n)
    return np.array(pts)


def resample_to(path: np.ndarray, n_points: int, clear: np.ndarray) -> np.ndarray:
    """``path (N, 2)`` with points inserted on its ``clear (N - 1,)`` segments until it has
    ``n_points`` (at least ``N``), spaced as evenly as the kept points allow: the gaps go to
    the clear segments in proportion to their length (largest remainders first, at least one
    each), and each segment is split evenly."""
    lengths = np.where(clear, np.hypot(*np.diff(path, axis=0).T), 0.0)
    n_clear = int(np.count_nonzero(clear))
    gaps = max(n_clear, n_points - 1 - (len(clear) - n_clear))
    if n_clear == 0 or lengths.sum() <= 0:
        return path.copy()
    share = gaps * lengths / lengths.sum()
    counts = np.where(clear, np.maximum(1, np.floor(share)), 1).astype(int)
    for i in np.argsort(-(share - np.floor(share))):
        if counts[clear].sum() >= gaps:
            break
        if clear[i]:
            counts[i] += 1
    while counts[clear].sum() > gaps:  # the minimum of one gap each overshot: take back
        i = int(np.argmax(np.where(clear & (counts > 1), counts - share, -np.inf)))
        counts[i] -= 1
    out = [path[0]]
    for a, b, n in zip(path[:-1], path[1:], counts):
        out.extend(a + (b - a) * j / n for j in range(1, n + 1))
    return np.array(out)


class _Flow:
    """The known map in paper units and the terms of the flow."""

    def __init__(self, occ, bounds, res, free, weights, cfg: IlluminationConfig) -> None:
        self.occ, self.bounds, self.res, self.cfg = occ, bounds, res, cfg
        self.L = cfg.length_scale_m
        self.free = free
        self.w = weights
        self.dx = (res / self.L) ** 2
        self.clear_m = ndimage.distance_transform_edt(~occ) * res
        sdf = self.clear_m - ndimage.distance_transform_edt(occ) * res
        gy, gx = np.gradient(sdf)
        norm = np.hypot(gx, gy)
        norm[norm == 0] = 1.0
        self.normal = np.stack((gx / norm, gy / norm), axis=-1)  # away from obstacles

    def cell(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xmin, ymin = self.bounds[0], self.bounds[1]
        j = np.floor((p[..., 0] - xmin) / self.res).astype(int)
        i = np.floor((p[..., 1] - ymin) / self.res).astype(int)
        ok = (i >= 0) & (i < self.occ.shape[0]) & (j >= 0) & (j < self.occ.shape[1])
        return np.clip(i, 0, self.occ.shape[0] - 1), np.clip(j, 0, self.occ.shape[1] - 1), ok

    def seen(self, z_m: np.ndarray) -> np.ndarray:
        return visible_mask(self.occ, self.bounds, self.res, z_m, self.cfg.n_rays) & self.free

    def ok_point(self, p: np.ndarray) -> bool:
        i, j, ok = self.cell(p)
        return bool(ok and self.free[i, j] and self.clear_m[i, j] >= self.cfg.min_clearance_m)

    def ok_segment(self, a: np.ndarray, b: np.ndarray) -> bool:
        return segment_clear(self.occ, self.bounds, self.res, a, b)

    def rho(self, z_m: np.ndarray, angle: float) -> float:
        return float(march_ranges(self.occ, self.bounds, self.res, z_m, np.array([angle]))[0]) / self.L

    def exposure_force(self, z_m: np.ndarray, own: np.ndarray, illum: np.ndarray) -> np.ndarray:
        """``-dE_fit/dz`` (paper units) of one point: the sum over its shadow lines of
        ``lam (n / d) int s (I - C) w ds`` (module docstring)."""
        cfg = self.cfg
        theta, rho = polar_ranges(self.occ, self.bounds, self.res, z_m, cfg.n_rays)
        nxt = np.roll(rho, -1)
        jumps = np.flatnonzero(np.abs(nxt - rho) > cfg.jump_cells * self.res)
        if not jumps.size:
            return np.zeros(2)
        step = 0.5 * self.res
        a, b = rho[jumps], nxt[jumps]
        near, far = np.maximum(np.minimum(a, b), self.res), np.maximum(a, b)
        ang = theta[jumps] + math.pi / cfg.n_rays
        u = np.column_stack((np.cos(ang), np.sin(ang)))
        e_theta = np.column_stack((-u[:, 1], u[:, 0]))
        n_out = np.where((a < b)[:, None], -e_theta, e_theta)  # the near ray's side is shadow
        s = (np.arange(int(np.ceil(float((far - near).max()) / step))) + 0.5) * step
        on = s[None, :] <= (far - near)[:, None]
        pts = z_m + (near[:, None] + s[None, :])[..., None] * u[:, None, :]
        ci, cj, ok = self.cell(pts)
        f = np.where(on & ok & self.free[ci, cj], (illum - own)[ci, cj] + 0.5 - cfg.C, 0.0) * self.w[ci, cj]
        integral = (f @ s) * step / self.L**2  # int s (I - C) w ds, paper units
        return cfg.lam * ((integral / (near / self.L))[:, None] * n_out).sum(axis=0)

    def rho_gradient(self, z_m: np.ndarray, angle: float) -> np.ndarray:
        """``grad_z rho_z(theta)`` with ``theta`` held (paper units): ``-n / (u . n)`` with
        ``u`` the ray and ``n`` the outer normal of what it hits (from the map's distance
        field), ``|u . n|`` kept above :data:`MIN_INCIDENCE` so that a grazing ray does not
        send the point away."""
        u = np.array([math.cos(angle), math.sin(angle)])
        hit = z_m + self.rho(z_m, angle) * self.L * u
        i, j, _ = self.cell(hit)
        n = self.normal[i, j]
        cos = float(u @ n)
        if cos > -MIN_INCIDENCE:
            cos = -MIN_INCIDENCE
        return -n / cos


def _unit(v: np.ndarray) -> np.ndarray:
    length = float(np.hypot(*v))
    return v / length if length > 1e-12 else np.zeros(2)


def optimise_path(
    path: np.ndarray,
    occupancy: np.ndarray,
    bounds: tuple[float, float, float, float],
    resolution_m: float,
    config: IlluminationConfig | None = None,
    *,
    free_mask: np.ndarray | None = None,
    weights: np.ndarray | None = None,
) -> IlluminationResult:
    """Run the flow (11) (or (13) for Problem 4.2) from ``path`` to its steady state.

    Parameters
    ----------
    path : (N, 2) float64, metres
        Initial vantage points, e.g. from Algorithm 1; ``N >= 2``; the end points stay fixed.
    occupancy : (ny, nx) bool
        Known obstacles (True), e.g. ``~ExploredMap.free_mask``.
    bounds, resolution_m
        The grid's rectangle (metres) and cell size.
    free_mask : (ny, nx) bool or None
        ``Omega \\ D``, the region integrated over (default: every unoccupied cell).
    weights : (ny, nx) float64 or None
        ``w(x) > 0`` (default 1).

    Raises
    ------
    ValueError
        Bad shapes, or an initial point that is not free.
    """
    cfg = config or IlluminationConfig()
    occ = check_occupancy(occupancy)
    bounds = check_bounds(bounds, "optimise_path bounds")
    z = np.asarray(path, dtype=float)
    if z.ndim != 2 or z.shape[1] != 2 or z.shape[0] < 2:
        raise ValueError(f"path must have shape (N >= 2, 2), got {z.shape}")
    free = ~occ if free_mask is None else (np.asarray(free_mask, dtype=bool) & ~occ)
    if free.shape != occ.shape:
        raise ValueError(f"free_mask has shape {free.shape}, occupancy {occ.shape}")
    w = np.ones(occ.shape) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != occ.shape or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise ValueError(f"weights must be a positive finite ({occ.shape}) grid")
    flow = _Flow(occ, bounds, resolution_m, free, w, cfg)
    for i, p in enumerate(z):
        if not flow.ok_point(p):
            raise ValueError(f"path[{i}] = {p.tolist()} is not in free space")
    clear0 = np.array([flow.ok_segment(z[i], z[i + 1]) for i in range(z.shape[0] - 1)], dtype=bool)
    ds = cfg.ds
    if cfg.n_points is not None:
        z = resample_to(z, cfg.n_points, clear0)
    elif ds is not None:
        z = np.concatenate([resample(z[i : i + 2], ds * flow.L)[:-1] if clear0[i] else z[i : i + 1]
                            for i in range(z.shape[0] - 1)] + [z[-1:]])
    clear = np.array([flow.ok_segment(z[i], z[i + 1]) for i in range(z.shape[0] - 1)], dtype=bool)
    if cfg.problem == "4.2" and ds is None:
        gaps = np.hypot(*np.diff(z, axis=0).T)[clear]
        ds = float(gaps.mean() / flow.L) if gaps.size else 0.0
    initial = z.copy()
    given = np.asarray(path, dtype=float)
    originals = np.array([int(np.argmin(np.hypot(*(initial - q).T))) for q in given], dtype=np.int64)

    def energy(points: np.ndarray, illum: np.ndarray) -> float:
        zp = points / flow.L
        steps = np.diff(zp, axis=0)
        lengths = np.hypot(steps[:, 0], steps[:, 1])
        reg = 0.5 * float(np.sum(lengths**2 if ds is None else (lengths - ds) ** 2))
        fit = 0.5 * cfg.lam * float(np.sum((illum - cfg.C) ** 2 * w * free) * flow.dx)
        rho = np.array([flow.rho(points[k], math.atan2(steps[k, 1], steps[k, 0])) for k in range(len(steps))])
        if cfg.mu_term is MuTerm.LITERAL:
            cross = float(np.sum(lengths - rho))
        else:
            cross = float(np.sum(np.maximum(0.0, lengths - rho)[clear]))
        return reg + fit + cfg.mu * cross

    seen = [flow.seen(p) for p in z]
    illum = np.sum(seen, axis=0).astype(float)
    e0 = float(np.sum(illum * free))
    ratios, times, energies = [1.0], [0.0], [energy(z, illum)]
    history = [z.copy()]
    window = max(1, int(round(cfg.steady_window / cfg.dt)))
    cap = cfg.n_iter if cfg.n_iter is not None else int(math.ceil(cfg.t_max / cfg.dt))
    rejected, steady, n = 0, False, z.shape[0]
    for it in range(cap):
        zp = z / flow.L
        velocity = np.zeros_like(z)
        units = [_unit(zp[k + 1] - zp[k]) for k in range(n - 1)]
        for k in range(1, n - 1):
            ua, ub = units[k - 1], units[k]
            reg = zp[k + 1] - 2 * zp[k] + zp[k - 1]
            if ds is not None:
                reg = reg + ds * (ua - ub)
            velocity[k] = reg + flow.exposure_force(z[k], seen[k], illum)
            if cfg.mu_term is MuTerm.LITERAL:
                velocity[k] += cfg.mu * (ub - ua + flow.rho_gradient(z[k], math.atan2(ub[1], ub[0])))
        if cfg.mu_term is MuTerm.PENALTY and cfg.mu > 0:
            for k in range(n - 1):
                ang = math.atan2(zp[k + 1, 1] - zp[k, 1], zp[k + 1, 0] - zp[k, 0])
                if clear[k] and float(np.hypot(*(zp[k + 1] - zp[k]))) > flow.rho(z[k], ang):
                    velocity[k] += cfg.mu * (units[k] + flow.rho_gradient(z[k], ang))
                    velocity[k + 1] -= cfg.mu * units[k]
            velocity[0] = velocity[-1] = 0.0
        new = z.copy()
        for k in range(1, n - 1):
            step = cfg.dt * velocity[k] * flow.L
            for _ in range(4):
                cand = new[k] + step
                if (flow.ok_point(cand)
                        and (not clear[k - 1] or flow.ok_segment(new[k - 1], cand))
                        and (not clear[k] or flow.ok_segment(cand, new[k + 1]))):
                    new[k] = cand
                    break
                step = 0.5 * step
            else:
                rejected += 1
        z = new
        seen = [flow.seen(p) for p in z]
        illum = np.sum(seen, axis=0).astype(float)
        energies.append(energy(z, illum))
        ratios.append(float(np.sum(illum * free)) / e0 if e0 > 0 else 1.0)
        times.append((it + 1) * cfg.dt)
        history.append(z.copy())
        if cfg.n_iter is None and len(history) > window:
            moved = np.max(np.hypot(*(history[-1] - history[-1 - window]).T)) / flow.L
            if moved < cfg.steady_speed * cfg.steady_window:
                steady = True
                break
            history.pop(0)
    return IlluminationResult(z, initial, np.array(ratios), np.array(times), np.array(energies), steady,
                              rejected, clear, ds, originals)
