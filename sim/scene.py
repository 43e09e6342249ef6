"""A pybullet world built from a :class:`worlds.World`: static geometry, tanks, clock, scans."""

from __future__ import annotations

import logging
import weakref

import numpy as np

from sim._quiet_import import import_pybullet
from sim.beams import BeamPlan
from sim.contacts import ContactMonitor
from sim.free_space import TELEPORT_CLEARANCE_M
from sim.gui import check_gui
from sim.raybatch import ray_fractions, wall_distance
from sim.scene_base import SceneBase
from sim.scene_config import SceneConfig
from sim.statics import StaticBodies, build_statics
from sim.tank import Tank
from sim.tank_config import TankConfig
from worlds import Pose2, World

p = import_pybullet()  # pybullet, its import-time banner dropped

log = logging.getLogger(__name__)

__all__ = ["TELEPORT_CLEARANCE_M", "Scene", "check_gui"]


def _disconnect(client: int) -> None:
    if p.getConnectionInfo(physicsClientId=client)["isConnected"]:
        p.disconnect(physicsClientId=client)


class Scene(SceneBase):
    """One pybullet DIRECT client (GUI when ``gui=True``) holding one world.

    Several scenes may live side by side in one process; every pybullet call names this
    scene's :attr:`client_id`. Use as a context manager or call :meth:`close`. The clock,
    the bodies, the teleport test and the scan's steps are those of
    :class:`~sim.scene_base.SceneBase`; here the beams are cast by pybullet's batched ray
    test and tanks are pybullet bodies with dynamics. Point bodies
    (:meth:`~sim.scene_base.SceneBase.add_point`) are not in pybullet at all.

    Parameters
    ----------
    world : worlds.World
    config : SceneConfig, optional
    gui : bool
        Open the pybullet GUI instead of a headless DIRECT client.
    dynamics : bool
        Step pybullet's dynamics with the clock (default). ``False``: :meth:`step` only
        advances the clock, for bodies moved by :class:`sim.kinematic.KinematicFleet`
        (which sets them where they are before each scan).
    """

    def __init__(self, world: World, config: SceneConfig | None = None, *, gui: bool = False,
                 dynamics: bool = True) -> None:
        super().__init__(world, config)
        self.dynamics = bool(dynamics)
        if gui:
            check_gui()
        self._client = p.connect(p.GUI if gui else p.DIRECT)
        if self._client < 0:
            if gui:
                raise ValueError("pybullet could not open its GUI window (it allows one GUI client "
                                 "per process)")
            raise RuntimeError("pybullet could not open a physics client")
        self._closed = False
        # A scene dropped without close() still frees its client when collected.
        self._finalizer = weakref.finalize(self, _disconnect, self._client)
        try:
            c = self._client
            p.resetSimulation(physicsClientId=c)
            p.setPhysicsEngineParameter(
                fixedTimeStep=self.config.dt_s,
                numSolverIterations=self.config.solver_iterations,
                deterministicOverlappingPairs=1,
                numSubSteps=0,
                enableConeFriction=int(self.config.cone_friction),
                physicsClientId=c,
            )
            p.setGravity(0.0, 0.0, -self.config.gravity_mps2, physicsClientId=c)
            self.statics: StaticBodies = build_statics(c, world, self.config)
        except Exception:
            self.close()
            raise
        #: A :class:`sim.contacts.ContactMonitor` sampled after each step, or None.
        self.contacts: ContactMonitor | None = None
        self._brakes: dict[int, int] = {}

    # -- lifetime -----------------------------------------------------------------------------
    @property
    def client_id(self) -> int:
        return self._client

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            self._finalizer()

    # -- clock --------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` fixed steps (only the clock without dynamics)."""
        self._check_steps(n)
        if not self.dynamics:
            self._tick += n
            return
        for _ in range(n):
            p.stepSimulation(physicsClientId=self._client)
            self._tick += 1
            if self.contacts is not None:
                self.contacts.step(self._tick, self._tick * self._dt)
            if self._brakes:
                self._engage_due_brakes()

    def _schedule_brake(self, tank: Tank) -> None:
        from sim.tank import BRAKE_DELAY_S

        self._brakes[tank.index] = self._tick + max(1, round(BRAKE_DELAY_S / self.dt_s))

    def _cancel_brake(self, tank: Tank) -> None:
        self._brakes.pop(tank.index, None)

    def _engage_due_brakes(self) -> None:
        due = [i for i, t in self._brakes.items() if t <= self._tick]
        for i in due:
            del self._brakes[i]
            self._bodies[i].engage_brake()

    # -- robots -------------------------------------------------------------------------------
    def add_tank(self, pose: Pose2, config: TankConfig | None = None) -> Tank:
        return super().add_tank(pose, config)

    def _new_tank(self, index: int, pose: Pose2, config: TankConfig) -> Tank:
        return Tank(self, index, pose, config)

    # -- sensing ------------------------------------------------------------------------------
    def _fractions(self, plan: BeamPlan, poses: np.ndarray, starts: np.ndarray,
                   ends: np.ndarray, d1: np.ndarray) -> np.ndarray:
        """pybullet's batched ray test of the segments (robots' chassis and obstacles)."""
        return ray_fractions(self._client, starts, ends, threads=self.config.ray_threads,
                             out=plan.fractions_buffer())

    def _raycast(self, origin: np.ndarray, angles: np.ndarray, max_range_m: float,
                 height_m: float) -> np.ndarray:
        """Rays from the origin to the nearer of the maximum range and the wall, pybullet's
        ray test (walls computed)."""
        o, a, z = origin, angles, height_m
        n = a.shape[0]
        u = np.column_stack((np.cos(a), np.sin(a)))
        wall = wall_distance(np.full(n, o[0]), np.full(n, o[1]), u[:, 0], u[:, 1], self.world.domain)
        d1 = np.maximum(np.minimum(wall, max_range_m), 1e-6)
        s = np.empty((n, 3))
        s[:, 0], s[:, 1], s[:, 2] = o[0], o[1], z
        e = s.copy()
        e[:, :2] += d1[:, None] * u
        f = ray_fractions(self._client, s, e, threads=self.config.ray_threads)
        return np.where(f < 1.0, f * d1, np.where(wall <= max_range_m, wall, np.inf))
