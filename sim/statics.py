"""The static bodies of a scene: ground, domain walls and obstacle prisms."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import shapely

from sim import meshes
from sim._quiet_import import import_pybullet
from sim.raybatch import GROUP_GROUND, GROUP_SOLID, GROUP_WALLS, MASK_ALL, MASK_UNSEEN
from sim.scene_config import SceneConfig
from worlds import ObstacleKind, World

p = import_pybullet()  # pybullet, its import-time banner dropped

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StaticBodies:
    """pybullet body ids of a scene's static geometry (``obstacles[i]`` is the body of the
    world's obstacle ``i``)."""

    ground: int
    walls: int
    obstacles: tuple[int, ...]


def obstacle_footprints(world: World, tolerance_m: float) -> list[shapely.Geometry]:
    """The footprint each obstacle is extruded from: its polygon, or the balanced
    polygon of a circle (see :mod:`sim.meshes`)."""
    out = []
    for ob in world.obstacles:
        if ob.circle is not None:
            cx, cy, r = ob.circle
            out.append(meshes.circle_polygon(cx, cy, r, tolerance_m))
        elif ob.kind is ObstacleKind.CIRCLE:
            raise ValueError(f"obstacle {ob.name!r} (line {ob.line}) is a circle without (cx, cy, r)")
        else:
            out.append(ob.geometry)
    return out


def _mesh_body(client: int, vertices: np.ndarray, indices: np.ndarray, group: int = GROUP_SOLID,
               mask: int = MASK_ALL) -> int:
    shape = p.createCollisionShape(
        p.GEOM_MESH, vertices=vertices.tolist(), indices=indices.tolist(),
        flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=client,
    )
    if shape < 0:
        raise RuntimeError(f"pybullet refused a mesh of {len(vertices)} vertices")
    body = p.createMultiBody(0.0, shape, physicsClientId=client)
    p.setCollisionFilterGroupMask(body, -1, group, mask, physicsClientId=client)
    return body


def build_statics(client: int, world: World, config: SceneConfig) -> StaticBodies:
    """Create ground, domain walls and obstacles in ``client``.

    The ground is an infinite plane at z = 0 in :data:`GROUP_GROUND` (beams ignore it). The
    domain walls are one concave mesh of four boxes whose inner faces lie on the domain
    rectangle, in :data:`GROUP_WALLS`: robots collide with them, beams stop at them
    analytically. Each obstacle is one static concave mesh: its extruded prism, side walls
    only (open). Meshes ray-cast far faster than primitive cylinders; one body per obstacle
    rather than one merged mesh lets the broadphase drop the obstacles a beam's box misses
    and keeps each robot's contact pairs to the obstacles near it (measured on the
    benchmark scene: 0.88 x the ray-batch time of one merged mesh).

    ``StaticBodies.obstacles[i]`` is the body of ``world.obstacles[i]``.
    """
    plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    ground = p.createMultiBody(0.0, plane, physicsClientId=client)
    p.setCollisionFilterGroupMask(ground, -1, GROUP_GROUND, MASK_UNSEEN, physicsClientId=client)
    p.changeDynamics(ground, -1, lateralFriction=1.0, physicsClientId=client)

    h = config.obstacle_height_m
    xmin, ymin, xmax, ymax = world.domain
    t = config.wall_thickness_m
    frames = [
        shapely.box(xmin - t, ymin - t, xmin, ymax + t),
        shapely.box(xmax, ymin - t, xmax + t, ymax + t),
        shapely.box(xmin, ymin - t, xmax, ymin),
        shapely.box(xmin, ymax, xmax, ymax + t),
    ]
    walls = _mesh_body(client, *meshes.merge(meshes.prism(f, 0.0, h, caps=False) for f in frames),
                       group=GROUP_WALLS, mask=MASK_UNSEEN)

    bodies: list[int] = []
    for ob, fp in zip(world.obstacles, obstacle_footprints(world, config.circle_tolerance_m)):
        try:
            part = meshes.prism(fp, 0.0, h, caps=False)
        except ValueError as err:
            raise ValueError(f"obstacle {ob.name!r} (line {ob.line}): {err}") from None
        bodies.append(_mesh_body(client, *part))
    log.debug("scene %s: %d obstacle mesh bodies", world.name, len(bodies))
    return StaticBodies(ground=ground, walls=walls, obstacles=tuple(bodies))
