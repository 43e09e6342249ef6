"""Random worlds of star-shaped non-convex obstacles, and the paper's Fig. 5 world.

Each object is a star-shaped blob with one harmonic, ``r(t) = r0 (1 + c cos(k (t - a)))``
about its centre. Such a curve is convex exactly when ``c <= 1 / (1 + k^2)`` (the curvature
numerator ``r^2 + 2 r'^2 - r r''`` first vanishes at ``t - a = pi / k``), and for larger ``c``
it has ``k`` concave dents, so its boundary curvature changes sign ``2 k`` times. The
``nonconvexity`` knob ``s`` sets ``c = (1 + s) / (1 + k^2)``: ``s = 0`` is the convex limit,
``s = 0.9`` the deepest dent allowed (``c < 1`` keeps the radius positive for k = 1).

Objects are placed one by one at uniformly random centres and rotations, rejecting any that
comes closer than ``min_gap_m`` to a placed object or to a wall (exact polygon distances);
after too many rejections the layout starts over, and after too many layouts the request is
refused with a ValueError naming the numbers (the domain is too crowded).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Polygon

from worlds import shapes
from worlds.model import Obstacle, ObstacleKind, Pose2, World

FIG5_COUNT = 12
FIG5_SIZE_RANGE_M = (0.3, 0.45)
FIG5_NONCONVEXITY = 0.8
FIG5_LOBES = (1,)
FIG5_MIN_GAP_M = 0.35
FIG5_DOMAIN_M = (-2.0, -2.0, 2.0, 2.0)

_TRIES_PER_OBJECT = 400
_LAYOUTS = 50


def blob_coefficient(lobes: int, nonconvexity: float) -> float:
    """The harmonic amplitude ``c = (1 + s) / (1 + k^2)`` (see the module docstring)."""
    return (1.0 + nonconvexity) / (1.0 + lobes * lobes)


def random_blob(rng: np.random.Generator, size_m: float, lobes: int, nonconvexity: float) -> Polygon:
    """One blob centred at the origin with extent ``size_m`` (twice ``r0``) and a random
    rotation."""
    c = blob_coefficient(lobes, nonconvexity)
    r0 = 0.5 * size_m
    cos = [0.0] * lobes
    cos[lobes - 1] = r0 * c
    angle = float(rng.uniform(-math.pi, math.pi))
    return shapes.star_polygon(0.0, 0.0, r0, cos, [], angle)


def _place(rng, blobs: list[Polygon], domain, min_gap_m) -> list[Polygon] | None:
    """Place ``blobs`` (centred at their polar origin) one by one; None if one does not fit.

    Candidates come in batches; bounding circles settle most of them (clearly apart, or
    the exact test is needed against the few neighbours whose circles come close)."""
    x0, y0, x1, y1 = domain
    placed: list[Polygon] = []
    outer = np.empty((0, 3))  # bounding discs (x, y, r) of placed blobs
    inner = np.empty((0, 3))  # discs inside placed blobs
    batch = 32
    for blob in blobs:
        coords = np.asarray(blob.exterior.coords)
        radius = float(np.max(np.hypot(coords[:, 0], coords[:, 1])))
        # a disc inside the blob (about its centroid; any inner disc will do)
        centroid = blob.centroid
        core_xy = np.array([centroid.x, centroid.y])
        core_r = float(blob.exterior.distance(centroid)) if blob.contains(centroid) else 0.0
        bx0, by0, bx1, by1 = blob.bounds
        lo_x, hi_x = x0 + min_gap_m - bx0, x1 - min_gap_m - bx1
        lo_y, hi_y = y0 + min_gap_m - by0, y1 - min_gap_m - by1
        if lo_x > hi_x or lo_y > hi_y:
            return None
        chosen = None
        for _ in range(_TRIES_PER_OBJECT // batch):
            cand = np.column_stack([rng.uniform(lo_x, hi_x, batch), rng.uniform(lo_y, hi_y, batch)])
            # two discs inside the blobs closer than the gap: certainly too close
            cc = cand + core_xy
            d_in = np.hypot(cc[:, None, 0] - inner[None, :, 0], cc[:, None, 1] - inner[None, :, 1])
            hopeless = np.any(d_in < (core_r + inner[:, 2] + min_gap_m)[None, :], axis=1)
            # bounding discs farther apart than the gap: certainly fine
            d_out = np.hypot(cand[:, None, 0] - outer[None, :, 0], cand[:, None, 1] - outer[None, :, 1])
            near = d_out < (radius + outer[:, 2] + min_gap_m)[None, :]
            for k in np.flatnonzero(~hopeless):
                idx = np.flatnonzero(near[k])
                moved = shapely.affinity.translate(blob, cand[k, 0], cand[k, 1])
                if len(idx):
                    others = np.array([placed[i] for i in idx], dtype=object)
                    if float(np.min(shapely.distance(others, moved))) < min_gap_m:
                        continue
                chosen = (moved, cand[k])
                break
            if chosen is not None:
                break
        if chosen is None:
            return None
        moved, xy = chosen
        placed.append(moved)
        outer = np.vstack([outer, [xy[0], xy[1], radius]])
        inner = np.vstack([inner, [xy[0] + core_xy[0], xy[1] + core_xy[1], core_r]])
    return placed


def random_starts(rng: np.random.Generator, obstacles: Sequence[Obstacle], domain, n: int,
                  clearance_m: float, max_tries: int = 10_000) -> tuple[Pose2, ...]:
    """``n`` random poses at least ``clearance_m`` from obstacles and walls and ``2 clearance_m``
    from each other; yaw uniform in [-pi, pi)."""
    x0, y0, x1, y1 = domain
    geoms = np.array([o.geometry for o in obstacles], dtype=object)
    starts: list[Pose2] = []
    for _ in range(max_tries):
        if len(starts) == n:
            break
        x = rng.uniform(x0 + clearance_m, x1 - clearance_m)
        y = rng.uniform(y0 + clearance_m, y1 - clearance_m)
        yaw = rng.uniform(-math.pi, math.pi)
        if len(geoms) and float(np.min(shapely.distance(geoms, shapely.Point(x, y)))) < clearance_m:
            continue
        if any(math.hypot(x - s.x, y - s.y) < 2.0 * clearance_m for s in starts):
            continue
        starts.append(Pose2(float(x), float(y), float(yaw)))
    if len(starts) < n:
        raise ValueError(f"random_starts: found only {len(starts)} of {n} starts with "
                         f"clearance {clearance_m} m after {max_tries} tries")
    return tuple(starts)


def random_obstacles(
    rng: np.random.Generator, *, count: int, size_range_m: tuple[float, float],
    nonconvexity: float, min_gap_m: float, domain: tuple[float, float, float, float],
    lobes: Sequence[int] = (1, 2, 3),
) -> tuple[Obstacle, ...]:
    """``count`` disjoint star-shaped blobs (see the module docstring), each at least
    ``min_gap_m`` from every other and from the walls."""
    if count < 0:
        raise ValueError(f"random_obstacles: count must be >= 0, got {count}")
    lo, hi = size_range_m
    if not (0 < lo <= hi):
        raise ValueError(f"random_obstacles: size_range_m must satisfy 0 < min <= max, got {size_range_m}")
    if not (0.0 <= nonconvexity <= 0.9):
        raise ValueError(f"random_obstacles: nonconvexity must lie in [0, 0.9], got {nonconvexity}")
    if min_gap_m < 0:
        raise ValueError(f"random_obstacles: min_gap_m must be >= 0, got {min_gap_m}")
    if not lobes or any(int(k) < 1 for k in lobes):
        raise ValueError(f"random_obstacles: lobes must be positive integers, got {lobes}")
    for _ in range(_LAYOUTS):
        blobs = [
            random_blob(rng, float(rng.uniform(lo, hi)), int(rng.choice(np.asarray(lobes))), nonconvexity)
            for _ in range(count)
        ]
        blobs.sort(key=lambda p: -p.area)  # place the big ones while there is room
        placed = _place(rng, blobs, domain, min_gap_m)
        if placed is not None:
            return tuple(Obstacle(name=f"blob{i}", kind=ObstacleKind.STAR, geometry=g)
                         for i, g in enumerate(placed))
    raise ValueError(
        f"random_obstacles: could not place {count} objects of size {size_range_m} m with gap "
        f"{min_gap_m} m in domain {domain} after {_LAYOUTS} layouts; use fewer, smaller or closer objects"
    )


def random_world(
    rng: np.random.Generator, *, count: int, size_range_m: tuple[float, float],
    nonconvexity: float, min_gap_m: float,
    domain: tuple[float, float, float, float] = FIG5_DOMAIN_M,
    lobes: Sequence[int] = (1, 2, 3), n_starts: int = 1, start_clearance_m: float = 0.3,
    robot_radius_m: float = 0.2, scale: float = 2.0, name: str = "random", note: str = "",
) -> World:
    """A random world of disjoint star-shaped non-convex blobs for sweeps.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness: the same generator state gives the same world.
    count : int
        Number of obstacles.
    size_range_m : (min, max), metres
        Each blob's extent ``2 r0`` is uniform in this range.
    nonconvexity : float in [0, 0.9]
        Depth of each blob's dents (0 = convex limit).
    min_gap_m : float, metres
        Least distance between two blobs and between a blob and a wall.
    domain : (xmin, ymin, xmax, ymax), metres
    lobes : sequence of int
        Allowed numbers of dents per blob, drawn uniformly.
    n_starts : int
        Random start poses, each ``start_clearance_m`` from obstacles and walls.
    """
    obstacles = random_obstacles(rng, count=count, size_range_m=size_range_m,
                                 nonconvexity=nonconvexity, min_gap_m=min_gap_m,
                                 domain=domain, lobes=lobes)
    starts = random_starts(rng, obstacles, domain, n_starts, max(start_clearance_m, robot_radius_m))
    return World(name=name, domain=tuple(float(v) for v in domain), obstacles=obstacles,
                 starts=starts, scale=scale, note=note, disjoint=True, robot_radius_m=robot_radius_m)


FIG5_NOTE = (
    "Fig. 5 (a): twelve disjoint non-convex star-shaped objects at random non-overlapping "
    "positions. Guessed: each object has one concave dent (the paper's count 12 (3 + m) = 48 "
    f"gives m = 1), extents {FIG5_SIZE_RANGE_M} m, gaps >= {FIG5_MIN_GAP_M} m to each other "
    "and to the walls, one random start."
)

#: Extra width beyond two buffers that every gap of a generated world keeps, metres.
GAP_MARGIN_M = 0.05


def fig5_scale(clearance_m: float | None) -> float:
    """How much the Fig. 5 layout is enlarged for a body of buffer ``clearance_m``: 1 while
    its narrowest gap (:data:`FIG5_MIN_GAP_M`) admits the body (two buffers plus
    :data:`GAP_MARGIN_M`), else the factor that makes it."""
    if clearance_m is None:
        return 1.0
    if not (clearance_m > 0 and math.isfinite(clearance_m)):
        raise ValueError(f"fig5_world: clearance_m must be > 0, got {clearance_m!r}")
    return max(1.0, (2.0 * clearance_m + GAP_MARGIN_M) / FIG5_MIN_GAP_M)


def fig5_world(seed: int, *, domain: tuple[float, float, float, float] = FIG5_DOMAIN_M,
               n_starts: int = 1, robot_radius_m: float = 0.2,
               clearance_m: float | None = None) -> World:
    """The Fig. 5 world for ``seed``: twelve disjoint one-dent blobs and a random start
    (``numpy.random.default_rng(seed)`` drives everything).

    ``clearance_m``: the buffer of the body the world is for. The layout keeps the paper's
    proportions (as guessed: gaps of :data:`FIG5_MIN_GAP_M` in a 4 m arena); when that gap
    does not admit the body (two buffers plus :data:`GAP_MARGIN_M`), the whole world --
    arena, obstacles, starts, its metres per paper unit -- is enlarged by
    :func:`fig5_scale`, so that every gap between obstacles and between obstacles and walls
    admits it (a tank's 0.25 m buffer needs 0.55 m: 1.57 times the paper's proportions, a
    6.3 m arena). The same seed gives the same layout for every body, up to that scale.
    """
    rng = np.random.default_rng(seed)
    world = random_world(
        rng, count=FIG5_COUNT, size_range_m=FIG5_SIZE_RANGE_M, nonconvexity=FIG5_NONCONVEXITY,
        min_gap_m=FIG5_MIN_GAP_M, domain=domain, lobes=FIG5_LOBES, n_starts=n_starts,
        start_clearance_m=0.3, robot_radius_m=robot_radius_m, name="fig5", note=FIG5_NOTE,
    )
    f = fig5_scale(clearance_m)
    if f == 1.0:
        return world
    return scaled_world(world, f, note=f"{FIG5_NOTE} Enlarged {f:.3f} times so that every gap "
                        f"admits a body of buffer {clearance_m:.3f} m.")


def scaled_world(world: World, factor: float, *, note: str | None = None) -> World:
    """``world`` enlarged ``factor`` times about the origin: arena, obstacles, starts,
    target and metres per paper unit (the robot's own size is not scaled)."""
    f = float(factor)
    scale = lambda g: shapely.affinity.scale(g, f, f, origin=(0.0, 0.0))  # noqa: E731
    obstacles = tuple(
        Obstacle(name=o.name, kind=o.kind, geometry=scale(o.geometry),
                 circle=None if o.circle is None else (o.circle[0] * f, o.circle[1] * f, o.circle[2] * f),
                 line=o.line)
        for o in world.obstacles)
    starts = tuple(Pose2(s.x * f, s.y * f, s.yaw) for s in world.starts)
    target = None if world.target is None else tuple(float(v) * f for v in world.target)
    return World(name=world.name, domain=tuple(v * f for v in world.domain), obstacles=obstacles,
                 starts=starts, scale=world.scale * f, note=world.note if note is None else note,
                 disjoint=world.disjoint, robot_radius_m=world.robot_radius_m, target=target)
