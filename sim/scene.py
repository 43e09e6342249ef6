"""A pybullet world built from a :class:`worlds.World`: static geometry, tanks, clock, scans."""

from __future__ import annotations

import logging
import math
import os
import socket
import sys
import weakref
from collections.abc import Sequence

import numpy as np
import pybullet as p
import shapely

from perception import Scan
from sim.beams import BeamPlan
from sim.contacts import ContactMonitor
from sim.errors import TeleportError
from sim.lidar import Lidar
from sim.meshes import box_footprint
from sim.raybatch import ray_fractions, wall_distance
from sim.scene_config import SceneConfig
from sim.statics import StaticBodies, build_statics
from sim.tank import Tank
from sim.tank_config import TankConfig
from worlds import Pose2, World

log = logging.getLogger(__name__)

#: Teleported footprints must keep this clearance (m) from obstacles: it covers the
#: tessellation of circles and float round-off.
TELEPORT_CLEARANCE_M = 1e-3


def check_gui() -> None:
    """Raise ``ValueError`` when the pybullet GUI cannot open here.

    On Linux the GUI is an X11 window: when it finds no X server, pybullet's C code prints
    "cannot connect to X server" and ends the whole process, so the check comes first:
    ``DISPLAY`` must be set and its server must take a connection (the local socket of
    ``:N``, or TCP port 6000 + N of ``host:N``). A server that refuses the client later
    (its authorisation) is not caught here.
    """
    if not sys.platform.startswith("linux"):
        return
    display = os.environ.get("DISPLAY", "")
    if not display:
        raise ValueError("the pybullet GUI needs an X display and DISPLAY is not set "
                         "(run headless without --gui, or under xvfb-run)")
    reason = _x_server_unreachable(display)
    if reason:
        raise ValueError(f"the pybullet GUI cannot open: DISPLAY={display!r} {reason} "
                         "(run headless without --gui, or under xvfb-run)")


def _x_server_unreachable(display: str) -> str:
    """Why the X server of ``display`` (``[host]:N[.screen]``) takes no connection, or ""."""
    host, sep, rest = display.rpartition(":")
    number = rest.split(".", 1)[0]
    if not sep or not number.isdigit():
        return "is not of the form [host]:N"
    if host in ("", "unix"):
        path = f"/tmp/.X11-unix/X{number}"
        for address in (path, "\0" + path):  # the file socket, then Linux's abstract one
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
                try:
                    sock.connect(address)
                    return ""
                except OSError:
                    continue
        return f"has no X server listening ({path})"
    try:
        with socket.create_connection((host, 6000 + int(number)), timeout=2.0):
            return ""
    except OSError as exc:
        return f"has no X server that answers on {host}:{6000 + int(number)} ({exc.strerror or exc})"


def _disconnect(client: int) -> None:
    if p.getConnectionInfo(physicsClientId=client)["isConnected"]:
        p.disconnect(physicsClientId=client)


