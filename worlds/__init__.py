"""World files, their loader and validator, the paper's world library, generators and the
exact 2-D ray caster over true geometry."""

from worlds.errors import WorldError
from worlds.generate import fig5_world, random_world
from worlds.loader import check_world_file, library_names, load_world, parse_world
from worlds.model import Obstacle, ObstacleKind, Pose2, World
from worlds.raycast import RayCaster, ray_caster, raycast

__all__ = [
    "Obstacle",
    "ObstacleKind",
    "Pose2",
    "RayCaster",
    "World",
    "WorldError",
    "check_world_file",
    "fig5_world",
    "library_names",
    "load_world",
    "parse_world",
    "random_world",
    "ray_caster",
    "raycast",
]
