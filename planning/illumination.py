r"""Path post-processing by illumination optimisation (Section 4, Problems 4.1 and 4.2).

For vantage points :math:`\gamma = \{z_k\}` on a known map (obstacles ``D`` given as an
occupancy grid, e.g. the explored map's), the total illumination of eq. (9) is
:math:`I(x;\gamma) = \sum_k H(\phi(x; z_k))`, and Problem 4.1 minimises (10)

.. math::

    E = \tfrac12 \sum_k |z_{k+1} - z_k|^2
      + \tfrac{\lambda}{2} \int_{\Omega\setminus D} (I - C)^2 w\,dx
      + \mu \sum_k \big(|z_{k+1} - z_k| - \rho_{z_k}(\theta_k)\big)

by the gradient flow (11), endpoints fixed:

.. math::

    \dot z_k = (z_{k+1} - 2 z_k + z_{k-1})
      - \lambda \int (I - C)\,\delta(\phi(x;z_k))\,\nabla_{z_k}\phi(x;z_k)\,w\,dx
      + \mu\Big[\frac{z_{k+1}-z_k}{|z_{k+1}-z_k|} - \frac{z_k-z_{k-1}}{|z_k-z_{k-1}|}
      + \nabla_{z_k}\rho_{z_k}(\theta_k)\Big].

Problem 4.2 (eq. 12-13) first inserts points along the segments ``ds`` apart, then flows
with the regulariser :math:`Z_{k+1} - 2Z_k + Z_{k-1} + ds\,[\hat u_{k-1} - \hat u_k]`
(unit vectors :math:`\hat u_k` along :math:`Z_{k+1} - Z_k`) in place of the first term.

Choices, and why:

* ``phi(x; z)`` is the signed distance to the shadow boundary of ``z`` on the grid
  (:func:`planning.grid_visibility.signed_visibility`), built by ray marching the occupancy;
  :math:`\nabla_z\phi` and :math:`\nabla_z\rho` are central differences in ``z`` with step
  ``fd_step_m``.
* Smoothed Heaviside and delta (width ``eps`` in the paper's units):
  :math:`H_\varepsilon(s) = \tfrac12 + \tfrac1\pi\arctan(s/\varepsilon)`,
  :math:`\delta_\varepsilon(s) = \varepsilon / (\pi (s^2 + \varepsilon^2))`.
* The sign of the ``mu`` term: the paper's printed (11) has
  :math:`-\mu[(\hat u_k - \hat u_{k-1}) - \nabla\rho]`, whose first part is the *ascent*
  of :math:`\mu\sum|z_{k+1}-z_k|` and contradicts its own energy (10); we use the descent of
  (10) as written above (its ``nabla rho`` part agrees with the paper).
* Units: the flow runs in the paper's units, coordinates divided by ``length_scale_m``
  (metres per paper unit, the world's ``scale``), so that ``C``, ``lambda``, ``mu``, ``ds`` and
  ``dt`` mean what they mean in Figs. 10-14.
* Hard constraints: an update that would put a point in an occupied cell, closer than
  ``min_clearance_m`` to one, outside the free region, or make a path segment cross an
  occupied cell, is halved up to three times and otherwise dropped for that iteration. So
  the optimised path never leaves free space. A segment that already crosses the map at
  the start is a jump the robot made along waypoints (a backtrack of Algorithm 1); it is
  kept as a jump (not resampled for Problem 4.2, not constrained).
* The exposure ratio reported is :math:`\int I(x;\gamma_t)\,dx / \int I(x;\gamma_0)\,dx` over
  the free region, with the sharp Heaviside (cells seen, counted); the smoothed version the
  flow descends is reported alongside.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from planning.explored_map import check_bounds
from planning.grid_visibility import check_occupancy, march_ranges, segment_clear, signed_visibility


@dataclass(frozen=True)
class IlluminationConfig:
    """Parameters of :func:`optimise_path` (paper units unless named ``_m``).

    Attributes
    ----------
    C : float
        Desired illumination level.
    lam, mu : float
        ``lambda`` and ``mu`` of (10)/(12).
    dt : float
        Time step of the explicit flow.
    n_iter : int
        Iterations.
    eps : float or None
        Width of the smoothed Heaviside/delta (default 1.5 cells).
    ds : float or None
        ``None``: Problem 4.1. A number: Problem 4.2 with that spacing.
    length_scale_m : float
        Metres per paper unit.
    n_rays : int
        Rays per visibility computation.
    fd_step_m : float or None
        Finite-difference step in ``z`` (default one cell), metres.
    min_clearance_m : float
        Least distance of every point to an occupied cell, metres.
    """

    C: float = 15.0
    lam: float = 0.1
    mu: float = 1.0
    dt: float = 0.005
    n_iter: int = 30
    eps: float | None = None
    ds: float | None = None
    length_scale_m: float = 1.0
    n_rays: int = 360
    fd_step_m: float | None = None
    min_clearance_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("C", "dt", "length_scale_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"IlluminationConfig.{name} must be finite and > 0, got {v!r}")
        for name in ("lam", "mu", "min_clearance_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"IlluminationConfig.{name} must be finite and >= 0, got {v!r}")
        for name in ("eps", "ds", "fd_step_m"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise ValueError(f"IlluminationConfig.{name} must be finite and > 0, got {v!r}")
        if self.n_iter < 0:
            raise ValueError(f"IlluminationConfig.n_iter must be >= 0, got {self.n_iter}")
        if self.n_rays < 16:
            raise ValueError(f"IlluminationConfig.n_rays must be >= 16, got {self.n_rays}")


@dataclass(frozen=True)
class IlluminationResult:
    """Result of :func:`optimise_path`.

    Attributes
    ----------
    path : (M, 2) float64, metres
        The optimised vantage points (M = N for Problem 4.1; more for 4.2).
    initial : (M, 2) float64, metres
        The starting points of the flow (the resampled path for Problem 4.2).
    exposure_ratio : (n_iter + 1,) float64
        ``int I(t) / int I(0)`` with the sharp Heaviside, per iteration.
    smooth_exposure_ratio : (n_iter + 1,) float64
        The same with the smoothed Heaviside.
    times : (n_iter + 1,) float64
        Flow time of each entry (paper units).
    rejected : int
        Point updates dropped by the hard constraints.
    clear_segments : (M - 1,) bool
        Which segments were free of the map at the start (and so stayed free).
    energy : (n_iter + 1,) float64
        The functional (10) (or (12)) with the smoothed Heaviside, paper units.
    """

    path: np.ndarray
    initial: np.ndarray
    exposure_ratio: np.ndarray
    smooth_exposure_ratio: np.ndarray
    times: np.ndarray
    rejected: int
    clear_segments: np.ndarray
    energy: np.ndarray


def heaviside(s: np.ndarray, eps: float) -> np.ndarray:
    return 0.5 + np.arctan(s / eps) / math.pi


def delta(s: np.ndarray, eps: float) -> np.ndarray:
    return (eps / math.pi) / (s * s + eps * eps)


def resample(path: np.ndarray, spacing: float) -> np.ndarray:
    """Insert points along each segment so that consecutive points are at most ``spacing``
    apart; every original point is kept (``gamma`` is a subset of ``gamma~``)."""
    pts = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / spacing)))
        for i in range(1, n + 1):
            pts.append(a + (b - a) * i / n)
    return np.array(pts)


class _KnownMap:
    """Occupancy, free region and visibility evaluation in paper units."""

    def __init__(self, occ, bounds, res, free, weights, cfg: IlluminationConfig) -> None:
        self.occ = occ
        self.bounds = bounds
        self.res = res
        self.cfg = cfg
        self.L = cfg.length_scale_m
        self.free = free
        self.w = weights
        self.dx = (res / self.L) ** 2
        self.clear = ndimage.distance_transform_edt(~occ) * res

    def phi(self, z_m: np.ndarray) -> np.ndarray:
        """``(ny, nx)`` signed visibility of ``z`` (metres in), paper units out."""
        s = signed_visibility(self.occ, self.bounds, self.res, z_m, self.cfg.n_rays) / self.L
        return np.clip(s, -1e3, 1e3)

    def rho(self, z_m: np.ndarray, angle: float) -> float:
        return float(march_ranges(self.occ, self.bounds, self.res, z_m, np.array([angle]))[0]) / self.L

    def ok_point(self, p: np.ndarray) -> bool:
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= p[0] < xmax and ymin <= p[1] < ymax):
            return False
        j = int((p[0] - xmin) // self.res)
        i = int((p[1] - ymin) // self.res)
        return bool(self.free[i, j] and not self.occ[i, j] and self.clear[i, j] >= self.cfg.min_clearance_m)

    def ok_segment(self, a: np.ndarray, b: np.ndarray) -> bool:
        return segment_clear(self.occ, self.bounds, self.res, a, b)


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
    """Run the flow (11) (or (13) when ``config.ds`` is set) from ``path``.

    Parameters
    ----------
    path : (N, 2) float64, metres
        Initial vantage points, e.g. from Algorithm 1; ``N >= 2``; the end points stay fixed.
    occupancy : (ny, nx) bool
        Known obstacles (True), e.g. ``ExploredMap.occupied_mask``.
    bounds, resolution_m
        The grid's rectangle (metres) and cell size.
    free_mask : (ny, nx) bool or None
        ``Omega \\ D``, the region integrated over (default: every unoccupied cell); e.g.
        ``ExploredMap.free_mask``.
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
    km = _KnownMap(occ, bounds, resolution_m, free, w, cfg)
    for i, p in enumerate(z):
        if not km.ok_point(p):
            raise ValueError(f"path[{i}] = {p.tolist()} is not in free space")
    if cfg.ds is not None:
        clear0 = [km.ok_segment(z[i], z[i + 1]) for i in range(z.shape[0] - 1)]
        z = np.concatenate(
            [resample(z[i : i + 2], cfg.ds * km.L)[:-1] if clear0[i] else z[i : i + 1]
             for i in range(z.shape[0] - 1)] + [z[-1:]]
        )
    # segments that cross the map at the start are jumps the robot made along waypoints
    # (backtracks): they are left as they are; every other segment must stay clear
    clear = np.array([km.ok_segment(z[i], z[i + 1]) for i in range(z.shape[0] - 1)], dtype=bool)
    initial = z.copy()
    eps = cfg.eps if cfg.eps is not None else 1.5 * resolution_m / km.L
    h = (cfg.fd_step_m if cfg.fd_step_m is not None else resolution_m)
    mask = free.astype(float)

    def energy(points: np.ndarray, phis: list[np.ndarray]) -> float:
        zp = points / km.L
        steps = np.diff(zp, axis=0)
        lengths = np.hypot(steps[:, 0], steps[:, 1])
        if cfg.ds is None:
            reg = 0.5 * float(np.sum(lengths**2))
        else:
            reg = 0.5 * float(np.sum((lengths - cfg.ds) ** 2))
        illum = sum(heaviside(ph, eps) for ph in phis)
        fit = 0.5 * cfg.lam * float(np.sum((illum - cfg.C) ** 2 * w * mask) * km.dx)
        rho = [km.rho(points[k], math.atan2(steps[k, 1], steps[k, 0])) for k in range(len(steps))]
        return reg + fit + cfg.mu * float(np.sum(lengths - np.array(rho)))

    def exposure(points: np.ndarray) -> tuple[float, float, list[np.ndarray]]:
        phis = [km.phi(p) for p in points]
        sharp = sum((ph >= 0).astype(float) for ph in phis)
        smooth = sum(heaviside(ph, eps) for ph in phis)
        return float(np.sum(sharp * mask) * km.dx), float(np.sum(smooth * mask) * km.dx), phis

    e0, s0, phis = exposure(z)
    ratios, sratios, times = [1.0], [1.0], [0.0]
    energies = [energy(z, phis)]
    rejected = 0
    n = z.shape[0]
    for it in range(cfg.n_iter):
        illum = sum(heaviside(ph, eps) for ph in phis)
        zp = z / km.L
        velocity = np.zeros_like(z)
        for k in range(1, n - 1):
            # regulariser
            a, b = zp[k] - zp[k - 1], zp[k + 1] - zp[k]
            la, lb = float(np.hypot(*a)), float(np.hypot(*b))
            ua = a / la if la > 1e-12 else np.zeros(2)
            ub = b / lb if lb > 1e-12 else np.zeros(2)
            reg = zp[k + 1] - 2 * zp[k] + zp[k - 1]
            if cfg.ds is not None:
                reg = reg + cfg.ds * (ua - ub)
            # illumination term: grad_z phi by central differences
            grad_phi = []
            for e in (np.array([h, 0.0]), np.array([0.0, h])):
                grad_phi.append((km.phi(z[k] + e) - km.phi(z[k] - e)) / (2 * h / km.L))
            wd = (illum - cfg.C) * delta(phis[k], eps) * w * mask
            ill = np.array([np.sum(wd * grad_phi[0]), np.sum(wd * grad_phi[1])]) * km.dx
            # boundary non-crossing term
            ang = math.atan2(b[1], b[0])
            grad_rho = np.array([
                (km.rho(z[k] + np.array([h, 0.0]), ang) - km.rho(z[k] - np.array([h, 0.0]), ang)) / (2 * h / km.L),
                (km.rho(z[k] + np.array([0.0, h]), ang) - km.rho(z[k] - np.array([0.0, h]), ang)) / (2 * h / km.L),
            ])
            velocity[k] = reg - cfg.lam * ill + cfg.mu * (ub - ua + grad_rho)
        new = z.copy()
        for k in range(1, n - 1):
            step = cfg.dt * velocity[k] * km.L
            for _ in range(4):
                cand = new[k] + step
                if (km.ok_point(cand)
                        and (not clear[k - 1] or km.ok_segment(new[k - 1], cand))
                        and (not clear[k] or km.ok_segment(cand, new[k + 1]))):
                    new[k] = cand
                    break
                step = 0.5 * step
            else:
                rejected += 1
        z = new
        e, s, phis = exposure(z)
        energies.append(energy(z, phis))
        ratios.append(e / e0 if e0 > 0 else 1.0)
        sratios.append(s / s0 if s0 > 0 else 1.0)
        times.append((it + 1) * cfg.dt)
    return IlluminationResult(z, initial, np.array(ratios), np.array(sratios), np.array(times), rejected, clear,
                              np.array(energies))
