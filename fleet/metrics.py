"""Ground-truth metrics of a run: boundary coverage, map error, path length.

Only :mod:`fleet` sees both the true world and what the planner built; these functions
compare the two after (or during) a run.

Definitions (the choices, and why):

- **Boundary coverage** is the fraction of the true obstacle boundary that some vantage
  point saw. The boundary of the obstacles' union, clipped to the domain, is sampled every
  ``spacing_m`` (default 1 cm, the paper's grid scale at 2 m per unit); a sample is seen
  from a vantage point when it is within sensor range and the exact ray cast
  (:func:`worlds.raycast`) towards it is not stopped more than ``tolerance_m`` short of it.
  Domain walls are not counted: they are the arena, not the unknown scene.
  Samples on a circle obstacle are moved radially onto the exact circle, which is what the
  exact caster casts against: left on the inscribed polygon, a sample lies up to its
  sagitta inside the disc, and a ray grazing the disc towards it is stopped short by far
  more than the tolerance (at 2 degrees from the tangent, 9 mm for a 0.6 m disc drawn with
  78 sides), so a disc seen from two sides read as 5 % unseen. The tolerance (2 mm)
  covers the round-off of samples lying exactly on the boundary.
- **Map error** is the distance from every boundary point of the reconstructed map to the
  nearest true boundary (obstacles or domain walls, since walls stop the sensor too), as
  mean / 95th percentile / max; and the intersection-over-union of the explored free space
  and the true free space on the map's own grid.
- **Path length** is the length of the polyline through the poses a robot occupied.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

import worlds
from worlds.segment_distance import SegmentDistance

DEFAULT_SPACING_M = 0.01
DEFAULT_TOLERANCE_M = 2e-3


def boundary_samples(world: worlds.World, spacing_m: float = DEFAULT_SPACING_M) -> np.ndarray:
    """Points along the true obstacle boundary, about ``spacing_m`` apart.

    Returns
    -------
    (k, 2) float64, metres
        Samples at the midpoints of equal arcs of every boundary ring of the union of the
        obstacles clipped to the domain; samples on the domain walls are dropped.
    """
    if not spacing_m > 0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m!r}")
    domain = world.domain_polygon()
    if not world.obstacles:
        return np.zeros((0, 2))
    solid = world.obstacle_union().intersection(domain)
    rings = []
    for part in getattr(solid, "geoms", [solid]):
        if isinstance(part, shapely.Polygon) and not part.is_empty:
            rings.append(part.exterior)
            rings.extend(part.interiors)
    chunks = []
    for ring in rings:
        length = ring.length
        if length <= 0:
            continue
        n = max(1, math.ceil(length / spacing_m))
        at = (np.arange(n) + 0.5) * (length / n)
        pts = shapely.get_coordinates(shapely.line_interpolate_point(ring, at))
        chunks.append(pts)
    if not chunks:
        return np.zeros((0, 2))
    points = np.vstack(chunks)
    on_wall = shapely.distance(shapely.points(points), domain.exterior) < 1e-9
    return _onto_circles(world, points[~on_wall])


def _onto_circles(world: worlds.World, points: np.ndarray) -> np.ndarray:
    """``points (k, 2)`` with those on a circle obstacle's polygon moved onto the circle."""
    out = points.copy()
    for obstacle in world.obstacles:
        if obstacle.circle is None:
            continue
        cx, cy, r = obstacle.circle
        d = np.hypot(out[:, 0] - cx, out[:, 1] - cy)
        # an inscribed polygon's edges lie at most r (1 - cos(pi / sides)) inside the circle
        on = (d > 0) & (d <= r + 1e-9) & (d >= r - max(0.02 * r, 2e-3))
        out[on, 0] = cx + (out[on, 0] - cx) * (r / d[on])
        out[on, 1] = cy + (out[on, 1] - cy) * (r / d[on])
    return out


def seen_mask(
    world: worlds.World,
    samples: np.ndarray,
    vantages: np.ndarray,
    max_range_m: float = math.inf,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
) -> np.ndarray:
    """Which boundary samples some vantage point sees.

    Parameters
    ----------
    samples : (k, 2) float64, metres
    vantages : (v, 2) float64, metres
    max_range_m : float
        Sensor range; samples farther than this from a vantage point are not seen from it.

    Returns
    -------
    (k,) bool
    """
    samples = np.asarray(samples, dtype=float).reshape(-1, 2)
    vantages = np.asarray(vantages, dtype=float).reshape(-1, 2)
    seen = np.zeros(samples.shape[0], dtype=bool)
    for v in vantages:
        todo = ~seen
        if not todo.any():
            break
        delta = samples[todo] - v
        dist = np.hypot(delta[:, 0], delta[:, 1])
        near = dist <= max_range_m
        if not near.any():
            continue
        angles = np.arctan2(delta[near, 1], delta[near, 0])
        reach = min(max_range_m, float(dist[near].max()) + 1.0)
        ranges = np.asarray(worlds.raycast(world, v, angles, max_range_m=reach), dtype=float)
        ok = ranges >= dist[near] - tolerance_m
        idx = np.flatnonzero(todo)[near]
        seen[idx[ok]] = True
    return seen


def boundary_coverage(
    world: worlds.World,
    vantages: np.ndarray,
    max_range_m: float = math.inf,
    spacing_m: float = DEFAULT_SPACING_M,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
) -> float:
    """Fraction in [0, 1] of the true obstacle boundary seen from ``vantages`` (v, 2).

    A world without obstacles has coverage 1.
    """
    samples = boundary_samples(world, spacing_m)
    if samples.shape[0] == 0:
        return 1.0
    return float(seen_mask(world, samples, vantages, max_range_m, tolerance_m).mean())


