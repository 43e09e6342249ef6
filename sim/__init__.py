"""The pybullet side of the testbed: scene from a world, tank bodies, LIDAR, clock.

This is the only package that imports :mod:`pybullet`.
"""

from sim.controller import ControllerConfig, ControllerStatus, WaypointController
from sim.errors import TeleportError
from sim.lidar import Lidar
from sim.lidar_config import LidarConfig
from sim.motion import Motion
from sim.scene import Scene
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
]
