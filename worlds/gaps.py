"""Does a world fit the body it is explored with? Narrow gaps and the space a body cannot go.

A body that keeps a buffer ``lambda`` from every obstacle (its footprint radius plus a
margin) passes between two obstacles, or an obstacle and a wall, only where they are at
least ``2 lambda`` apart. :func:`narrow_gaps` lists the pairs that come closer than that
(and farther than touching); :func:`reachable_space` gives the part of the free space the
body's centre can reach from a start (the free space eroded by ``lambda``, the component of
the start), and :func:`fit_report` puts both in words for ``fleet worlds check``.

What a body cannot reach it may still see (through a gap, from outside), so a narrow gap is
a warning, not an error: the run then ends ``unreachable`` where the gap hides something.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import shapely
from shapely.geometry.base import BaseGeometry

from worlds.model import World

#: Gaps narrower than this are touching obstacles, not gaps, metres.
TOUCHING_M = 1e-6


@dataclass(frozen=True)
class Gap:
    """Two boundaries closer than a body needs.

    Attributes
    ----------
    a, b : str
        Obstacle names, or ``"wall"`` for the arena's boundary.
    width_m : float
        Their distance, metres.
    at : (x, y), metres
        The middle of the narrowest place.
    """

    a: str
    b: str
    width_m: float
    at: tuple[float, float]


def narrow_gaps(world: World, clearance_m: float) -> list[Gap]:
    """Pairs of obstacles (and obstacles with the arena's walls) closer than
    ``2 clearance_m`` and not touching, narrowest first."""
    if not (clearance_m > 0 and math.isfinite(clearance_m)):
        raise ValueError(f"narrow_gaps: clearance_m must be > 0, got {clearance_m!r}")
    need = 2.0 * clearance_m
    walls = world.domain_polygon().exterior
    geoms = [o.geometry for o in world.obstacles]
    out: list[Gap] = []

    def add(a: str, b: str, ga: BaseGeometry, gb: BaseGeometry) -> None:
        d = float(shapely.distance(ga, gb))
        if TOUCHING_M < d < need:
            line = shapely.shortest_line(ga, gb)
            mid = line.interpolate(0.5, normalized=True)
            out.append(Gap(a, b, d, (float(mid.x), float(mid.y))))

    tree = shapely.STRtree(geoms)
    for i, g in enumerate(geoms):
        add(world.obstacles[i].name, "wall", g, walls)
        for j in tree.query(g, predicate="dwithin", distance=need):
            if int(j) > i:
                add(world.obstacles[i].name, world.obstacles[int(j)].name, g, geoms[int(j)])
    out.sort(key=lambda gap: gap.width_m)
    return out


def reachable_space(world: World, clearance_m: float, start: tuple[float, float] | None = None) -> BaseGeometry:
    """Where the centre of a body of buffer ``clearance_m`` can go from ``start`` (default
    the world's first start): the component of the eroded free space that holds it (empty
    when the start itself has no room; all of the eroded free space for a start that is
    not finite)."""
    x0, y0, x1, y1 = world.domain
    inner = shapely.box(x0 + clearance_m, y0 + clearance_m, x1 - clearance_m, y1 - clearance_m)
    if world.obstacles:
        room = inner.difference(world.obstacle_union().buffer(clearance_m, quad_segs=8))
    else:
        room = inner
    if start is None:
        if not world.starts:
            return room
        start = (world.starts[0].x, world.starts[0].y)
    if not all(math.isfinite(v) for v in start):
        return room
    p = shapely.Point(start)
    for part in getattr(room, "geoms", [room]):
        if part.distance(p) <= 1e-9:
            return part
    return shapely.Polygon()


def fit_report(world: World, clearance_m: float) -> list[str]:
    """Warnings, one line each, for a body of buffer ``clearance_m`` (empty when it fits):
    every narrow gap, and the share of the room the body fits in that it cannot get to from
    the first start (pockets cut off by narrow gaps)."""
    lines = [f"gap of {g.width_m:.3f} m between {g.a} and {g.b} at ({g.at[0]:.2f}, {g.at[1]:.2f}) "
             f"is narrower than the body needs ({2 * clearance_m:.3f} m)"
             for g in narrow_gaps(world, clearance_m)]
    if world.starts:
        room = reachable_space(world, clearance_m, start=(math.inf, math.inf))  # all of it
        mine = reachable_space(world, clearance_m)
        cut = room.difference(mine)
        share = float(cut.area / room.area) if room.area > 0 else 0.0
        if share > 0.005:
            c = cut.centroid
            lines.append(f"{100 * share:.1f} % of the room the body fits in is cut off from "
                         f"start 0 (centre of it at ({c.x:.2f}, {c.y:.2f}))")
    return lines
