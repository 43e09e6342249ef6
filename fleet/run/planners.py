"""Building the planner a run asks for."""

from __future__ import annotations

from typing import Any

import numpy as np

import worlds
from fleet.config import PlannerKind, RunConfig


def planner_step_cap(config: RunConfig) -> int:
    """The planner's own cap, one above the run's, so that the run (not the planner) says
    ``step_cap`` when it is reached."""
    return config.max_steps + 1


def make_planner(config: RunConfig, world: worlds.World, n_robots: int,
                 footprint_radius_m: float, rng: np.random.Generator) -> Any:
    """The planner of ``config.planner`` for ``n_robots`` robots.

    The planner is told the arena bounds and the robot's footprint (what a real fleet would
    be told); it never gets the obstacles.

    Raises
    ------
    ValueError
        When the chosen planner is not available in this installation.
    """
    import planning

    mode = planning.Mode(config.mode.value)
    policy = planning.EdgePolicy(config.policy.value)
    bounds = tuple(float(b) for b in world.domain)
    cap = planner_step_cap(config)
    if config.planner is PlannerKind.HORIZON:
        cfg = planning.HorizonConfig(bounds=bounds, mode=mode, policy=policy, step_cap=cap,
                                     footprint_radius_m=footprint_radius_m)
        return planning.HorizonPlanner(n_robots, cfg, rng)
    name = {PlannerKind.FRONTIER: "FrontierPlanner", PlannerKind.RANDOM: "RandomWalkPlanner"}
    cls = getattr(planning, name[config.planner], None)
    if cls is None:
        raise ValueError(f"planner {config.planner.value!r} is not available in this version")
    cfg_cls = getattr(planning, name[config.planner].replace("Planner", "Config"))
    kwargs: dict[str, Any] = {"bounds": bounds, "mode": mode, "step_cap": cap}
    fields = getattr(cfg_cls, "__dataclass_fields__", {})
    if "footprint_radius_m" in fields:
        kwargs["footprint_radius_m"] = footprint_radius_m
    return cls(n_robots, cfg_cls(**{k: v for k, v in kwargs.items() if k in fields}), rng)
