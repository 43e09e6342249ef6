"""Reading one ``[[obstacles]]`` table of a world file into :class:`Obstacle` objects.

Every kind is written in the file's units (scaled by the world's ``scale`` on load); angles
are in degrees (``*_deg``). The keys of each kind:

=========  ===================================================================================
kind       keys (``name`` is optional for every kind)
=========  ===================================================================================
circle     ``center = [x, y]``, ``radius``
box        ``center``, ``size = [width, height]``, ``angle_deg = 0`` (rotation about the centre)
polygon    ``points = [[x, y], ...]`` (>= 3, simple, non-convex allowed; not closed again)
wall       ``points`` (>= 2), ``thickness``, ``closed = false``: the polyline thickened, flat ends
spiral     ``center``, ``r_inner``, ``r_outer``, ``turns``, ``thickness``, ``angle_deg = 0``,
           ``direction = "ccw"``: an Archimedean spiral wall, ``r`` growing linearly with turn
star       ``center``, ``radius``, ``cos = []``, ``sin = []``, ``angle_deg = 0``:
           ``r(t) = radius + sum_k cos[k-1] cos(k t) + sin[k-1] sin(k t)``, must stay > 0
terrain    ``raster``, ``level``, ``window = [row0, row1, col0, col1]``, ``step = 1``,
           ``region = [xmin, ymin, xmax, ymax]`` (default: the domain), ``solid = "above"``,
           ``min_area = 0``, ``free_seed = [x, y]`` (optional: only the free pocket holding
           this point stays free, the others are filled): level-set obstacles of an elevation raster (see
           :mod:`worlds.terrain`); one obstacle per piece, named ``name[k]``
=========  ===================================================================================
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from worlds import shapes, terrain
from worlds.model import MAX_EXTENT_M, Obstacle, ObstacleKind
from worlds.reader import Reader
from worlds.toml_lines import Path as KeyPath

TERRAIN_TOL_M = 1e-3
"""Simplification tolerance of terrain contours, metres."""
MAX_TURNS = 1000
"""Most turns a spiral wall may make."""

_KEYS: dict[ObstacleKind, tuple[str, ...]] = {
    ObstacleKind.CIRCLE: ("center", "radius"),
    ObstacleKind.BOX: ("center", "size", "angle_deg"),
    ObstacleKind.POLYGON: ("points",),
    ObstacleKind.WALL: ("points", "thickness", "closed"),
    ObstacleKind.SPIRAL: ("center", "r_inner", "r_outer", "turns", "thickness", "angle_deg", "direction"),
    ObstacleKind.STAR: ("center", "radius", "cos", "sin", "angle_deg"),
    ObstacleKind.TERRAIN: ("raster", "level", "window", "step", "region", "solid", "min_area",
                           "free_seed"),
}


class ObstacleContext:
    """What reading an obstacle needs besides its table.

    :meth:`sane` keeps every length and coordinate of an obstacle within twice
    :data:`worlds.model.MAX_EXTENT_M` (in metres, after scaling) before any geometry is
    built from it: a circle of radius 1e20 otherwise ended in a ``ZeroDivisionError`` of
    the polygon code, or in billions of vertices.
    """

    def __init__(self, reader: Reader, scale: float, domain_units: tuple[float, ...] | None,
                 base_dir: Path | None) -> None:
        self.reader = reader
        self.scale = scale
        self.domain_units = domain_units
        self.base_dir = base_dir
        self._rasters: dict[str, np.ndarray] = {}

    def sane(self, path: KeyPath, key: str, values: object) -> bool:
        """Whether every number of ``values`` (file units) stays within twice the world's
        extent once scaled; reports the key otherwise."""
        limit_m = 2.0 * MAX_EXTENT_M
        worst = float(np.max(np.abs(np.asarray(values, dtype=float)), initial=0.0))
        if worst * self.scale <= limit_m:
            return True
        self.reader.problem(path + (key,), f"{worst:.4g} (x {self.scale:g} m per unit) is far "
                            f"beyond the world: lengths and coordinates must stay within "
                            f"{limit_m:g} m")
        return False

    def raster(self, name: str) -> np.ndarray:
        if name not in self._rasters:
            self._rasters[name] = terrain.load_raster(name, self.base_dir)
        return self._rasters[name]


def read_obstacle(ctx: ObstacleContext, table: dict[str, Any], path: KeyPath) -> list[Obstacle]:
    """The obstacle(s) that one table describes, in metres; [] after reporting problems."""
    rd = ctx.reader
    kind_name = rd.string(table, path, "kind", choices=[k.value for k in ObstacleKind])
    name = rd.string(table, path, "name", default=None) or f"obstacle[{path[-1]}]"
    if kind_name is None:
        rd.check_keys(table, path, sorted({"kind", "name"}.union(*_KEYS.values())))
        return []
    kind = ObstacleKind(kind_name)
    rd.check_keys(table, path, ("kind", "name") + _KEYS[kind])
    before = rd.count
    obstacles = _READERS[kind](ctx, table, path, name)
    return [] if rd.count > before else obstacles


def _center(ctx: ObstacleContext, table: dict, path: KeyPath) -> tuple[float, float] | None:
    c = ctx.reader.numbers(table, path, "center", length=2)
    if c is None or not ctx.sane(path, "center", c):
        return None
    return (float(c[0]) * ctx.scale, float(c[1]) * ctx.scale)


def _obstacle(kind: ObstacleKind, name: str, geometry, ctx: ObstacleContext, path: KeyPath,
              circle: tuple[float, float, float] | None = None) -> Obstacle:
    return Obstacle(name=name, kind=kind, geometry=geometry, circle=circle,
                    line=ctx.reader.line(path))


def _circle(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    c = _center(ctx, table, path)
    r = rd.number(table, path, "radius", positive=True)
    if c is None or r is None or not ctx.sane(path, "radius", r):
        return []
    r *= ctx.scale
    return [_obstacle(ObstacleKind.CIRCLE, name, shapes.circle_polygon(c[0], c[1], r), ctx, path,
                      circle=(c[0], c[1], r))]


def _box(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    c = _center(ctx, table, path)
    size = rd.numbers(table, path, "size", length=2)
    angle = rd.number(table, path, "angle_deg", 0.0)
    if size is not None and not np.all(size > 0):
        rd.problem(path + ("size",), f"width and height must be > 0, got {size.tolist()}")
        return []
    if c is None or size is None or angle is None or not ctx.sane(path, "size", size):
        return []
    w, h = size * ctx.scale
    return [_obstacle(ObstacleKind.BOX, name, shapes.box_polygon(c[0], c[1], w, h, math.radians(angle)),
                      ctx, path)]


def _polygon(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    pts = rd.points(table, path, "points", min_count=3)
    if pts is None or not ctx.sane(path, "points", pts):
        return []
    if len(pts) > 3 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    reason = shapes.ring_problem(pts)
    if reason is not None:
        rd.problem(path + ("points",), reason)
        return []
    return [_obstacle(ObstacleKind.POLYGON, name, shapes.polygon_from_points(pts * ctx.scale), ctx, path)]


def _wall(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    pts = rd.points(table, path, "points", min_count=2)
    thickness = rd.number(table, path, "thickness", positive=True)
    closed = rd.boolean(table, path, "closed", False)
    if pts is None or thickness is None or closed is None:
        return []
    if not (ctx.sane(path, "points", pts) and ctx.sane(path, "thickness", thickness)):
        return []
    seg = np.hypot(*np.diff(pts, axis=0).T)
    if np.any(seg == 0):
        rd.problem(path + ("points", int(np.argmin(seg)) + 1), "repeats the previous point")
        return []
    if closed and len(pts) < 3:
        rd.problem(path + ("points",), "a closed wall needs at least 3 points")
        return []
    geom = shapes.wall_polygon(pts * ctx.scale, thickness * ctx.scale, closed)
    if geom.geom_type != "Polygon" or not geom.is_valid:
        rd.problem(path + ("points",), "the thickened polyline is not one valid polygon")
        return []
    return [_obstacle(ObstacleKind.WALL, name, geom, ctx, path)]


def _spiral(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    c = _center(ctx, table, path)
    r_in = rd.number(table, path, "r_inner", minimum=0.0)
    r_out = rd.number(table, path, "r_outer", positive=True)
    turns = rd.number(table, path, "turns", positive=True)
    thickness = rd.number(table, path, "thickness", positive=True)
    angle = rd.number(table, path, "angle_deg", 0.0)
    direction = rd.string(table, path, "direction", "ccw", choices=("ccw", "cw"))
    if any(v is None for v in (c, r_in, r_out, turns, thickness, angle, direction)):
        return []
    if not all(ctx.sane(path, k, v) for k, v in (("r_outer", r_out), ("thickness", thickness))):
        return []
    if turns > MAX_TURNS:
        rd.problem(path + ("turns",), f"must be <= {MAX_TURNS}, got {turns!r}")
        return []
    if r_out <= r_in:
        rd.problem(path + ("r_outer",), f"must exceed r_inner = {r_in}, got {r_out}")
        return []
    pitch = (r_out - r_in) / turns
    if turns > 1.0 and pitch <= thickness:
        rd.problem(path + ("thickness",),
                   f"arms overlap: pitch (r_outer - r_inner) / turns = {pitch:.4g} <= thickness {thickness}")
        return []
    s = ctx.scale
    geom = shapes.spiral_wall(c[0], c[1], r_in * s, r_out * s, turns, thickness * s,
                              math.radians(angle), direction == "ccw")
    if geom.geom_type != "Polygon" or not geom.is_valid:
        rd.problem(path, "the spiral wall is not one valid polygon")
        return []
    return [_obstacle(ObstacleKind.SPIRAL, name, geom, ctx, path)]


def _star(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    c = _center(ctx, table, path)
    r0 = rd.number(table, path, "radius", positive=True)
    a = rd.numbers(table, path, "cos", [])
    b = rd.numbers(table, path, "sin", [])
    angle = rd.number(table, path, "angle_deg", 0.0)
    if c is None or r0 is None or a is None or b is None or angle is None:
        return []
    if not all(ctx.sane(path, k, v) for k, v in (("radius", r0), ("cos", a), ("sin", b))):
        return []
    s = ctx.scale
    rmin, tmin = shapes.star_min_radius(r0 * s, a * s, b * s)
    if rmin <= 0.0:
        rd.problem(path + ("cos",), f"the Fourier radius reaches {rmin / s:.4g} <= 0 at "
                   f"{math.degrees(tmin):.1f} deg: not star-shaped")
        return []
    geom = shapes.star_polygon(c[0], c[1], r0 * s, a * s, b * s, math.radians(angle))
    if not geom.is_valid:
        rd.problem(path, "the star outline is not a simple polygon")
        return []
    return [_obstacle(ObstacleKind.STAR, name, geom, ctx, path)]


def _terrain(ctx: ObstacleContext, table: dict, path: KeyPath, name: str) -> list[Obstacle]:
    rd = ctx.reader
    raster_name = rd.string(table, path, "raster")
    level = rd.number(table, path, "level")
    window = rd.numbers(table, path, "window", length=4, integer=True)
    step = rd.integer(table, path, "step", 1, minimum=1)
    region = rd.numbers(table, path, "region", None, length=4)
    solid = rd.string(table, path, "solid", "above", choices=("above", "below"))
    min_area = rd.number(table, path, "min_area", 0.0, minimum=0.0)
    seed = rd.numbers(table, path, "free_seed", None, length=2)
    if region is None and "region" not in table:
        region = None if ctx.domain_units is None else np.asarray(ctx.domain_units, dtype=float)
    if any(v is None for v in (raster_name, level, window, step, region, solid, min_area)):
        return []
    if "region" in table and not ctx.sane(path, "region", region):
        return []
    if not (region[0] < region[2] and region[1] < region[3]):
        rd.problem(path + ("region",), f"needs xmin < xmax and ymin < ymax, got {region.tolist()}")
        return []
    try:
        z = ctx.raster(raster_name)
    except ValueError as exc:
        rd.problem(path + ("raster",), str(exc))
        return []
    r0, r1, c0, c1 = (int(v) for v in window)
    if not (0 <= r0 < r1 <= z.shape[0] and 0 <= c0 < c1 <= z.shape[1]):
        rd.problem(path + ("window",), f"must satisfy 0 <= row0 < row1 <= {z.shape[0]} and "
                   f"0 <= col0 < col1 <= {z.shape[1]}, got {[r0, r1, c0, c1]}")
        return []
    s = ctx.scale
    if seed is None and "free_seed" in table:
        return []
    try:
        polys = terrain.terrain_polygons(
            z, window=(r0, r1, c0, c1), step=step, level=level,
            region_m=tuple(float(v) * s for v in region), solid_above=solid == "above",
            min_area_m2=min_area * s * s, tol_m=TERRAIN_TOL_M,
            free_seed_m=None if seed is None else (float(seed[0]) * s, float(seed[1]) * s),
        )
    except ValueError as exc:
        rd.problem(path + ("free_seed" if "free_seed" in str(exc) else "window",), str(exc))
        return []
    if not polys:
        rd.problem(path + ("level",), f"level {level} leaves no obstacle piece of area >= {min_area}")
        return []
    return [_obstacle(ObstacleKind.TERRAIN, f"{name}[{k}]", poly, ctx, path) for k, poly in enumerate(polys)]


_READERS = {
    ObstacleKind.CIRCLE: _circle,
    ObstacleKind.BOX: _box,
    ObstacleKind.POLYGON: _polygon,
    ObstacleKind.WALL: _wall,
    ObstacleKind.SPIRAL: _spiral,
    ObstacleKind.STAR: _star,
    ObstacleKind.TERRAIN: _terrain,
}
