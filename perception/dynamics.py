r"""Visibility dynamics under observer motion (Appendix B, eq. 22-30).

An observer at :math:`x_0` moves with velocity :math:`v`; a surface point ``z`` seen at
world angle :math:`\theta` and range :math:`\rho = |z - x_0|`.

**Surface points** (eq. 22-26). Differentiating :math:`\rho^2 = |z - x_0|^2` gives the
rate of the range of the fixed point ``z`` (eq. 24), and the law of sines in Fig. 16(a)
gives its angular rate (eq. 26):

.. math::

    \frac{D\rho}{Dt} = -v\cdot\begin{pmatrix}\cos\theta\\ \sin\theta\end{pmatrix},\qquad
    \dot\theta = \frac{1}{\rho}\, v\cdot\begin{pmatrix}\sin\theta\\ -\cos\theta\end{pmatrix}.

**Visibility function at a fixed angle** (eq. 27). Eq. 24 reads
:math:`\dot\rho + \rho_\theta\dot\theta = D\rho/Dt`, where :math:`\dot\rho =
\partial\rho/\partial t` is the rate at a fixed world angle. Substituting eq. 26:

.. math::

    \frac{\partial\rho}{\partial t} = -v\cdot\begin{pmatrix}\cos\theta\\ \sin\theta\end{pmatrix}
    - \frac{\rho_\theta}{\rho}\, v\cdot\begin{pmatrix}\sin\theta\\ -\cos\theta\end{pmatrix}.

Deviation from the printed text: eq. 27 is printed as :math:`\dot\rho = -\frac{\rho_\theta}
{\rho} v\cdot(\sin\theta + \cos\theta,\ \sin\theta - \cos\theta)^T`, which is not what (24)
and (26) give (it drops the :math:`-v\cdot(\cos,\sin)` term and mixes components; it is
not even invariant under rotation of the frame). We implement the derivation above; the
tests check it against exact scans after small motions (error :math:`O(|v|^2\Delta t^2)`).

**Horizons** (eq. 28-30). At a horizon ``e`` the view direction is tangent to the occluder:
:math:`n^\perp = (e - x_0)/|e - x_0|`, and ``n`` is the outer normal, perpendicular to it
on the free side. With the convex-positive curvature :math:`\kappa` of
:mod:`perception.curvature`,

.. math::

    \dot e = \frac{v\cdot n}{\kappa\,\rho}\, n^\perp ,

(derivation: differentiate :math:`(e - x_0)\cdot n(e) = 0` along the surface, with
:math:`\dot n = \kappa\,|\dot e|\,n^\perp` and :math:`\dot e \parallel n^\perp`). It is
singular for a flat occluder (:math:`\kappa \to 0`: the horizon of a wall end does not
slide, it is a corner) and we return zero velocity where :math:`|\kappa\rho| < 10^{-9}`.
"""

from __future__ import annotations

import math

import numpy as np

from perception.horizons import Horizon
from perception.scan import Scan, wrap_angle
from perception.visibility import Visibility, _check_angles


def _check_vector(name: str, v: np.ndarray) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (2,):
        raise ValueError(f"{name} must have shape (2,), got {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] is {float(a[bad[0]])!r}: must be finite")
    return a


