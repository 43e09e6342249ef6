"""The pybullet side of the testbed: scene from a world, tank bodies, LIDAR, clock.

This is the only package that imports :mod:`pybullet`.

=============================  ==========================================================
name                           what it is
=============================  ==========================================================
``Scene(world, config, gui)``  one pybullet client: ground, domain walls, obstacle prisms
                               at true geometry; clock (``step``, ``time_s``); tanks;
                               ``scan(lidars, rng)`` in one batched ray test
``SceneConfig``                physics rate, solver, obstacle height, circle tessellation
``Tank`` / ``TankConfig``      tracked differential-drive body; ``set_track_speeds``,
                               ``state() -> TankState``, ``teleport(pose)``
``TeleportError``              a refused teleport (``ValueError``), naming pose and obstacle
``Lidar`` / ``LidarConfig``    planar ray-cast range sensor; presets ``ideal``, ``rplidar``,
                               ``limited``; ``due(t_s)`` for its rate
``WaypointController``         turn in place, drive with heading correction, safety stop,
                               stuck detector; ``ControllerStatus``, ``ControllerConfig``
``Motion``                     ``PHYSICS`` or ``TELEPORT``
=============================  ==========================================================

Determinism: a fixed time step, a fixed solver iteration count and
``deterministicOverlappingPairs=1`` make two scenes fed the same world, commands and seeded
generator bit-identical, tick by tick.
"""

from sim._quiet_import import import_pybullet

import_pybullet()  # before any module below does `import pybullet`

from sim.controller import ControllerConfig, ControllerStatus, WaypointController
from sim.errors import TeleportError
from sim.lidar import Lidar
from sim.lidar_config import LidarConfig
from sim.motion import Motion
from sim.scene import Scene, check_gui
from sim.scene_config import SceneConfig
from sim.tank import Tank, TankState
from sim.tank_config import TankConfig

__all__ = [
    "ControllerConfig",
    "ControllerStatus",
    "Lidar",
    "LidarConfig",
    "Motion",
    "Scene",
    "SceneConfig",
    "Tank",
    "TankConfig",
    "TankState",
    "TeleportError",
    "WaypointController",
    "check_gui",
]
