"""The in-memory world: domain, obstacles at their true geometry, start poses, target.

Everything in a :class:`World` is in metres, in the ENU world frame (x east, y north),
already multiplied by the world file's ``scale``. The world files themselves are written
in the paper's units (its worlds live in ``[-1, 1]^2``) and scaled on load.

Obstacle geometry is a :mod:`shapely` polygon. Curved shapes are polygons within 0.5 mm of
the ideal curve (:data:`worlds.shapes.CURVE_TOL_M`; circles are inscribed regular
polygons); circles additionally keep their exact centre and radius so that ray casters can
treat them analytically (:func:`worlds.raycast` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry


class ObstacleKind(str, Enum):
    """The obstacle kinds a world file may name (``kind = "..."``)."""

    CIRCLE = "circle"
    BOX = "box"
    POLYGON = "polygon"
    WALL = "wall"
    SPIRAL = "spiral"
    STAR = "star"
    TERRAIN = "terrain"


@dataclass(frozen=True)
class Pose2:
    """A planar pose: position in metres, yaw in radians counter-clockwise from +x."""

    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"Pose2.{name} must be finite, got {value!r}")

    @property
    def xy(self) -> np.ndarray:
        """``(2,)`` float64 position in metres."""
        return np.array([self.x, self.y], dtype=float)


@dataclass(frozen=True)
class Obstacle:
    """One static obstacle.

    Attributes
    ----------
    name : str
        The name given in the file, or ``"obstacle[i]"``.
    kind : ObstacleKind
        What the file described.
    geometry : shapely Polygon or MultiPolygon
        The true footprint in metres. Terrain contours may give several polygons, possibly
        with holes.
    circle : (cx, cy, r) or None
        Exact centre and radius (metres) for circles, so ray casts can be analytic.
    line : int
        Line in the world file where the obstacle's table starts (0 if generated).
    """

    name: str
    kind: ObstacleKind
    geometry: BaseGeometry
    circle: tuple[float, float, float] | None = None
    line: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.kind, ObstacleKind):
            raise ValueError(f"Obstacle {self.name!r}: kind must be an ObstacleKind, got {self.kind!r}")
        if getattr(self.geometry, "geom_type", None) not in ("Polygon", "MultiPolygon"):
            raise ValueError(f"Obstacle {self.name!r}: geometry must be a shapely (Multi)Polygon, "
                             f"got {type(self.geometry).__name__}")
        if self.circle is not None:
            cx, cy, r = self.circle
            if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(r) and r > 0):
                raise ValueError(f"Obstacle {self.name!r}: circle must be finite with r > 0, got {self.circle}")


MAX_EXTENT_M = 100.0
"""Every coordinate of a world, after scaling, lies within this many metres of its origin.
The testbed is built for arenas of metres to a couple of hundred metres: the planner's
5 cm map of a 200 m square already holds 1.6e7 cells (about 130 MB a layer), and far
larger values only ever came from typing errors (a radius of 1e20, ``scale = 1e308``)."""
MAX_SCALE = 1000.0
"""Largest ``scale`` (metres per file unit) a world file may ask for."""

DEFAULT_ORIGIN = (34.0689, -118.4452, 100.0)
"""Geodetic origin (lat_deg, lon_deg, alt_m) of a world that names none: the UCLA campus,
where the tank testbed of the paper's reference [9] ran, so that ground stations place
simulated robots somewhere real (they showed them at 0 N, 0 E, in the sea)."""


def origin_problem(origin: object) -> str | None:
    """Why ``origin`` is no ``(lat_deg, lon_deg, alt_m)``, or None when it is one."""
    try:
        lat, lon, alt = (float(v) for v in origin)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        return f"must be three numbers [lat_deg, lon_deg, alt_m], got {origin!r}"
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        return f"latitude must be in [-90, 90] degrees, got {lat!r}"
    if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
        return f"longitude must be in [-180, 180] degrees, got {lon!r}"
    if not (math.isfinite(alt) and -1e4 <= alt <= 1e5):
        return f"altitude must be in [-10000, 100000] m, got {alt!r}"
    return None


@dataclass(frozen=True)
class World:
    """A validated world in metres.

    Attributes
    ----------
    name : str
        The world's name (file stem for library worlds).
    domain : (xmin, ymin, xmax, ymax)
        The arena rectangle in metres; the robots stay inside it and its walls block rays.
    obstacles : tuple of Obstacle
    starts : tuple of Pose2
        Robot start poses, one per robot the world is laid out for.
    target : (x, y) or None
        Optional target for target-finding runs, metres.
    scale : float
        Metres per paper unit that the file was scaled by.
    note : str
        Which paper figure the world stands for and what was guessed.
    disjoint : bool
        Whether the file asked for its obstacles to be pairwise disjoint.
    source : Path or None
        The file it was loaded from.
    robot_radius_m : float
        Footprint radius, metres, that the starts were checked against: each start keeps
        this far from every obstacle and wall, and twice this from every other start.
    origin : (lat_deg, lon_deg, alt_m) or None
        Where the world's (0, 0) lies on the Earth (WGS 84 degrees, metres above mean sea
        level), for the vehicles' HOME_POSITION; None: :data:`DEFAULT_ORIGIN`.
    """

    name: str
    domain: tuple[float, float, float, float]
    obstacles: tuple[Obstacle, ...]
    starts: tuple[Pose2, ...]
    target: tuple[float, float] | None = None
    scale: float = 2.0
    note: str = ""
    disjoint: bool = False
    source: Path | None = None
    robot_radius_m: float = 0.2
    origin: tuple[float, float, float] | None = None
    _cache: dict = field(default_factory=dict, repr=False, compare=False)
    _union: BaseGeometry | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        x0, y0, x1, y1 = self.domain
        if not (all(math.isfinite(v) for v in self.domain) and x0 < x1 and y0 < y1):
            raise ValueError(f"World {self.name!r}: domain must be finite (xmin, ymin, xmax, ymax) "
                             f"with xmin < xmax and ymin < ymax, got {self.domain}")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"World {self.name!r}: scale must be > 0, got {self.scale!r}")
        if not (math.isfinite(self.robot_radius_m) and self.robot_radius_m > 0):
            raise ValueError(f"World {self.name!r}: robot_radius_m must be > 0, got {self.robot_radius_m!r}")
        if self.origin is not None:
            problem = origin_problem(self.origin)
            if problem:
                raise ValueError(f"World {self.name!r}: origin {problem}")

    @property
    def geodetic_origin(self) -> tuple[float, float, float]:
        """:attr:`origin`, or :data:`DEFAULT_ORIGIN` when the world names none."""
        return DEFAULT_ORIGIN if self.origin is None else self.origin

    @property
    def width_m(self) -> float:
        return self.domain[2] - self.domain[0]

    @property
    def height_m(self) -> float:
        return self.domain[3] - self.domain[1]

    def obstacle_union(self) -> BaseGeometry:
        """The union of all obstacle footprints (cached)."""
        if self._union is None:
            union = shapely.union_all([o.geometry for o in self.obstacles])
            object.__setattr__(self, "_union", union)
        return self._union  # type: ignore[return-value]

    def domain_polygon(self) -> BaseGeometry:
        return shapely.box(*self.domain)

    def free_space(self) -> BaseGeometry:
        """Domain minus obstacles: where a point robot may be."""
        return self.domain_polygon().difference(self.obstacle_union())
