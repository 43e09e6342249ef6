"""The teleport test every scene applies: does a body fit at a pose? (no pybullet here)

A tank's footprint rectangle must lie inside the domain and keep
:data:`TELEPORT_CLEARANCE_M` from every obstacle and from every other tank. A point body
(the paper's observer, no hull) only has to lie inside the domain and keep that clearance
from every obstacle: it collides with no robot and no robot with it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Protocol

import shapely
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from sim.errors import TeleportError
from sim.meshes import box_footprint
from sim.tank_config import TankConfig
from worlds import Pose2, World

#: Teleported footprints must keep this clearance (m) from obstacles: it covers the
#: tessellation of circles and float round-off.
TELEPORT_CLEARANCE_M = 1e-3


class Placed(Protocol):
    """What the test reads of the other bodies of a scene."""

    index: int
    collides: bool
    footprint_radius_m: float

    def pose_tuple(self) -> tuple[float, float, float]: ...

    def footprint(self) -> BaseGeometry: ...


def body_footprint(pose: Pose2, config: TankConfig | None) -> BaseGeometry:
    """The footprint (metres, world frame) of a ``config`` tank at ``pose``; the point
    itself for a point body (``config`` None)."""
    if config is None:
        return Point(pose.x, pose.y)
    return box_footprint(pose.x, pose.y, pose.yaw, config.length_m, config.width_m)


class FreeSpace:
    """The static part of the test for one world: the domain shrunk by the clearance and a
    search tree of the obstacles.

    Parameters
    ----------
    world : worlds.World
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self._tree = shapely.STRtree([o.geometry for o in world.obstacles])
        self._inner = world.domain_polygon().buffer(-TELEPORT_CLEARANCE_M, join_style="mitre")

    def check(self, pose: Pose2, config: TankConfig | None, bodies: Iterable[Placed], *,
              ignore: int | None) -> None:
        """Raise :class:`TeleportError` unless a body fits at ``pose``.

        Parameters
        ----------
        pose : worlds.Pose2
        config : sim.TankConfig or None
            The tank's dimensions; None for a point body.
        bodies : the scene's bodies
            Checked for overlap (tanks only), body ``ignore`` (the one being moved)
            excepted.

        Raises
        ------
        sim.TeleportError
            Naming the pose and what is in the way: ``"domain boundary"``, the obstacle's
            name, or ``"robot <i>"``.
        """
        fp = body_footprint(pose, config)
        what = "footprint" if config is not None else "point"
        meets = ("footprint overlaps" if config is not None
                 else f"point lies within {1e3 * TELEPORT_CLEARANCE_M:g} mm of")
        where = f"pose (x={pose.x:.3f} m, y={pose.y:.3f} m, yaw={math.degrees(pose.yaw):.1f} deg)"
        if not self._inner.contains(fp):
            raise TeleportError(
                f"{where} is not free: the {what} leaves the domain {self.world.domain}",
                pose=pose, obstacle="domain boundary",
            )
        hits = self._tree.query(fp, predicate="dwithin", distance=TELEPORT_CLEARANCE_M)
        if len(hits):
            ob = self.world.obstacles[int(min(hits))]
            raise TeleportError(
                f"{where} is not free: the {meets} obstacle {ob.name!r}"
                + (f" (line {ob.line})" if ob.line else ""),
                pose=pose, obstacle=ob.name,
            )
        if config is None:
            return
        reach = config.footprint_radius_m + TELEPORT_CLEARANCE_M
        for other in bodies:
            if other.index == ignore or not other.collides:
                continue
            x, y, _ = other.pose_tuple()
            # rectangles farther apart than their circumscribed circles cannot touch
            if math.hypot(x - pose.x, y - pose.y) > reach + other.footprint_radius_m:
                continue
            if other.footprint().distance(fp) <= TELEPORT_CLEARANCE_M:
                raise TeleportError(
                    f"{where} is not free: the footprint overlaps robot {other.index}",
                    pose=pose, obstacle=f"robot {other.index}",
                )
