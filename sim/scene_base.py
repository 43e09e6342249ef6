"""What both scenes share: the clock, the bodies, the teleport test and the scan's steps.

:class:`sim.scene.Scene` (pybullet) and :class:`sim.planar.PlanarScene` (the exact 2-D
caster of ``worlds``) differ only in how a batch of beam segments finds its first hits
(:meth:`SceneBase._fractions`), in what a tank is and in what a step does. Everything else
of a scan is here, so that the two give the same beams, the same random draws in the same
order and the same noise model: the beam plan of :mod:`sim.beams` lays the due lidars' beams
end to end, draws the scan's random numbers (jitter, range noise, dropout), builds each
beam's segment from just outside its own hull to the nearer of its maximum range and the
domain wall (the walls are exact axis-aligned lines: their range is computed, never cast),
and turns hit fractions into measured ranges.

No pybullet here.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

import numpy as np

from perception import Scan
from sim.beams import BeamPlan
from sim.bodies import PointBody
from sim.free_space import FreeSpace
from sim.lidar import Lidar
from sim.scene_config import SceneConfig
from sim.tank_config import TankConfig
from worlds import Pose2, World


class SceneBase(ABC):
    """Clock, bodies, teleport test and scan of a scene over ``world``.

    Parameters
    ----------
    world : worlds.World
    config : SceneConfig, optional
        The physics rate sets :attr:`dt_s`; ``obstacle_height_m`` bounds the LIDAR's scan
        plane.
    """

    def __init__(self, world: World, config: SceneConfig | None = None) -> None:
        self.world = world
        self._config = config or SceneConfig()
        self._dt = self._config.dt_s  # read every tick: once here, not through the property
        self._tick = 0
        self._bodies: list[Any] = []
        self._plan: BeamPlan | None = None
        self._free = FreeSpace(world)

    # -- lifetime -----------------------------------------------------------------------------
    @abstractmethod
    def close(self) -> None:
        """Free what the scene holds (idempotent)."""

    def __enter__(self) -> SceneBase:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def config(self) -> SceneConfig:
        """The settings the scene was built with (fixed for its life)."""
        return self._config

    # -- clock --------------------------------------------------------------------------------
    @property
    def dt_s(self) -> float:
        return self._dt

    @property
    def tick(self) -> int:
        """Steps taken so far."""
        return self._tick

    @property
    def time_s(self) -> float:
        """Sim time, seconds: ``tick * dt_s`` (no accumulated round-off)."""
        return self._tick * self._dt

    @abstractmethod
    def step(self, n: int = 1) -> None:
        """Advance the clock by ``n >= 0`` steps of :attr:`dt_s`."""

    @staticmethod
    def _check_steps(n: int) -> None:
        if n < 0:
            raise ValueError(f"Scene.step: n must be >= 0, got {n}")

    # -- bodies -------------------------------------------------------------------------------
    @property
    def tanks(self) -> tuple[Any, ...]:
        """Every body of the scene (tanks and points), in the order they were added: body
        ``i`` has ``index == i``."""
        return tuple(self._bodies)

    def add_tank(self, pose: Pose2, config: TankConfig | None = None) -> Any:
        """Place a new tank (default ``TankConfig()``) at ``pose``, checked free like a
        teleport, and return it."""
        config = config or TankConfig()
        self.check_free(pose, config, ignore=None)
        tank = self._new_tank(len(self._bodies), pose, config)
        self._bodies.append(tank)
        return tank

    @abstractmethod
    def _new_tank(self, index: int, pose: Pose2, config: TankConfig) -> Any:
        """This scene's tank body, robot ``index``, at a pose already checked free."""

    def add_point(self, pose: Pose2) -> PointBody:
        """Place a point observer (no hull: it blocks no beam and meets no robot) at
        ``pose``, checked to lie in the domain outside every obstacle, and return it."""
        self.check_free(pose, None, ignore=None)
        body = PointBody(self, len(self._bodies), pose)
        self._bodies.append(body)
        return body

    def check_free(self, pose: Pose2, config: TankConfig | None, *, ignore: int | None) -> None:
        """Raise :class:`~sim.errors.TeleportError` unless a body fits at ``pose``.

        A ``config`` tank's footprint rectangle must lie inside the domain and keep
        :data:`~sim.free_space.TELEPORT_CLEARANCE_M` from every obstacle and from every
        other tank (robot ``ignore`` excepted); a point body (``config`` None) only has
        to lie inside the domain and keep that clearance from every obstacle.
        """
        self._free.check(pose, config, self._bodies, ignore=ignore)

    # -- sensing ------------------------------------------------------------------------------
    def scan(self, lidars: Sequence[Lidar], rng: np.random.Generator) -> list[Scan]:
        """Scan with every lidar in one batch; return one :class:`perception.Scan` each.

        Each beam is cast from just outside its own body's hull (from the sensor itself on
        a point body) to the nearer of its maximum range and the domain wall. Obstacles
        and the chassis of the other tanks block beams; point bodies block nothing.

        Random draws follow :mod:`sim.beams` (jitter, then range noise, then dropout, each
        over all lidars in the order given). Each lidar is marked scanned at :attr:`time_s`.

        The scene casts every scan's rays from one set of scratch arrays (the returned
        scans hold copies): one thread scans a scene at a time, as one thread steps it.
        """
        if not lidars:
            return []
        t = self.time_s
        plan = self._plan
        if plan is None or not plan.matches(lidars):
            plan = self._plan = BeamPlan(lidars)
        poses = np.array([lid.sensor_pose(lid.tank.pose_tuple()) for lid in lidars])
        plan.draw(rng)
        starts, ends, d1, wall = plan.rays(poses, self.world.domain)
        f = self._fractions(plan, poses, starts, ends, d1)
        measured = plan.ranges(f, d1, wall)
        scans = []
        for lidar, pose, (lo, hi) in zip(lidars, poses, plan.bounds):
            scans.append(lidar.make_scan(measured[lo:hi], pose, t))
            lidar.mark_scanned(t)
        return scans

    @abstractmethod
    def _fractions(self, plan: BeamPlan, poses: np.ndarray, starts: np.ndarray,
                   ends: np.ndarray, d1: np.ndarray) -> np.ndarray:
        """Hit fraction of each beam segment, ``(N,)`` float64: the share of the segment
        travelled to its first hit, exactly 1.0 where it hit nothing.

        Parameters
        ----------
        plan : the beam plan of the scan (its directions and scratch)
        poses : (k, 3) float64, sensor ``(x, y, yaw)`` per lidar
        starts, ends : (N, 3) float64, metres, the beam segments
        d1 : (N,) float64, metres, distance of each segment's end from its sensor
        """

    def raycast(self, origin: np.ndarray, angles: np.ndarray, max_range_m: float = 20.0,
                height_m: float | None = None) -> np.ndarray:
        """Exact-geometry ranges from ``origin`` through this scene's bodies (tanks included).

        Parameters
        ----------
        origin : (2,) float64, metres
        angles : (n,) float64, world-frame radians
        max_range_m : float
        height_m : float, optional
            Height of the horizontal rays (tanks whose chassis span it block them);
            default half the obstacle height.

        Returns
        -------
        (n,) float64, metres; inf where nothing is hit within ``max_range_m``
        """
        o = np.asarray(origin, dtype=float).reshape(2)
        a = np.asarray(angles, dtype=float).reshape(-1)
        z = self.config.obstacle_height_m / 2 if height_m is None else height_m
        return self._raycast(o, a, float(max_range_m), float(z))

    @abstractmethod
    def _raycast(self, origin: np.ndarray, angles: np.ndarray, max_range_m: float,
                 height_m: float) -> np.ndarray:
        """:meth:`raycast` with checked arguments: origin ``(2,)``, angles ``(n,)``."""
