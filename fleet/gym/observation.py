"""What the agent sees: the observation of the exploration environment, and its spaces.

Only what a planner sees -- each robot's latest visibility function and pose, the open
horizons of its view, and (optionally) the explored map -- never the obstacles.

=================  ==================  =============================================================
key                shape, dtype        meaning and units
=================  ==================  =============================================================
``pose``           (n, 3) float32      each robot's pose at its latest scan: x m, y m, yaw rad
``rho``            (n, bins) float32   its visibility function: the least range in each of
                                       ``bins`` equal world-angle bins from -pi (eq. 2 of the
                                       paper, pooled from the perception bins), metres; the
                                       sensor's range where nothing was hit
``horizons``       (n, h, 2) float32   occluding points of the listed horizons its view shows,
                                       nearest first, metres; 0 past ``horizon_mask``
``horizon_mask``   (n, h) int8         1 where ``horizons`` holds one
``alive``          (n,) int8           0 for a robot the station declared lost
``map``            (px, px, 3) uint8   optional (``map_px``): the explored map, row 0 at the
                                       top (north): red = seen free, green = seen boundary,
                                       blue = robots
=================  ==================  =============================================================
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def observation_space(n: int, bounds: tuple[float, float, float, float], max_range_m: float,
                      bins: int, horizons: int, map_px: int | None) -> Any:
    """The ``gymnasium.spaces.Dict`` of the table above."""
    from gymnasium import spaces

    xmin, ymin, xmax, ymax = (np.float32(v) for v in bounds)
    lo = np.tile(np.array([xmin, ymin, -math.pi], np.float32), (n, 1))
    hi = np.tile(np.array([xmax, ymax, math.pi], np.float32), (n, 1))
    box_lo = np.broadcast_to(np.array([xmin, ymin], np.float32), (n, horizons, 2)).copy()
    box_hi = np.broadcast_to(np.array([xmax, ymax], np.float32), (n, horizons, 2)).copy()
    box_lo[:] = np.minimum(box_lo, 0)
    box_hi[:] = np.maximum(box_hi, 0)
    parts = {
        "pose": spaces.Box(lo, hi, dtype=np.float32),
        "rho": spaces.Box(0.0, np.float32(max_range_m), shape=(n, bins), dtype=np.float32),
        "horizons": spaces.Box(box_lo, box_hi, dtype=np.float32),
        "horizon_mask": spaces.MultiBinary((n, horizons)),
        "alive": spaces.MultiBinary(n),
    }
    if map_px is not None:
        parts["map"] = spaces.Box(0, 255, shape=(map_px, map_px, 3), dtype=np.uint8)
    return spaces.Dict(parts)


def pooled_rho(vis: Any, bins: int, max_range_m: float) -> np.ndarray:
    """``(bins,)`` float32: the least ``vis.rho`` over the perception bins whose centres fall
    in each of ``bins`` equal world-angle bins from -pi; an empty bin takes the interpolated
    ``rho`` at its centre (more bins asked for than perception has), metres."""
    width = 2.0 * math.pi / bins
    theta = np.asarray(vis.theta, dtype=float)
    rho = np.minimum(np.asarray(vis.rho, dtype=float), max_range_m)
    index = np.clip(np.floor((theta + math.pi) / width).astype(int), 0, bins - 1)
    out = np.full(bins, np.inf)
    np.minimum.at(out, index, rho)
    empty = ~np.isfinite(out)
    if empty.any():
        centres = -math.pi + (np.flatnonzero(empty) + 0.5) * width
        out[empty] = np.asarray(vis.rho_at(centres), dtype=float)
    return np.clip(out, 0.0, max_range_m).astype(np.float32)


def map_image(emap: Any, poses: np.ndarray, alive: np.ndarray, px: int) -> np.ndarray:
    """``(px, px, 3)`` uint8 coarse picture of ``emap`` (see the module table): each pixel
    the fraction of its map cells seen free (red) and whether one holds boundary (green),
    robots' cells in blue; north up."""
    free = _pool(emap.free_mask.astype(float), px, np.mean)
    hits = _pool(emap.occupied_mask.astype(float), px, np.max)
    bots = np.zeros((px, px))
    xmin, ymin, xmax, ymax = emap.bounds
    for (x, y, _), ok in zip(poses, alive):
        if ok:
            col = min(px - 1, max(0, int((x - xmin) / (xmax - xmin) * px)))
            row = min(px - 1, max(0, int((y - ymin) / (ymax - ymin) * px)))
            bots[row, col] = 1.0
    img = np.stack((free, hits, bots), axis=-1)[::-1]  # row 0 = north
    return np.round(255.0 * img).astype(np.uint8)


def _pool(grid: np.ndarray, px: int, how: Any) -> np.ndarray:
    """``grid (ny, nx)`` reduced to ``(px, px)`` by ``how`` over nearly equal blocks."""
    rows = np.array_split(np.arange(grid.shape[0]), px) if grid.shape[0] >= px else \
        [np.array([min(grid.shape[0] - 1, i * grid.shape[0] // px)]) for i in range(px)]
    cols = np.array_split(np.arange(grid.shape[1]), px) if grid.shape[1] >= px else \
        [np.array([min(grid.shape[1] - 1, j * grid.shape[1] // px)]) for j in range(px)]
    return np.array([[how(grid[np.ix_(r, c)]) for c in cols] for r in rows])


def encode(planner: Any, n: int, bins: int, horizons: int, max_range_m: float,
           map_px: int | None) -> dict[str, np.ndarray]:
    """The observation (fresh arrays) of ``planner``, a :class:`CommandedPlanner`."""
    live = set(planner.live)
    bounds = planner.explored_map.bounds
    pose = planner.poses.astype(np.float32)
    pose[:, 0] = np.clip(pose[:, 0], bounds[0], bounds[2])
    pose[:, 1] = np.clip(pose[:, 1], bounds[1], bounds[3])
    rho = np.zeros((n, bins), np.float32)
    hz = np.zeros((n, horizons, 2), np.float32)
    mask = np.zeros((n, horizons), np.int8)
    for r in range(n):
        vis = planner.latest_visibility(r)
        if vis is not None:
            rho[r] = pooled_rho(vis, bins, max_range_m)
        for k, edge in enumerate(planner.open_horizons(r)[:horizons]):
            hz[r, k] = np.clip(edge.near, bounds[:2], bounds[2:])
            mask[r, k] = 1
    alive = np.array([r in live for r in range(n)], np.int8)
    obs = {"pose": pose, "rho": rho, "horizons": hz, "horizon_mask": mask, "alive": alive}
    if map_px is not None:
        obs["map"] = map_image(planner.explored_map, planner.poses, alive, map_px)
    return obs