class Scene:
    """One pybullet DIRECT client (GUI when ``gui=True``) holding one world.

    Several scenes may live side by side in one process; every pybullet call names this
    scene's :attr:`client_id`. Use as a context manager or call :meth:`close`.

    Parameters
    ----------
    world : worlds.World
    config : SceneConfig, optional
    gui : bool
        Open the pybullet GUI instead of a headless DIRECT client.
    """

    def __init__(self, world: World, config: SceneConfig | None = None, *, gui: bool = False) -> None:
        self.world = world
        self._config = config or SceneConfig()
        self._dt = self._config.dt_s  # read every tick: once here, not through the property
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
        self._tick = 0
        #: A :class:`sim.contacts.ContactMonitor` sampled after each step, or None.
        self.contacts: ContactMonitor | None = None
        self._tanks: list[Tank] = []
        self._brakes: dict[int, int] = {}
        self._plan: BeamPlan | None = None
        geoms = [o.geometry for o in world.obstacles]
        self._tree = shapely.STRtree(geoms)
        self._domain = world.domain_polygon()
        self._inner = self._domain.buffer(-TELEPORT_CLEARANCE_M, join_style="mitre")

    # -- lifetime -----------------------------------------------------------------------------
    @property
    def client_id(self) -> int:
        return self._client

    def close(self) -> None:
        """Disconnect the pybullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            self._finalizer()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def config(self) -> SceneConfig:
        """The settings the scene was built with (fixed: the physics engine holds them)."""
        return self._config

    # -- clock --------------------------------------------------------------------------------
    @property
    def dt_s(self) -> float:
        return self._dt

    @property
    def tick(self) -> int:
        """Physics steps taken so far."""
        return self._tick

    @property
    def time_s(self) -> float:
        """Sim time, seconds: ``tick * dt_s`` (no accumulated round-off)."""
        return self._tick * self._dt

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` fixed steps."""
        if n < 0:
            raise ValueError(f"Scene.step: n must be >= 0, got {n}")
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
            self._tanks[i].engage_brake()

    # -- robots -------------------------------------------------------------------------------
    @property
    def tanks(self) -> tuple[Tank, ...]:
        return tuple(self._tanks)

    def add_tank(self, pose: Pose2, config: TankConfig | None = None) -> Tank:
        """Place a new tank at ``pose`` (checked free like a teleport) and return it."""
        config = config or TankConfig()
        self.check_free(pose, config, ignore=None)
        tank = Tank(self, len(self._tanks), pose, config)
        self._tanks.append(tank)
        return tank

    def check_free(self, pose: Pose2, config: TankConfig, *, ignore: int | None) -> None:
        """Raise :class:`TeleportError` unless a ``config`` body fits at ``pose``.

        The footprint rectangle must lie inside the domain and keep
        :data:`TELEPORT_CLEARANCE_M` from every obstacle and from every other robot (robot
        ``ignore`` excepted).
        """
        fp = box_footprint(pose.x, pose.y, pose.yaw, config.length_m, config.width_m)
        where = f"pose (x={pose.x:.3f} m, y={pose.y:.3f} m, yaw={math.degrees(pose.yaw):.1f} deg)"
        if not self._inner.contains(fp):
            raise TeleportError(
                f"{where} is not free: the footprint leaves the domain {self.world.domain}",
                pose=pose, obstacle="domain boundary",
            )
        hits = self._tree.query(fp, predicate="dwithin", distance=TELEPORT_CLEARANCE_M)
        if len(hits):
            ob = self.world.obstacles[int(min(hits))]
            raise TeleportError(
                f"{where} is not free: the footprint overlaps obstacle {ob.name!r}"
                + (f" (line {ob.line})" if ob.line else ""),
                pose=pose, obstacle=ob.name,
            )
        for other in self._tanks:
            if other.index == ignore:
                continue
            if other.footprint().distance(fp) <= TELEPORT_CLEARANCE_M:
                raise TeleportError(
                    f"{where} is not free: the footprint overlaps robot {other.index}",
                    pose=pose, obstacle=f"robot {other.index}",
                )

    # -- sensing ------------------------------------------------------------------------------
    def scan(self, lidars: Sequence[Lidar], rng: np.random.Generator) -> list[Scan]:
        """Scan with every lidar in one batched ray test; return one :class:`Scan` each.

        Each beam is cast from just outside its own tank's hull to the nearer of its
        maximum range and the domain wall (the walls are exact axis-aligned planes, so
        their range is computed, not ray-tested). Robots and obstacles block beams.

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
        f = ray_fractions(self._client, starts, ends, threads=self.config.ray_threads,
                          out=plan.fractions_buffer())
        measured = plan.ranges(f, d1, wall)
        scans = []
        for lidar, pose, (lo, hi) in zip(lidars, poses, plan.bounds):
            scans.append(lidar.make_scan(measured[lo:hi], pose, t))
            lidar.mark_scanned(t)
        return scans

    def raycast(self, origin: np.ndarray, angles: np.ndarray, max_range_m: float = 20.0,
                height_m: float | None = None) -> np.ndarray:
        """Exact-geometry ranges from ``origin`` through this scene's bodies (robots included).

        Parameters
        ----------
        origin : (2,) float64, metres
        angles : (n,) float64, world-frame radians
        max_range_m : float
        height_m : float, optional
            Height of the horizontal rays; default half the obstacle height.

        Returns
        -------
        (n,) float64, metres; inf where nothing is hit within ``max_range_m``
        """
        o = np.asarray(origin, dtype=float)
        a = np.asarray(angles, dtype=float)
        z = self.config.obstacle_height_m / 2 if height_m is None else height_m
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
