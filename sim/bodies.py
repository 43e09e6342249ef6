"""Bodies whose pose is kept in Python: the planar scene's tanks and point observers.

Neither has dynamics: a body is where it was put (at its creation or its last
:meth:`~PlacedBody.teleport`) and reads speed 0. Both offer what the run loop and the
LIDAR read of a pybullet :class:`sim.tank.Tank` (``index``, ``scene``, ``state()``,
``pose_tuple()``, ``teleport(pose)``, ``footprint()``) plus the hull facts a scan needs:

==================  =======================================  ===========================
attribute           :class:`PlanarTank`                      :class:`PointBody`
==================  =======================================  ===========================
``config``          its :class:`~sim.tank_config.TankConfig`  ``None``
``half_extents``    ``(length / 2, width / 2)``, metres       ``None``: no hull
``collides``        ``True``: other tanks keep clear of it    ``False``
``footprint()``     the chassis rectangle                     the point
``blocks_at(h)``    whether the chassis spans height ``h``    ``False``: beams pass
==================  =======================================  ===========================

A :class:`PointBody` works in both scenes (:meth:`sim.scene.Scene.add_point`,
:meth:`sim.planar.PlanarScene.add_point`): it is the paper's observer, a point with a
safety buffer that is the planner's business; the scene only keeps it out of obstacles.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

from shapely.geometry import Point, Polygon

from sim.body_state import TankState, wrap
from sim.meshes import box_footprint
from sim.tank_config import TankConfig
from worlds import Pose2

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry


class PlacedBody(ABC):
    """A body at a pose held in Python; see the module docstring.

    Parameters
    ----------
    scene : the scene that made it (its ``check_free(pose, config, ignore=...)`` and
        ``time_s`` are used)
    index : int
        Robot index in the scene (``"robot <index>"`` in teleport refusals).
    pose : worlds.Pose2
        Where it starts (already checked free by the scene).
    """

    config: TankConfig | None = None
    half_extents: tuple[float, float] | None = None
    collides = False
    footprint_radius_m = 0.0

    def __init__(self, scene: Any, index: int, pose: Pose2) -> None:
        self._scene = scene
        self.index = index
        self._pose = (float(pose.x), float(pose.y), wrap(float(pose.yaw)))

    @property
    def scene(self) -> Any:
        """The scene this body lives in."""
        return self._scene

    def pose_tuple(self) -> tuple[float, float, float]:
        """``(x, y, yaw)``: metres, metres, radians in [-pi, pi)."""
        return self._pose

    def state(self) -> TankState:
        """The current :class:`~sim.body_state.TankState` (at rest: ``v = omega = 0``)."""
        x, y, yaw = self._pose
        return TankState(x, y, yaw, 0.0, 0.0, self._scene.time_s)

    def teleport(self, pose: Pose2) -> None:
        """Set the body at ``pose`` after checking it is free.

        A teleport to the pose the body is at costs nothing and always succeeds: the scene
        refused every move that would have brought another body into it.

        Raises
        ------
        sim.TeleportError
            When the body does not fit at ``pose``; the message names the pose and what is
            in the way.
        """
        new = (float(pose.x), float(pose.y), wrap(float(pose.yaw)))
        if new == self._pose:
            return
        self._scene.check_free(pose, self.config, ignore=self.index)
        self._pose = new

    def place(self, x: float, y: float, yaw: float) -> None:
        """Set the body at ``(x, y, yaw)`` unchecked: for a mover that has checked the way
        itself (:class:`sim.kinematic.KinematicFleet`); ``yaw`` in [-pi, pi)."""
        self._pose = (x, y, yaw)

    @abstractmethod
    def footprint(self, pose: Pose2 | None = None) -> BaseGeometry:
        """The body's outline (metres, world frame) at ``pose`` or where it is."""

    def blocks_at(self, height_m: float) -> bool:
        """Whether the body stops a horizontal beam at ``height_m`` metres."""
        return False


class PlanarTank(PlacedBody):
    """A tank's chassis box in the planar scene: it blocks beams between its ground
    clearance and its top, and other tanks keep clear of its footprint.

    Create it with :meth:`sim.planar.PlanarScene.add_tank`.
    """

    collides = True

    def __init__(self, scene: Any, index: int, pose: Pose2, config: TankConfig) -> None:
        super().__init__(scene, index, pose)
        self.config = config
        self.half_extents = (config.length_m / 2, config.width_m / 2)
        self.footprint_radius_m = config.footprint_radius_m

    def footprint(self, pose: Pose2 | None = None) -> Polygon:
        x, y, yaw = (pose.x, pose.y, pose.yaw) if pose is not None else self._pose
        return box_footprint(x, y, yaw, self.config.length_m, self.config.width_m)

    def blocks_at(self, height_m: float) -> bool:
        c = self.config
        return c.ground_clearance_m <= height_m <= c.ground_clearance_m + c.height_m


class PointBody(PlacedBody):
    """A point observer with no hull: it blocks no beam and collides with no robot.

    Create it with ``scene.add_point(pose)`` in either scene.
    """

    def footprint(self, pose: Pose2 | None = None) -> Point:
        x, y = (pose.x, pose.y) if pose is not None else self._pose[:2]
        return Point(x, y)
