"""The settings of an exploration environment, validated."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from fleet.config import (Body, LidarPreset, LinkFaults, Motion, RunConfig, SceneKind, _choice,
                          _integer, _number)

#: The fields an environment's episodes pass to their runs' :class:`~fleet.config.RunConfig`.
_RUN_FIELDS = ("robots", "motion", "scene", "body", "lidar", "link", "max_steps", "max_sim_time_s")


class ActionMode(str, Enum):
    """What an action names for each robot.

    TARGET: a point of the arena, metres (``Box``); the robot's own position holds it.
    HORIZON: an index into the listed horizons its latest view shows, nearest first, or
    ``max_horizons`` (or any index with no horizon) to hold it (``MultiDiscrete``).
    """

    TARGET = "target"
    HORIZON = "horizon"


@dataclass(frozen=True)
class EnvSettings:
    """Everything that defines an exploration environment.

    Attributes
    ----------
    world : str or None
        None: every ``reset`` draws a generated world of the paper's Fig. 5 (twelve
        non-convex blobs, one robot; ``worlds.fig5_world``) from the reset's seed. A library
        name or a world file: that world every episode (the seed then drives the sensor
        noise, link faults and extra start poses).
    robots : int or None
        Robots (1..254, as for a run); None: one per start pose of the world.
    motion : Motion
        ``teleport`` (default: the paper's simulations, fast), ``physics`` (the tanks
        drive under pybullet dynamics) or ``kinematic`` (they follow their paths at the
        tank's speed and turn-rate limits, no dynamics), as ``fleet run --motion``.
    scene : SceneKind or None
        The simulator, as ``fleet run --scene``: None for the run's default (the planar
        scene for teleport motion, pybullet for physics).
    body : Body
        ``tank`` (default) or the paper's ``point`` observer (teleport only), as
        ``fleet run --body``.
    lidar : LidarPreset
    link : LinkFaults
        Faults of the simulated radio link (none by default).
    action : ActionMode
    max_steps : int
        Step cap: the episode is truncated once a robot has moved this often.
    max_sim_time_s : float
        Simulated-time cap, seconds (truncation too).
    path_cost_per_m : float
        Reward paid per metre driven (>= 0).
    obs_bins : int
        Angular bins of the visibility function in the observation (8..1440).
    max_horizons : int
        Horizons per robot in the observation (1..64).
    map_px : int or None
        Side of the coarse explored-map image in the observation, pixels (8..256); None:
        no image.
    hold_radius_m : float
        A target closer than this to its robot holds the robot, metres.
    out_dir : Path or None
        Keep each episode's run folder (summary, config, telemetry log) under this folder;
        None: a temporary folder, deleted as the next episode starts and at ``close``.
    record : bool
        Write a rerun recording of every episode into its run folder (``out_dir`` needed).
    """

    world: str | None = None
    robots: int | None = None
    motion: Motion = Motion.TELEPORT
    scene: SceneKind | None = None
    body: Body = Body.TANK
    lidar: LidarPreset = LidarPreset.IDEAL
    link: LinkFaults = field(default_factory=LinkFaults)
    action: ActionMode = ActionMode.TARGET
    max_steps: int = 100
    max_sim_time_s: float = 900.0
    path_cost_per_m: float = 0.1
    obs_bins: int = 90
    max_horizons: int = 8
    map_px: int | None = None
    hold_radius_m: float = 0.025
    out_dir: Path | None = None
    record: bool = False

    def __post_init__(self) -> None:
        if self.world is not None and (not isinstance(self.world, str) or not self.world.strip()):
            raise ValueError(f"world must be None, a library name or a file path, got {self.world!r}")
        # the run's own fields are checked (and normalised) as a run's config checks them
        run = RunConfig(world=self.world or "fig5@0", robots=self.robots, motion=self.motion,
                        scene=self.scene, body=self.body, lidar=self.lidar, link=self.link,
                        max_steps=self.max_steps, max_sim_time_s=self.max_sim_time_s)
        for name in _RUN_FIELDS:
            object.__setattr__(self, name, getattr(run, name))
        object.__setattr__(self, "action", _choice(ActionMode, "action", self.action))
        _number("path_cost_per_m", self.path_cost_per_m, low=0.0, high=1e6)
        _integer("obs_bins", self.obs_bins, low=8, high=1440)
        _integer("max_horizons", self.max_horizons, low=1, high=64)
        if self.map_px is not None:
            _integer("map_px", self.map_px, low=8, high=256)
        _number("hold_radius_m", self.hold_radius_m, low=0.0, high=10.0)
        if self.out_dir is not None:
            object.__setattr__(self, "out_dir", Path(self.out_dir))
        if not isinstance(self.record, bool):
            raise ValueError(f"record must be true or false, got {self.record!r}")
        if self.record and self.out_dir is None:
            raise ValueError("record=True writes recordings into out_dir: give out_dir")

    def replace(self, **changes: Any) -> EnvSettings:
        return dataclasses.replace(self, **changes)