def angle_rate(vis: Visibility, theta: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Eq. 26: ``(k,)`` rad/s at which the surface point seen at ``theta`` moves in angle.

    0 where the bin has no surface.
    """
    t = _check_angles(theta)
    v = _check_vector("velocity", velocity)
    r = vis.rho_at(t)
    s, c = np.sin(t), np.cos(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = (v[0] * s - v[1] * c) / r
    return np.where(_surface(vis, t) & (r > 0), rate, 0.0)


def rho_rate(vis: Visibility, theta: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Eq. 27 (derived form, see module docstring): ``(k,)`` m/s, ``d rho / dt`` at fixed
    world angles ``theta (k,)`` for an observer velocity ``velocity (2,)`` m/s.

    0 in bins without a surface (no return stays no return to first order).
    """
    t = _check_angles(theta)
    v = _check_vector("velocity", velocity)
    r, r1, _ = vis.rho_derivatives(t)
    s, c = np.sin(t), np.cos(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = -(v[0] * c + v[1] * s) - r1 / r * (v[0] * s - v[1] * c)
    return np.where(_surface(vis, t) & (r > 0), rate, 0.0)


def predict_rho(vis: Visibility, theta: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """First-order prediction of ``rho`` at ``theta (k,)`` after the observer moves by
    ``displacement (2,)`` metres: ``rho + d rho/dt`` with unit time. Error ``O(|d|^2)``."""
    t = _check_angles(theta)
    return vis.rho_at(t) + rho_rate(vis, t, displacement)


def horizon_point_velocity(
    point: np.ndarray, origin: np.ndarray, velocity: np.ndarray, curvature: float, side: int
) -> np.ndarray:
    """Eq. 30: ``(2,)`` m/s velocity of the horizon point ``point (2,)`` seen from
    ``origin (2,)`` by an observer moving at ``velocity (2,)``.

    ``curvature`` is the occluder's curvature there (1/m, convex positive); ``side`` is
    the :class:`~perception.horizons.Horizon` side (+1: occluder counter-clockwise of the
    jump), which fixes the outer normal.
    """
    e = _check_vector("point", point)
    x0 = _check_vector("origin", origin)
    v = _check_vector("velocity", velocity)
    if side not in (-1, 1):
        raise ValueError(f"side must be +1 or -1, got {side!r}")
    d = e - x0
    rho = math.hypot(d[0], d[1])
    if rho == 0.0:
        raise ValueError("the horizon point coincides with the origin")
    tangent = d / rho
    normal = np.array([tangent[1], -tangent[0]]) if side > 0 else np.array([-tangent[1], tangent[0]])
    denom = curvature * rho
    if not math.isfinite(denom) or abs(denom) < 1e-9:
        return np.zeros(2)
    return (v @ normal) / denom * tangent


def horizon_velocity(vis: Visibility, horizon: Horizon, velocity: np.ndarray) -> np.ndarray:
    """Eq. 30 for a detected horizon of ``vis`` with its own curvature estimate."""
    return horizon_point_velocity(horizon.near, vis.origin, velocity, horizon.curvature, horizon.side)


def predict_horizons(vis: Visibility, displacement: np.ndarray) -> np.ndarray:
    """``(k, 2)`` predicted near points of ``vis.horizons`` after the observer moves by
    ``displacement (2,)`` metres (first order, eq. 30 with unit time)."""
    d = _check_vector("displacement", displacement)
    out = np.zeros((len(vis.horizons), 2))
    for k, h in enumerate(vis.horizons):
        out[k] = h.near + horizon_velocity(vis, h, d)
    return out


def track_horizons(before: Visibility, after: Visibility, *, tolerance_m: float) -> list[tuple[int, int]]:
    """Pair horizons of two nearby vantage points: ``(i_before, i_after)`` index pairs.

    Each horizon of ``before`` is moved by eq. 30 over the displacement between the two
    origins and matched to the nearest horizon of ``after`` with the same ``side`` and
    free/occluded kind, if it lies within ``tolerance_m``; each ``after`` horizon is used
    at most once (greedy by distance).
    """
    if not (tolerance_m > 0):
        raise ValueError(f"tolerance_m must be > 0, got {tolerance_m!r}")
    pred = predict_horizons(before, after.origin - before.origin)
    cands: list[tuple[float, int, int]] = []
    for i, hb in enumerate(before.horizons):
        for j, ha in enumerate(after.horizons):
            if ha.side != hb.side or ha.opens_to_free != hb.opens_to_free:
                continue
            dist = float(np.hypot(*(ha.near - pred[i])))
            if dist <= tolerance_m:
                cands.append((dist, i, j))
    cands.sort()
    used_i: set[int] = set()
    used_j: set[int] = set()
    pairs = []
    for _, i, j in cands:
        if i in used_i or j in used_j:
            continue
        used_i.add(i)
        used_j.add(j)
        pairs.append((i, j))
    return sorted(pairs)


def compensate_scan(
    scan: Scan, velocity: np.ndarray, yaw_rate: float, beam_dt_s: np.ndarray
) -> Scan:
    """Motion-compensate a scan taken while driving.

    Beam ``k`` was fired ``beam_dt_s[k]`` seconds after ``scan.t_s`` from the pose
    ``(x + v_x dt, y + v_y dt, yaw + yaw_rate dt)`` (constant world velocity
    ``velocity (2,)`` m/s and ``yaw_rate`` rad/s over the sweep). Each return is placed in
    the world from its own pose and re-expressed from ``scan.pose``: the result is the scan
    a sensor standing still at ``scan.pose`` would have produced for those points (exact
    for that motion model). No-return beams keep their world direction and stay ``inf``.
    """
    v = _check_vector("velocity", velocity)
    if not math.isfinite(yaw_rate):
        raise ValueError(f"yaw_rate must be finite, got {yaw_rate!r}")
    dt = np.asarray(beam_dt_s, dtype=np.float64)
    if dt.shape != scan.angles.shape:
        raise ValueError(f"beam_dt_s has shape {dt.shape} but the scan has {scan.n_beams} beams")
    bad = np.flatnonzero(~np.isfinite(dt))
    if bad.size:
        raise ValueError(f"beam_dt_s[{bad[0]}] is {float(dt[bad[0]])!r}: must be finite")
    x, y, yaw = scan.pose
    world = scan.angles + yaw + yaw_rate * dt
    hit = np.isfinite(scan.ranges)
    ox = x + v[0] * dt
    oy = y + v[1] * dt
    r = np.where(hit, scan.ranges, 0.0)
    px = ox + r * np.cos(world) - x
    py = oy + r * np.sin(world) - y
    new_r = np.where(hit, np.hypot(px, py), np.inf)
    new_world = np.where(hit, np.arctan2(py, px), world)
    return Scan(
        angles=wrap_angle(new_world - yaw),
        ranges=new_r,
        pose=scan.pose.copy(),
        t_s=scan.t_s,
        max_range_m=scan.max_range_m,
        min_range_m=scan.min_range_m,
    )


def _surface(vis: Visibility, theta: np.ndarray) -> np.ndarray:
    m = vis.n_bins
    b = np.clip(((wrap_angle(theta) + np.pi) / (2 * np.pi / m)).astype(np.int64), 0, m - 1)
    return vis.has_data[b]
