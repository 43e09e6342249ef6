"""Building the planner a run asks for: one of ours, or a plug-in (:mod:`fleet.run.plugins`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import worlds
from fleet.config import Perception, PlannerKind, PluginRef, RunConfig
from fleet.mavlink_profile import RANGE_QUANTUM_SIGMA_M


def planner_step_cap(config: RunConfig) -> int:
    """The planner's own cap, one above the run's, so that the run (not the planner) says
    ``step_cap`` when it is reached."""
    return config.max_steps + 1


def visibility_config(config: RunConfig, world: worlds.World, lidar: Any) -> Any:
    """The perception settings a station would be configured with for this fleet.

    They come from the sensor's data sheet and the arena's length unit, never from the
    obstacles: one polar bin per beam (so a sparse sensor is not read as gaps between
    beams), the sensor's noise figures for the TV weight rule, and eq. 4's length unit set
    to the world's metres per paper unit (``scale``), so that a wall seen at a grazing
    angle is the continuous piece the paper's eq. 4 makes of it and not a run of spurious
    edges; the estimators of ``config.perception``.

    The robust estimators size their fits from the noise of the ranges they are given: the
    sensor's, and the link's rounding to whole centimetres
    (:data:`~fleet.mavlink_profile.RANGE_QUANTUM_SIGMA_M`, added in quadrature to the
    sensor's constant term). Without it a scan from the ideal sensor counts as exact, its
    windows are the shortest, and the curvature at a disc's tangent horizons is off by
    more than 20 % in a fifth of the views (fig6's disc from 20 random poses: 78 % within
    20 %, all within it with the rounding counted). Fig. 5 at 1000 worlds with the robust
    estimators: the most steps of a finished run fall from 31 to 28, the runs finished
    below 99 % of the boundary from 1 to 0, the median stays 20 (``fleet reproduce
    fig5robust --runs 1000``). The paper's path keeps the sensor's own figure: its TV weight
    follows the noise (:data:`perception.config.TV_WEIGHT_PER_SIGMA`), its ENO curvature
    reads the rounded ranges no better denoised (fig6's tangents: the sign right in 15 %
    of the views either way), and with the rounding counted fig7 took [4, 5] steps
    instead of [4, 4] and Fig. 5's most steps went from 37 to 39 (median 23 either way).
    """
    import perception

    robust = config.perception is Perception.ROBUST
    make = perception.VisibilityConfig.robust if robust else perception.VisibilityConfig.paper
    sigma = math.hypot(float(lidar.sigma_m), RANGE_QUANTUM_SIGMA_M) if robust else float(lidar.sigma_m)
    return make(
        n_bins=int(lidar.n_beams),
        noise_sigma_m=sigma,
        noise_sigma_rel=float(lidar.sigma_rel),
        edge_length_scale_m=float(world.scale),
        dropout_fill_bins=dropout_fill_bins(int(lidar.n_beams), float(getattr(lidar, "dropout", 0.0))),
    )


#: A scan should hold a run of dropped beams longer than the filled runs less often than this.
DROPOUT_RUN_RATE = 1e-3


def dropout_fill_bins(n_beams: int, dropout: float) -> int:
    """The longest run of no-return bins between surfaces taken as dropped returns: the
    least ``k >= 1`` for which a scan of ``n_beams`` beams, each lost with probability
    ``dropout``, holds a longer run less often than :data:`DROPOUT_RUN_RATE` (about
    ``n p^(k+1)``). An unfilled run reads as free space to the maximum range, straight
    through the obstacle the beams were lost on (with the ``rplidar`` preset's 1 %, runs of
    two came once in ten scans and opened phantom free space inside obstacles); 3 bins of
    1080 are 1 degree, narrower than any gap a robot could use."""
    k = 1
    while dropout > 0 and n_beams * dropout ** (k + 1) >= DROPOUT_RUN_RATE and k < 16:
        k += 1
    return k


def plugin_setup(config: RunConfig, world: worlds.World, n_robots: int, body: Any,
                 visibility: Any) -> Any:
    """The :class:`fleet.run.plugins.PlannerSetup` of a plug-in planning this run: what
    our planners are told (bounds, the body's footprint, buffer and visibility to its
    teammates, mode, step cap, perception)."""
    import planning
    from fleet.run.plugins import PlannerSetup

    return PlannerSetup(n_robots=n_robots, bounds=tuple(float(b) for b in world.domain),  # type: ignore[arg-type]
                        footprint_radius_m=float(body.footprint_radius_m),
                        buffer_m=float(body.buffer_m), teammates_visible=bool(body.visible),
                        mode=planning.Mode(config.mode.value), step_cap=planner_step_cap(config),
                        visibility=visibility)


def make_planner(config: RunConfig, world: worlds.World, n_robots: int,
                 body: Any, rng: np.random.Generator, visibility: Any = None) -> Any:
    """The planner of ``config.planner`` for ``n_robots`` robots.

    The planner is told the arena bounds and the body (its buffer ``lambda``, and whether
    robots show in each other's scans: :class:`fleet.run.bodies.BodyPlan`), what a real
    fleet would be told; it never gets the obstacles.

    A plug-in is built with a :class:`fleet.run.plugins.PlannerSetup` of the same facts
    and wrapped in a :class:`fleet.run.checked.CheckedPlanner`.

    Raises
    ------
    ValueError
        When the target finder is asked for in a world without a target, or a plug-in
        cannot be found.
    fleet.run.plugins.PlannerPluginError
        When a plug-in's constructor raises.
    """
    import planning

    mode = planning.Mode(config.mode.value)
    bounds = tuple(float(b) for b in world.domain)
    cap = planner_step_cap(config)
    if isinstance(config.planner, PluginRef):
        from fleet.run.plugins import build_plugin

        return build_plugin(config.planner,
                            plugin_setup(config, world, n_robots, body, visibility), rng)
    policy = planning.EdgePolicy(config.policy.value)
    if config.planner in (PlannerKind.HORIZON, PlannerKind.TARGET):
        cfg = planning.HorizonConfig(bounds=bounds, mode=mode, policy=policy, step_cap=cap,
                                     buffer_m=body.buffer_m, teammates_visible=body.visible,
                                     visibility=visibility, stop=planning.StopRule(config.stop.value))
        if config.planner is PlannerKind.HORIZON:
            return planning.HorizonPlanner(n_robots, cfg, rng)
        if world.target is None:
            raise ValueError(f"world {world.name!r} has no target: --planner target needs one")
        return planning.TargetFinder(n_robots, cfg, rng, target=np.asarray(world.target))
    cls = {PlannerKind.FRONTIER: planning.FrontierPlanner,
           PlannerKind.RANDOM: planning.RandomWalkPlanner}[config.planner]
    cfg = planning.BaselineConfig(bounds=bounds, mode=mode, step_cap=cap,
                                  buffer_m=body.buffer_m, teammates_visible=body.visible,
                                  visibility=visibility)
    return cls(n_robots, cfg, rng)
