"""World files, their loader and validator, the paper's world library, generators and the
exact 2-D ray caster over true geometry.

- :func:`load_world` (a library name such as ``"fig7"`` or a path), :func:`parse_world`,
  :func:`check_world_file`, :func:`library_names`; problems raise :class:`WorldError`
  with ``"file:line: key: problem"`` lines (format: :mod:`worlds.loader`,
  :mod:`worlds.obstacle_specs`).
- :func:`raycast` / :class:`RayCaster`: what an ideal planar range sensor reads.
- :func:`occupancy_grid`: the true obstacles rasterised (for metrics and comparisons).
- :func:`random_world`, :func:`fig5_world`: generated worlds of star-shaped blobs.
- :mod:`worlds.draw`: matplotlib drawing (``render_png``).
"""

from worlds.errors import WorldError
from worlds.generate import fig5_world, random_world
from worlds.loader import check_world_file, library_names, load_world, parse_world
from worlds.model import DEFAULT_ORIGIN, Obstacle, ObstacleKind, Pose2, World
from worlds.raster import occupancy_grid
from worlds.raycast import RayCaster, ray_caster, raycast

__all__ = [
    "DEFAULT_ORIGIN",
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
    "occupancy_grid",
    "parse_world",
    "random_world",
    "ray_caster",
    "raycast",
]
