"""Building the planner a run asks for."""

from __future__ import annotations

from typing import Any

import numpy as np

import worlds
from fleet.config import PlannerKind, RunConfig


def make_planner(config: RunConfig, world: worlds.World, n_robots: int, sensor: Any,
                 rng: np.random.Generator) -> Any:
    """The planner of ``config.planner`` for ``n_robots`` robots.

    The planner gets the arena bounds (what a real fleet would be told) and the sensor's
    range and noise; it never gets the obstacles.
    """
    import planning

    mode = planning.Mode(config.mode.value)
    policy = planning.EdgePolicy(config.policy.value)
    bounds = tuple(float(b) for b in world.domain)
    if config.planner is PlannerKind.HORIZON:
        cfg = planning.HorizonConfig(bounds=bounds, mode=mode, policy=policy)
        return planning.HorizonPlanner(n_robots, cfg, rng)
    if config.planner is PlannerKind.FRONTIER:
        return planning.FrontierPlanner(n_robots, planning.FrontierConfig(bounds=bounds, mode=mode), rng)
    return planning.RandomWalkPlanner(n_robots, planning.RandomWalkConfig(bounds=bounds, mode=mode), rng)
