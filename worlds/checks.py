"""Checks that need the whole world: obstacles against the domain and each other, starts and
target against obstacles, walls and each other. Each finding is one located problem."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely

from worlds.model import Obstacle, Pose2
from worlds.reader import Reader
from worlds.toml_lines import Path, format_path

_EDGE_TOL_M = 1e-9


def _label(path: Path, obstacle: Obstacle) -> str:
    return f"{format_path(path)} ({obstacle.name!r})"


def _bounds(obstacle: Obstacle) -> tuple[float, float, float, float]:
    if obstacle.circle is not None:
        cx, cy, r = obstacle.circle
        return (cx - r, cy - r, cx + r, cy + r)
    return tuple(obstacle.geometry.bounds)  # type: ignore[return-value]


def _distance(obstacle: Obstacle, xy: np.ndarray) -> float:
    """Distance from ``xy`` to the obstacle, 0 inside (exact for circles)."""
    if obstacle.circle is not None:
        cx, cy, r = obstacle.circle
        return max(0.0, float(np.hypot(xy[0] - cx, xy[1] - cy)) - r)
    return float(shapely.distance(obstacle.geometry, shapely.Point(xy)))


def check_obstacles(rd: Reader, domain: tuple[float, float, float, float],
                    items: Sequence[tuple[Path, Obstacle]], disjoint: bool) -> None:
    """Every obstacle inside the domain; pairwise disjoint if the world asks for it."""
    x0, y0, x1, y1 = domain
    for path, ob in items:
        bx0, by0, bx1, by1 = _bounds(ob)
        if bx0 < x0 - _EDGE_TOL_M or by0 < y0 - _EDGE_TOL_M or bx1 > x1 + _EDGE_TOL_M or by1 > y1 + _EDGE_TOL_M:
            rd.problem(path, f"{ob.name!r} extends outside the domain (its bounds "
                       f"[{bx0:.3f}, {by0:.3f}, {bx1:.3f}, {by1:.3f}] m, domain "
                       f"[{x0:.3f}, {y0:.3f}, {x1:.3f}, {y1:.3f}] m)")
    if not disjoint or len(items) < 2:
        return
    geoms = np.array([ob.geometry for _, ob in items], dtype=object)
    tree = shapely.STRtree(geoms)
    left, right = tree.query(geoms, predicate="intersects")
    seen = set()
    for i, j in zip(left.tolist(), right.tolist()):
        if i >= j or items[i][0] == items[j][0]:
            continue
        a, b = items[i][1], items[j][1]
        if a.circle is not None and b.circle is not None:  # exact test for two circles
            gap = np.hypot(a.circle[0] - b.circle[0], a.circle[1] - b.circle[1]) - a.circle[2] - b.circle[2]
            if gap > 0:
                continue
        if (i, j) in seen:
            continue
        seen.add((i, j))
        rd.problem(items[j][0], f"{b.name!r} overlaps {_label(*items[i])} but the world says disjoint = true")


def check_starts(rd: Reader, domain: tuple[float, float, float, float],
                 items: Sequence[tuple[Path, Obstacle]], starts: Sequence[tuple[Path, Pose2]],
                 robot_radius_m: float) -> None:
    """Each start's footprint (a disc of ``robot_radius_m``) lies in the domain, clear of
    every obstacle, and apart from every other start's footprint."""
    x0, y0, x1, y1 = domain
    r = robot_radius_m
    for k, (path, pose) in enumerate(starts):
        xy = pose.xy
        if not (x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1):
            rd.problem(path, f"start ({xy[0]:.3f}, {xy[1]:.3f}) m is outside the domain")
            continue
        wall = min(xy[0] - x0, x1 - xy[0], xy[1] - y0, y1 - xy[1])
        if wall < r:
            rd.problem(path, f"start ({xy[0]:.3f}, {xy[1]:.3f}) m is {wall:.3f} m from a domain wall; "
                       f"the robot footprint needs {r:.3f} m (robot_radius_m)")
        for opath, ob in items:
            d = _distance(ob, xy)
            if d <= 0.0:
                rd.problem(path, f"start ({xy[0]:.3f}, {xy[1]:.3f}) m is inside obstacle {_label(opath, ob)}")
            elif d < r:
                rd.problem(path, f"start ({xy[0]:.3f}, {xy[1]:.3f}) m is {d:.3f} m from obstacle "
                           f"{_label(opath, ob)}; the robot footprint needs {r:.3f} m (robot_radius_m)")
        for opath, other in starts[:k]:
            gap = float(np.hypot(*(xy - other.xy)))
            if gap < 2.0 * r:
                rd.problem(path, f"start overlaps {format_path(opath)}: {gap:.3f} m apart, two "
                           f"footprints need {2.0 * r:.3f} m")


def check_target(rd: Reader, domain: tuple[float, float, float, float],
                 items: Sequence[tuple[Path, Obstacle]], path: Path, xy: np.ndarray) -> None:
    x0, y0, x1, y1 = domain
    if not (x0 < xy[0] < x1 and y0 < xy[1] < y1):
        rd.problem(path, f"target ({xy[0]:.3f}, {xy[1]:.3f}) m is outside the domain")
        return
    for opath, ob in items:
        if _distance(ob, xy) <= 0.0:
            rd.problem(path, f"target ({xy[0]:.3f}, {xy[1]:.3f}) m is inside obstacle {_label(opath, ob)}")
