"""One vantage step's perception in the recording: polygon, horizons, rho curves.

The caller has set the timelines; every function here only logs.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import rerun as rr

from fleet.recording import colors
from fleet.recording import entities as ent
from perception import wrap_angle

#: Drawing height of the visibility polygon and horizon markers, metres.
OVERLAY_Z_M = 0.02
#: ENO samples per bin in the ``rho/eno`` curve.
ENO_SAMPLES_PER_BIN = 2
#: How far behind a horizon's occluding point the "explored" probe looks, in bin widths
#: of arc at the occluding range (at least 2 cm).
PROBE_BINS = 2.0


def _plot_range(vis: Any) -> float:
    """A finite top of the range axis: the sensor's range, or the largest finite rho."""
    top = float(getattr(vis, "max_range_m", math.inf))
    if math.isfinite(top) and top > 0:
        return top
    rho = np.asarray(vis.rho, dtype=float)
    finite = rho[np.isfinite(rho)]
    return float(finite.max()) if finite.size else 1.0


def _strips(x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
    """Split a curve into ``(k, 2)`` strips where ``y`` is not finite."""
    ok = np.isfinite(y)
    out: list[np.ndarray] = []
    if not ok.any():
        return out
    edges = np.flatnonzero(np.diff(np.concatenate(([0], ok.astype(np.int8), [0]))))
    for a, b in zip(edges[::2], edges[1::2]):
        if b - a >= 2:
            out.append(np.column_stack((x[a:b], y[a:b])))
    return out


def horizon_probes(vis: Any) -> np.ndarray:
    """``(k, 2)`` points just behind each horizon's occluding point, along its ray, metres.

    A horizon counts as explored when the map has seen its probe: the shadow it casts is
    no longer unknown.
    """
    origin = np.asarray(vis.origin, dtype=float).reshape(2)
    theta = np.asarray(vis.theta, dtype=float)
    width = float(np.median(np.diff(theta))) if theta.size > 1 else 0.01
    out = []
    for h in vis.horizons:
        near_range = float(h.near_range)
        step = max(0.02, PROBE_BINS * abs(width) * near_range)
        r = near_range + step
        out.append(origin + r * np.array([math.cos(h.theta), math.sin(h.theta)]))
    return np.asarray(out, dtype=float).reshape(-1, 2)


def explored_flags(vis: Any, explored_map: Any) -> np.ndarray:
    """``(k,)`` bool: which horizons count as explored (all False without a map).

    The planner's own test when the map has one (``horizon_seen``: what the horizon hides
    has been seen from elsewhere); otherwise whether the map has seen the point just
    behind the occluding point (:func:`horizon_probes`).
    """
    n = len(vis.horizons)
    if explored_map is None or n == 0:
        return np.zeros(n, dtype=bool)
    seen = getattr(explored_map, "horizon_seen", None)
    if callable(seen):
        return np.array([bool(seen(vis, h)) for h in vis.horizons], dtype=bool)
    return np.asarray(explored_map.is_seen(horizon_probes(vis)), dtype=bool).reshape(n)


def horizon_values(horizons: tuple[Any, ...], flags: np.ndarray) -> rr.AnyValues:
    """Per-horizon numbers shown on hover and selection: ``curvature_per_m`` (1/m),
    ``theta_rad``, ``near_range_m`` and ``explored`` (1.0 or 0.0), one per instance."""
    return rr.AnyValues(
        curvature_per_m=np.asarray([float(h.curvature) for h in horizons], dtype=np.float64),
        theta_rad=np.asarray([float(h.theta) for h in horizons], dtype=np.float64),
        near_range_m=np.asarray([float(h.near_range) for h in horizons], dtype=np.float64),
        explored=np.asarray(flags, dtype=np.float64),
    )


def log_perception(rec: rr.RecordingStream, robot: int, vis: Any,
                   explored: np.ndarray | None, explored_map: Any) -> tuple[int, np.ndarray]:
    """Log ``vis`` for ``robot``; returns the number of rows logged and the ``(k,)`` bool
    explored flag of each horizon."""
    rows = 0
    color = colors.robot_color(robot)
    origin = np.asarray(vis.origin, dtype=float).reshape(2)
    top = _plot_range(vis)
    theta = np.asarray(vis.theta, dtype=float)
    rho = np.asarray(vis.rho, dtype=float)
    has = np.asarray(vis.has_data, dtype=bool)
    rho_tv = np.asarray(vis.rho_tv, dtype=float)

    poly = np.asarray(vis.polygon(), dtype=float).reshape(-1, 2)
    if len(poly) >= 2:
        closed = np.vstack((poly, poly[:1]))
        rec.log(ent.perception_polygon(robot), rr.LineStrips3D(
            [np.column_stack((closed, np.full(len(closed), OVERLAY_Z_M)))],
            colors=[color], radii=0.006))
        rows += 1

    # Denoised hits: the TV-denoised range of each bin that had data.
    good = has & np.isfinite(rho_tv)
    r = rho_tv[good]
    a = theta[good]
    pts = np.column_stack((origin[0] + r * np.cos(a), origin[1] + r * np.sin(a),
                           np.full(r.size, 0.12))).astype(np.float32)
    rec.log(ent.robot_lidar_denoised(robot),
            rr.Points3D(pts, colors=colors.range_colors(r, top), radii=0.012))
    rows += 1

    # rho(theta) plots.
    rec.log(ent.perception_rho(robot, "raw"), rr.Points2D(
        np.column_stack((theta[has], rho[has])).astype(np.float32), colors=[color], radii=0.01))
    tv = np.where(np.isfinite(rho_tv), np.minimum(rho_tv, top), np.nan)
    rec.log(ent.perception_rho(robot, "tv"),
            rr.LineStrips2D(_strips(theta, tv), colors=[[60, 60, 60]], radii=0.006))
    n_fine = max(2, ENO_SAMPLES_PER_BIN * theta.size)
    lo = float(theta[0]) if theta.size else -math.pi
    fine = np.linspace(lo, lo + 2.0 * math.pi, n_fine, endpoint=False)
    fine = wrap_angle(fine)
    fine.sort()
    eno = np.asarray(vis.rho_at(fine), dtype=float)
    eno = np.where(np.isfinite(eno), np.minimum(eno, top), np.nan)
    rec.log(ent.perception_rho(robot, "eno"),
            rr.LineStrips2D(_strips(fine, eno), colors=[color], radii=0.004))
    rows += 3

    # Horizons: occluding points, coloured explored / unexplored; their numbers come on
    # hover and selection (no labels: they piled up over the map and the plots).
    horizons = tuple(vis.horizons)
    flags = explored_flags(vis, explored_map) if explored is None else explored
    if flags.shape != (len(horizons),):
        raise ValueError(
            f"explored flags have shape {flags.shape}, but vis has {len(horizons)} horizons"
        )
    hcolors = [colors.EXPLORED if f else colors.UNEXPLORED for f in flags]
    numbers = horizon_values(horizons, flags)
    near = np.asarray([np.asarray(h.near, float).reshape(2) for h in horizons]).reshape(-1, 2)
    rec.log(ent.perception_horizons(robot), rr.Points3D(
        np.column_stack((near, np.full(len(near), OVERLAY_Z_M))),
        colors=hcolors or None, radii=0.03), numbers)
    rays = []
    for h in horizons:
        start = np.asarray(h.near, float).reshape(2)
        far = getattr(h, "far", None)
        if far is None:
            end = origin + top * np.array([math.cos(h.theta), math.sin(h.theta)])
        else:
            end = np.asarray(far, float).reshape(2)
        rays.append(np.array([[*start, OVERLAY_Z_M], [*end, OVERLAY_Z_M]]))
    rec.log(ent.perception_horizon_rays(robot),
            rr.LineStrips3D(rays, colors=hcolors or None, radii=0.004))
    h_theta = np.asarray([float(h.theta) for h in horizons])
    h_rho = np.asarray([float(h.near_range) for h in horizons])
    rec.log(ent.perception_rho(robot, "horizons"), rr.Points2D(
        np.column_stack((h_theta, h_rho)).reshape(-1, 2), colors=hcolors or None,
        radii=0.03), numbers)
    rows += 3
    return rows, flags