class CoverageTracker:
    """Boundary coverage from the ground truth as a run goes, one vantage point at a time
    (what the recording's ``boundary_coverage`` plot shows step by step; the summary's
    figure is :func:`boundary_coverage` over all of them, the same number at the end).

    Each :meth:`add` tests only the samples not yet seen, so a run's tracking costs about
    one :func:`seen_mask` over all its vantage points.
    """

    def __init__(self, world: worlds.World, spacing_m: float = DEFAULT_SPACING_M,
                 tolerance_m: float = DEFAULT_TOLERANCE_M) -> None:
        self.world = world
        self.samples = boundary_samples(world, spacing_m)
        self.seen = np.zeros(self.samples.shape[0], dtype=bool)
        self.tolerance_m = tolerance_m

    @property
    def fraction(self) -> float:
        """Share in [0, 1] of the boundary seen so far (1 for a world without obstacles)."""
        return float(self.seen.mean()) if self.samples.shape[0] else 1.0

    def add(self, vantage: np.ndarray, max_range_m: float = math.inf) -> float:
        """Mark what ``vantage (2,)`` (metres) sees; returns :attr:`fraction`."""
        todo = np.flatnonzero(~self.seen)
        if todo.size:
            hit = seen_mask(self.world, self.samples[todo], np.asarray(vantage, dtype=float)[:2],
                            max_range_m, self.tolerance_m)
            self.seen[todo[hit]] = True
        return self.fraction


def true_boundary(world: worlds.World):
    """The true boundary a range sensor can hit: obstacle outlines and domain walls."""
    domain = world.domain_polygon()
    if world.obstacles:
        solid = world.obstacle_union().intersection(domain)
        return shapely.union(solid.boundary, domain.exterior)
    return domain.exterior


@dataclass(frozen=True)
class MapError:
    """How far the reconstructed map is from the truth.

    Attributes
    ----------
    mean_m, p95_m, max_m : float
        Distance statistics (metres) of reconstructed boundary points to the true boundary;
        NaN when the map has no boundary point.
    n_points : int
        Number of reconstructed boundary points.
    free_iou : float
        Intersection over union of explored free cells and true free cells, in [0, 1].
    """

    mean_m: float
    p95_m: float
    max_m: float
    n_points: int
    free_iou: float

    def as_dict(self) -> dict[str, float | int | None]:
        def clean(x: float) -> float | None:
            return None if math.isnan(x) else float(x)

        return {"mean_m": clean(self.mean_m), "p95_m": clean(self.p95_m),
                "max_m": clean(self.max_m), "n_points": self.n_points,
                "free_iou": clean(self.free_iou)}


def _boundary_segments(world: worlds.World) -> SegmentDistance:
    """The segments of :func:`true_boundary`, bucketed (cached with the world)."""
    index = world._cache.get("true_boundary_segments")
    if index is None:
        ends = [np.asarray(shapely.get_coordinates(part), dtype=float)
                for part in shapely.get_parts(true_boundary(world))]
        a = np.concatenate([c[:-1] for c in ends if len(c) > 1] or [np.zeros((0, 2))])
        b = np.concatenate([c[1:] for c in ends if len(c) > 1] or [np.zeros((0, 2))])
        index = world._cache["true_boundary_segments"] = SegmentDistance(a, b)
    return index


def boundary_distance(world: worlds.World, points: np.ndarray) -> np.ndarray:
    """``(k,)`` distance in metres from each of ``points`` (k, 2) to the true boundary:
    shapely's distance to :func:`true_boundary`, the same numbers, from a grid of its
    segments (:class:`worlds.segment_distance.SegmentDistance`)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if points.shape[0] == 0:
        return np.zeros(0)
    return _boundary_segments(world)(points)


def free_iou(world: worlds.World, free_mask: np.ndarray, cell_centres: np.ndarray) -> float:
    """IoU of an explored free mask against the true free space.

    Parameters
    ----------
    free_mask : (ny, nx) bool
        Cells the map holds as free.
    cell_centres : (ny, nx, 2) float64, metres
        World coordinates of each cell.
    """
    free_mask = np.asarray(free_mask, dtype=bool)
    centres = np.asarray(cell_centres, dtype=float)
    if centres.shape != free_mask.shape + (2,):
        raise ValueError(
            f"cell_centres has shape {centres.shape}, expected {free_mask.shape + (2,)}"
        )
    truth = shapely.contains_xy(world.free_space(), centres[..., 0], centres[..., 1])
    union = np.logical_or(truth, free_mask).sum()
    if union == 0:
        return 1.0
    return float(np.logical_and(truth, free_mask).sum() / union)


def map_error(
    world: worlds.World,
    boundary_points: np.ndarray,
    free_mask: np.ndarray,
    cell_centres: np.ndarray,
) -> MapError:
    """Compare a reconstructed map with the truth (see the module docstring)."""
    d = boundary_distance(world, boundary_points)
    if d.size:
        mean, p95, mx = float(d.mean()), float(np.percentile(d, 95)), float(d.max())
    else:
        mean = p95 = mx = math.nan
    return MapError(mean, p95, mx, int(d.size), free_iou(world, free_mask, cell_centres))


def path_length(points: Sequence[Sequence[float]] | np.ndarray) -> float:
    """Length in metres of the polyline through ``points`` (k, 2)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if p.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())
