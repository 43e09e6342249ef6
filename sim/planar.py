"""A scene without pybullet: LIDAR on the exact 2-D ray caster of ``worlds``.

The worlds are vertical prisms (every obstacle stands from the ground to above any scan
plane), so a horizontal scan through them is exactly a planar ray cast against their
footprints: :class:`PlanarScene` casts each beam on the world's true outlines
(:func:`worlds.ray_kernels.fan_cast`; circles analytic) and on the footprint rectangles of
the tanks whose chassis span the beam's scan plane, a beam never meeting its own body.
Everything else of a scan (beam layout, random draws and their order, hull exits, domain
walls, noise model) is :class:`~sim.scene_base.SceneBase`'s, shared with the pybullet
:class:`sim.scene.Scene`, so that a seeded scan of either reads the same to within the
pybullet scene's own errors: its tessellation of circles (0.1 mm) and its ray test of a
chassis box (measured: up to about 1 mm normal to the face, so 1 mm x tan(incidence)
along a beam). The planar cast is exact to round-off.

There are no dynamics: bodies are where they were put (:class:`sim.bodies.PlanarTank`,
:class:`sim.bodies.PointBody`) and :meth:`PlanarScene.step` only advances the clock. It is
the scene of teleport motion.

Importing this module does not import pybullet.

Usage::

    with PlanarScene(world) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0), TankConfig())
        eye = scene.add_point(Pose2(1.0, 0.5, 0.0))
        lidars = [Lidar(tank, LidarConfig.preset("rplidar")), Lidar(eye, LidarConfig.preset("ideal"))]
        scene.step(24)
        scans = scene.scan(lidars, rng)
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point

from sim.beam_kernels import JITTER_CLIP
from sim.beams import BeamPlan
from sim.bodies import PlanarTank
from sim.planar_kernels import planar_fractions, robot_edges
from sim.scene_base import SceneBase
from sim.scene_config import SceneConfig
from sim.tank_config import TankConfig
from worlds import Obstacle, ObstacleKind, Pose2, RayCaster, World, ray_caster


class PlanarScene(SceneBase):
    """A world, its bodies and a clock, scanned on the exact planar caster (no pybullet).

    The interface of :class:`sim.scene.Scene` that the run loop uses: ``step(n)``,
    ``time_s``, ``dt_s``, ``tick``, ``add_tank(pose, config)``, ``add_point(pose)``,
    ``check_free``, ``scan(lidars, rng)``, ``raycast``, ``close()``, context manager.

    Parameters
    ----------
    world : worlds.World
    config : SceneConfig, optional
        Only ``physics_rate_hz`` (the clock's step) and ``obstacle_height_m`` (the LIDAR's
        scan plane must lie below it) matter here.
    """

    def __init__(self, world: World, config: SceneConfig | None = None) -> None:
        super().__init__(world, config)
        caster = ray_caster(world)
        m = caster.n_obstacle_edges  # the domain walls are computed, never cast
        self._world_edges = (caster.p[:m], caster.q[:m], caster.d[:m], caster.chained[:m],
                             caster.edge_on[:m], caster.circles)
        self._fan: _FanScratch | None = None

    def close(self) -> None:
        """Nothing to free (the scene holds only Python objects); kept for the interface."""

    def step(self, n: int = 1) -> None:
        """Advance the clock by ``n`` steps of :attr:`dt_s` (nothing moves by itself)."""
        self._check_steps(n)
        self._tick += n

    def add_tank(self, pose: Pose2, config: TankConfig | None = None) -> PlanarTank:
        return super().add_tank(pose, config)

    def _new_tank(self, index: int, pose: Pose2, config: TankConfig) -> PlanarTank:
        return PlanarTank(self, index, pose, config)

    # -- sensing ------------------------------------------------------------------------------
    def _robots(self) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
        """The bodies with a hull: their indices, poses ``(R, 3)``, half extents ``(R, 2)``
        and chassis height spans ``(R, 2)`` (metres)."""
        hulls = [b for b in self._bodies if b.half_extents is not None]
        poses = np.array([b.pose_tuple() for b in hulls], dtype=float).reshape(-1, 3)
        half = np.array([b.half_extents for b in hulls], dtype=float).reshape(-1, 2)
        zspan = np.array([(b.config.ground_clearance_m, b.config.ground_clearance_m + b.config.height_m)
                          for b in hulls], dtype=float).reshape(-1, 2)
        return [b.index for b in hulls], poses, half, zspan

    def _fractions(self, plan: BeamPlan, poses: np.ndarray, starts: np.ndarray,
                   ends: np.ndarray, d1: np.ndarray) -> np.ndarray:
        """The exact planar cast of the segments against obstacles and other robots."""
        fan = self._fan
        if fan is None or fan.plan is not plan:
            fan = self._fan = _FanScratch(plan)
        index, robots, half, zspan = self._robots()
        fan.fit_robots(len(index))
        robot_edges(robots, half, fan.rp, fan.rq, fan.rd, fan.rchained)
        slot = {body: k for k, body in enumerate(index)}
        owner = np.array([slot.get(lid.tank.index, -1) for lid in plan.lidars], dtype=np.int64)
        wp, wq, wd, wchained, won, circles = self._world_edges
        out = plan.fractions_buffer()
        planar_fractions(plan.offsets, poses, plan.angles, fan.reach, fan.far, plan.height, owner,
                         starts, plan.directions, plan.start, d1, wp, wq, wd, wchained, won,
                         circles, robots, zspan, fan.rp, fan.rq, fan.rd, fan.rchained, fan.ron,
                         fan.order, fan.tmax, fan.best, out)
        return out

    def _raycast(self, origin: np.ndarray, angles: np.ndarray, max_range_m: float,
                 height_m: float) -> np.ndarray:
        """The world's exact cast, and another on the chassis that span the rays' height."""
        o, a, z = origin, angles, height_m
        out = ray_caster(self.world).cast(o, a, max_range_m)
        inside = Point(o[0], o[1])
        # a chassis the origin lies in is passed out of unseen, as in a scan
        boxes = tuple(Obstacle(f"robot {b.index}", ObstacleKind.BOX, fp) for b in self._bodies
                      if b.blocks_at(z) and not (fp := b.footprint()).contains(inside))
        if boxes:
            mates = World(name="robots", domain=self.world.domain, obstacles=boxes, starts=())
            np.minimum(out, RayCaster(mates).cast(o, a, max_range_m), out=out)
        return out


class _FanScratch:
    """Per-plan constants and scratch arrays of :meth:`PlanarScene._fractions`."""

    def __init__(self, plan: BeamPlan) -> None:
        self.plan = plan
        self.reach = JITTER_CLIP * plan.jitter
        # The farthest a beam's segment reaches from its sensor: its maximum range, or just
        # past its start where the start lies beyond that.
        starts_max = np.array([plan.start[lo:hi].max(initial=0.0) for lo, hi in plan.bounds])
        self.far = np.maximum(plan.max_range, starts_max + 1e-6)
        self.order = np.empty(plan.n, dtype=np.int64)
        self.tmax = np.empty(plan.n)
        self.best = np.empty(plan.n)
        self.fit_robots(0)

    def fit_robots(self, count: int) -> None:
        """Make the robot-edge scratch hold ``count`` rectangles."""
        if getattr(self, "_count", -1) == count:
            return
        self._count = count
        n = 4 * count
        self.rp, self.rq, self.rd = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
        self.rchained = np.empty(n, dtype=bool)
        self.ron = np.empty(n, dtype=bool)
