"""Where the robots start: the world's start poses, then seeded free-space samples."""

from __future__ import annotations

import math

import numpy as np
import shapely

import worlds


def start_poses(world: worlds.World, n: int, clearance_m: float,
                rng: np.random.Generator) -> list[worlds.Pose2]:
    """``n`` start poses: the world's own starts first, then uniform free-space samples.

    Extra robots are drawn uniformly in the domain, rejected unless their footprint circle
    (``clearance_m``) is clear of obstacles, walls and the robots already placed.

    Raises
    ------
    ValueError
        When no free place is found for a robot after many draws.
    """
    if n < 1:
        raise ValueError(f"robots must be >= 1, got {n}")
    poses = list(world.starts[:n])
    if len(poses) == n:
        return poses
    free = world.free_space().buffer(-clearance_m)
    if free.is_empty:
        raise ValueError(
            f"world {world.name!r} has no free space {clearance_m:.3g} m clear of obstacles "
            f"for robot {len(poses)}"
        )
    xmin, ymin, xmax, ymax = world.domain
    for _ in range(100_000):
        if len(poses) == n:
            return poses
        x = float(rng.uniform(xmin, xmax))
        y = float(rng.uniform(ymin, ymax))
        if not shapely.contains_xy(free, x, y):
            continue
        if any(math.hypot(x - p.x, y - p.y) < 2.5 * clearance_m for p in poses):
            continue
        yaw = float(rng.uniform(-math.pi, math.pi))
        poses.append(worlds.Pose2(x, y, yaw))
    raise ValueError(
        f"could not place robot {len(poses)} of {n} in world {world.name!r}: too little room"
    )
