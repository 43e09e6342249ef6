"""The simulator side of the testbed: scenes from a world, tank and point bodies, LIDAR, clock.

This is the only package that imports :mod:`pybullet`, and only where a name needs it:
``import sim`` loads nothing heavy, and each name below is imported on first use, so that a
run on the planar scene never loads pybullet (``sim.PlanarScene`` and everything it uses
are pybullet-free; ``sim.Scene`` and ``sim.Tank`` load it).

=================================  ======================================================
name                               what it is
=================================  ======================================================
``Scene(world, config, gui)``      one pybullet client: ground, domain walls, obstacle
                                   prisms at true geometry; clock (``step``, ``time_s``);
                                   tanks; ``scan(lidars, rng)`` in one batched ray test
``PlanarScene(world, config)``     the same interface without pybullet or dynamics: beams
                                   cast on the exact 2-D caster of ``worlds``, the robots'
                                   chassis as moving obstacles; for teleport motion
``SceneConfig``                    physics rate, solver, obstacle height, circle
                                   tessellation
``Tank`` / ``TankConfig``          tracked differential-drive body (pybullet);
                                   ``set_track_speeds``, ``state() -> TankState``,
                                   ``teleport(pose)``
``PlanarTank`` / ``PointBody``     a planar scene's tank; a point observer with no hull
                                   (``scene.add_point(pose)``, either scene)
``TankState``                      planar state of any body (x, y, yaw, v, omega, t_s)
``TeleportError``                  a refused teleport (``ValueError``), naming pose and
                                   obstacle
``Lidar`` / ``LidarConfig``        planar ray-cast range sensor; presets ``ideal``,
                                   ``rplidar``, ``limited``; ``due(t_s)`` for its rate
``WaypointController``             turn in place, drive with heading correction, safety
                                   stop, stuck detector; ``ControllerStatus``,
                                   ``ControllerConfig``
``Motion``                         ``PHYSICS``, ``TELEPORT`` or ``KINEMATIC``
``KinematicFleet``                 kinematic motion of a scene's bodies: turn and drive
                                   at the tank's limits, no dynamics, collisions checked
                                   geometrically; one compiled call a tick
``check_gui()``                    whether the pybullet GUI can open here
=================================  ======================================================

Determinism: a fixed time step, a fixed solver iteration count and
``deterministicOverlappingPairs=1`` make two scenes fed the same world, commands and seeded
generator bit-identical, tick by tick; the planar scene has no state but the bodies' poses.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from sim.bodies import PlanarTank, PointBody
    from sim.body_state import TankState
    from sim.controller import ControllerConfig, ControllerStatus, WaypointController
    from sim.errors import TeleportError
    from sim.gui import check_gui
    from sim.kinematic import KinematicFleet
    from sim.lidar import Lidar
    from sim.lidar_config import LidarConfig
    from sim.motion import Motion
    from sim.planar import PlanarScene
    from sim.scene import Scene
    from sim.scene_config import SceneConfig
    from sim.tank import Tank
    from sim.tank_config import TankConfig

#: Where each public name lives (imported on first use: see the module docstring).
_HOMES = {
    "ControllerConfig": "sim.controller",
    "ControllerStatus": "sim.controller",
    "WaypointController": "sim.controller",
    "TeleportError": "sim.errors",
    "Lidar": "sim.lidar",
    "LidarConfig": "sim.lidar_config",
    "Motion": "sim.motion",
    "PlanarScene": "sim.planar",
    "PlanarTank": "sim.bodies",
    "PointBody": "sim.bodies",
    "Scene": "sim.scene",
    "SceneConfig": "sim.scene_config",
    "Tank": "sim.tank",
    "TankConfig": "sim.tank_config",
    "TankState": "sim.body_state",
    "check_gui": "sim.gui",
    "KinematicFleet": "sim.kinematic",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'sim' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
