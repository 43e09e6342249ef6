"""Ground truth for the experiments: exact scans of a world, rasters, maps rebuilt from a
run's vantage points.

Only :mod:`fleet` may hold the true world and perception side by side; these helpers do it
for the figures. Scans come from the exact 2-D ray caster of :mod:`worlds` (what the
``ideal`` sensor reads, up to pybullet's float32 geometry) and go through the public
perception API like any scan.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import worlds


def exact_scan(world: worlds.World, pose: np.ndarray, n_beams: int = 720, *,
               noise_sigma_m: float = 0.0, rng: np.random.Generator | None = None) -> Any:
    """A :class:`perception.Scan` of ``n_beams`` beams at ``pose (3,)`` (x m, y m, yaw rad),
    ranges from the exact caster, with Gaussian range noise of ``noise_sigma_m`` metres
    (drawn from ``rng``; required when the noise is not zero). Beam ``i`` points at sensor
    angle ``-pi + (i + 0.5) 2 pi / n``."""
    from perception import Scan

    pose = np.asarray(pose, dtype=float)
    angles = -math.pi + (np.arange(n_beams) + 0.5) * (2 * math.pi / n_beams)
    ranges = worlds.raycast(world, pose[:2], angles + pose[2])
    if noise_sigma_m > 0:
        if rng is None:
            raise ValueError("a noisy scan needs a seeded rng")
        finite = np.isfinite(ranges)
        ranges = ranges.copy()
        ranges[finite] = np.maximum(ranges[finite] + rng.normal(0.0, noise_sigma_m, finite.sum()), 0.0)
    return Scan(angles=angles, ranges=ranges, pose=pose)


def true_occupancy(world: worlds.World, resolution_m: float) -> tuple[np.ndarray, tuple[float, ...]]:
    """``(ny, nx)`` bool grid of the true obstacles (:func:`worlds.occupancy_grid`), and its
    bounds, with the outermost ring of cells marked occupied too, so that clearance from
    the domain walls counts like clearance from obstacles."""
    occ, bounds = worlds.occupancy_grid(world, resolution_m)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return occ, bounds


def grid_axes(world: worlds.World, n: int = 201) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates ``xs (n,)``, ``ys (m,)`` over the domain, the same spacing in x and
    y (``n`` nodes across the wider side), metres."""
    x0, y0, x1, y1 = world.domain
    h = max(x1 - x0, y1 - y0) / (n - 1)
    return (np.linspace(x0, x1, int(round((x1 - x0) / h)) + 1),
            np.linspace(y0, y1, int(round((y1 - y0) / h)) + 1))


def true_visible(world: worlds.World, origin: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``(k,)`` bool: which ``points (k, 2)`` the exact caster sees from ``origin`` (free
    points within the first hit along their bearing)."""
    d = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)[:2]
    dist = np.hypot(d[:, 0], d[:, 1])
    ranges = worlds.raycast(world, np.asarray(origin, dtype=float)[:2], np.arctan2(d[:, 1], d[:, 0]))
    return dist <= ranges


def rebuilt_map(world: worlds.World, summary: dict[str, Any], *, resolution_m: float = 0.02,
                n_beams: int = 720, upto: int | None = None) -> Any:
    """The level-set map (eq. 7) of what a run's robots saw, rebuilt from its summary.

    Each vantage point of ``summary["vantage_points"]`` (the first ``upto`` of each robot,
    all by default) is scanned again with the exact caster (what the ideal sensor reads
    there), through the perception settings the run's station used, into a fresh
    :class:`planning.ExploredMap`. For a run with the ideal sensor this is the planner's
    own map up to the sensor's float32 geometry; for noisy sensors it is the noise-free
    view from the same places.
    """
    import perception
    import planning

    vis_cfg = perception.VisibilityConfig(n_bins=n_beams, edge_length_scale_m=float(world.scale))
    emap = planning.ExploredMap(tuple(float(b) for b in world.domain), resolution_m)
    for path in summary["vantage_points"]:
        pts = np.asarray(path, dtype=float).reshape(-1, 3)
        for pose in pts[: upto if upto is not None else len(pts)]:
            emap.add(perception.visibility(exact_scan(world, pose, n_beams), vis_cfg))
    return emap


def paper_units(world: worlds.World, metres: float) -> float:
    """A length in the paper's units (the world's ``scale`` metres each)."""
    return float(metres) / float(world.scale)
