"""Where the robots start: the world's start poses, then seeded sites of a lattice.

The scene refuses a body whose footprint leaves the domain or comes within
:data:`sim.free_space.TELEPORT_CLEARANCE_M` of an obstacle or of another tank
(:class:`sim.free_space.FreeSpace`). Placement applies that same test, so that it never
hands the scene a pose the scene refuses, and it knows in advance how many robots a
world can hold:

1. The world's own starts come first, checked with the scene's test (a world file whose
   starts were checked for a smaller body than this one is refused here, naming the start).
2. The extra robots go to *sites*: the points of a hexagonal lattice over the domain,
   ``2 (r + c) + c`` apart (``r`` the body's radius, the circle about its centre that
   holds its footprint; ``c`` the scene's clearance), whose disc of radius ``r`` keeps
   ``2 c`` from the walls and from every obstacle, and ``c`` from the discs of the world's
   starts, in the room the body can reach from the world's first start
   (:func:`worlds.gaps.reachable_space`). A disc holds the footprint at every heading and
   two sites' discs never come within ``c`` of each other, so every site is free for a
   robot at any yaw, whichever other sites are taken.
3. A seeded draw picks the sites (a permutation of them) and each robot's yaw.

So a world holds ``len(starts) + len(sites)`` robots (:func:`capacity`): asking for more is
a usage error that says how many. The lattice is a choice: a random sequential placement
jams at about 55 % of the area a hexagonal packing fills, so it could not promise a count,
and the lattice sites are a deterministic set, the same for every seed. The figure is a
count of what this placement can do, not the densest packing there is.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

import worlds
from sim.free_space import TELEPORT_CLEARANCE_M, FreeSpace, body_footprint
from sim.tank_config import TankConfig
from worlds.gaps import reachable_space

#: Margin (m) by which a site's disc is kept farther from obstacles and other discs than
#: the scene's clearance alone: the lattice is computed in floating point.
SITE_MARGIN_M = TELEPORT_CLEARANCE_M


class _Placed:
    """A placed body as :meth:`sim.free_space.FreeSpace.check` reads one."""

    def __init__(self, index: int, pose: worlds.Pose2, config: TankConfig | None) -> None:
        self.index = index
        self.collides = config is not None
        self.footprint_radius_m = 0.0 if config is None else config.footprint_radius_m
        self._pose = pose
        self._config = config

    def pose_tuple(self) -> tuple[float, float, float]:
        return self._pose.x, self._pose.y, self._pose.yaw

    def footprint(self):
        return body_footprint(self._pose, self._config)


def site_spacing_m(radius_m: float) -> float:
    """Distance between neighbouring lattice sites for a body of radius ``radius_m``."""
    return 2.0 * (radius_m + TELEPORT_CLEARANCE_M) + SITE_MARGIN_M


def sites(world: worlds.World, radius_m: float) -> np.ndarray:
    """The free lattice sites of ``world`` for a body of radius ``radius_m`` (module doc).

    Returns
    -------
    (k, 2) float64, metres, in row order (south to north, west to east)
    """
    if not (math.isfinite(radius_m) and radius_m >= 0):
        raise ValueError(f"placement: body radius must be >= 0 m, got {radius_m!r}")
    s = site_spacing_m(radius_m)
    keep = radius_m + 2 * TELEPORT_CLEARANCE_M  # from walls and obstacles
    x0, y0, x1, y1 = world.domain
    x0, y0, x1, y1 = x0 + keep, y0 + keep, x1 - keep, y1 - keep
    if x1 < x0 or y1 < y0:
        return np.empty((0, 2))
    dy = s * math.sqrt(3.0) / 2.0
    rows = []
    for k, y in enumerate(np.arange(y0, y1 + 1e-12, dy)):
        xs = np.arange(x0 + (s / 2 if k % 2 else 0.0), x1 + 1e-12, s)
        rows.append(np.column_stack((xs, np.full(xs.shape, y))))
    pts = np.concatenate(rows) if rows else np.empty((0, 2))
    if not len(pts):
        return pts
    ok = np.ones(len(pts), dtype=bool)
    if world.obstacles:
        tree = shapely.STRtree([o.geometry for o in world.obstacles])
        hit, _ = tree.query(shapely.points(pts), predicate="dwithin", distance=keep)
        ok[hit] = False
    for start in world.starts:  # clear of the starts' discs by the clearance
        d = np.hypot(pts[:, 0] - start.x, pts[:, 1] - start.y)
        ok &= d > 2 * radius_m + 2 * TELEPORT_CLEARANCE_M + SITE_MARGIN_M
    room = reachable_space(world, max(radius_m, 1e-3))
    if not room.is_empty:  # the part the body can reach from start 0
        shapely.prepare(room)
        ok &= shapely.contains_xy(room, pts[:, 0], pts[:, 1])
    return pts[ok]


def capacity(world: worlds.World, radius_m: float) -> int:
    """How many robots of radius ``radius_m`` :func:`start_poses` can place in ``world``."""
    return len(world.starts) + len(sites(world, radius_m))


def start_poses(world: worlds.World, n: int, clearance_m: float, rng: np.random.Generator,
                *, body: TankConfig | None = TankConfig()) -> list[worlds.Pose2]:
    """``n`` start poses: the world's own starts first, then seeded lattice sites.

    Parameters
    ----------
    world : worlds.World
    n : int
        Robots to place (>= 1).
    clearance_m : float
        The body's radius, metres: its footprint lies in the disc of this radius (a tank's
        ``footprint_radius_m``, or a point observer's buffer).
    rng : numpy.random.Generator
        Draws which sites are taken, in which order, and the yaws.
    body : sim.TankConfig or None
        The footprint the scene will test (default the default tank); None for a point
        body. Its radius must not exceed ``clearance_m``.

    Raises
    ------
    ValueError
        When ``world`` cannot hold ``n`` of these robots (saying how many it can), or
        when one of its own starts is not free for this body.
    """
    if n < 1:
        raise ValueError(f"robots must be >= 1, got {n}")
    if body is not None and body.footprint_radius_m > clearance_m + 1e-12:
        raise ValueError(f"placement: clearance {clearance_m} m is smaller than the footprint "
                         f"radius {body.footprint_radius_m:.4f} m of the body")
    free = FreeSpace(world)
    placed: list[_Placed] = []
    for i, pose in enumerate(world.starts[:n]):
        try:
            free.check(pose, body, placed, ignore=None)
        except ValueError as exc:
            raise ValueError(f"world {world.name!r}: start {i} does not fit this robot: {exc}") from None
        placed.append(_Placed(i, pose, body))
    if len(placed) == n:
        return [p._pose for p in placed]
    candidates = sites(world, clearance_m)
    room = len(world.starts) + len(candidates)
    if n > room:
        raise ValueError(
            f"world {world.name!r} holds at most {room} robot(s) of {clearance_m:.3f} m radius "
            f"({len(world.starts)} start(s) and {len(candidates)} free site(s) "
            f"{site_spacing_m(clearance_m):.3f} m apart); asked for {n}")
    order = rng.permutation(len(candidates))[: n - len(placed)]
    yaws = rng.uniform(-math.pi, math.pi, size=len(order))
    for k, yaw in zip(order, yaws):
        x, y = candidates[k]
        pose = worlds.Pose2(float(x), float(y), float(yaw))
        free.check(pose, body, placed, ignore=None)  # the scene's own test: never fails here
        placed.append(_Placed(len(placed), pose, body))
    return [p._pose for p in placed]
