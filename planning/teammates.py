"""Teammates' bodies in the explored map: returns that are robots, not obstacles.

A robot's lidar hits its teammates' chassis as it hits any obstacle. Such a return is no
boundary of the environment: kept as one it makes the buffer ``lambda`` push later steps
away from where the teammate stood (``delta`` of Algorithm 1 step 20 grows toward the
walls), blocks backtracking paths, and its silhouette is a horizon that hides nothing once
the teammate has moved on. The planner knows its teammates' poses from their telemetry
(each vantage point, each target it sent), never from the world, so it can tell which
returns a teammate may have caused:

**The rule.** A return of a scan taken by robot ``r`` is a *body return* when it lies within
``radius_m`` (the footprint radius plus the clearance margin, which covers the range noise
on the chassis) of where some teammate ``j`` may have stood while the scan was taken:

* ``j`` at rest: its last vantage point;
* ``j`` on its way: anywhere on its route, the polyline from that vantage point through every
  target sent to it (waypoints included) -- the capsule of the route, since the scan may
  have been taken at any moment of the move -- and, once it observes again, the point it
  came to rest at (it may stop short of its target);
* ``j`` not yet heard of: a robot is never commanded before its first observation, so it
  stood at that first vantage point all along; scans taken before it are masked there once
  it is known.

Body returns are dropped from the map's reconstructed boundary (occupied cells, clearance,
hidden-surface tests); the visibility functions keep them (the space behind a teammate was
not seen, so ``Xi`` stays negative there). Horizons whose occluding point is a body return
are marked (``on_body``): behind a body there is only the shadow it casts on the far
surface, so the planner treats their near side as seen and chases them last.

What it gives up: a true obstacle within ``radius_m`` of a teammate's route is not mapped
from scans taken during that move; the route itself keeps ``lambda`` from every seen
boundary, and later scans (taken once the teammate rests elsewhere) map it again.

The live planner and the replay of a telemetry log feed the same events (``commanded``,
``observed``, ``lost``) to this class, so they build the same map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planning.explored_map import ExploredMap

if TYPE_CHECKING:
    from perception import Visibility


def near_route(points: np.ndarray, route: np.ndarray, radius_m: float) -> np.ndarray:
    """``(k,)`` bool: which ``points (k, 2)`` lie within ``radius_m`` of the polyline
    ``route (m, 2)`` (a single vertex is a disc), metres."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    rt = np.asarray(route, dtype=float).reshape(-1, 2)
    out = np.zeros(pts.shape[0], dtype=bool)
    if not pts.shape[0] or not rt.shape[0]:
        return out
    r2 = radius_m * radius_m
    out |= (((pts[:, None, :] - rt[None, :, :]) ** 2).sum(axis=2) <= r2).any(axis=1)
    for a, b in zip(rt[:-1], rt[1:]):
        ab = b - a
        n2 = float(ab @ ab)
        if n2 <= 1e-18:
            continue
        t = np.clip((pts - a) @ ab / n2, 0.0, 1.0)
        foot = a + t[:, None] * ab
        out |= ((pts - foot) ** 2).sum(axis=1) <= r2
    return out


@dataclass
class _Mate:
    route: np.ndarray | None = None  # (m, 2) where it may be now; None: not heard of
    pending: list[int] = field(default_factory=list)  # scans by others during its move
    alive: bool = True


class TeammateBodies:
    """Applies the rule of the module docstring to an :class:`ExploredMap`.

    Parameters
    ----------
    emap : ExploredMap
        The map every observation goes into (through :meth:`observed`).
    n_robots : int
    radius_m : float or None
        The body disc radius, metres; None turns the rule off (observations are added
        as they are).
    """

    def __init__(self, emap: ExploredMap, n_robots: int, radius_m: float | None) -> None:
        if radius_m is not None and not (math.isfinite(radius_m) and radius_m > 0):
            raise ValueError(f"TeammateBodies radius_m must be finite and > 0 or None, got {radius_m!r}")
        if n_robots < 1:
            raise ValueError(f"TeammateBodies n_robots must be >= 1, got {n_robots}")
        self.emap = emap
        self.radius_m = radius_m
        self._mates = [_Mate() for _ in range(n_robots)]
        self._routes: dict[int, list[np.ndarray]] = {}  # map index -> routes masked in it
        self._index: dict[int, int] = {}  # id(visibility) -> map index
        self._robot_of: dict[int, int] = {}  # map index -> robot

    def _check(self, robot: int) -> _Mate:
        if not (0 <= int(robot) < len(self._mates)):
            raise ValueError(f"robot index {robot} outside 0..{len(self._mates) - 1}")
        return self._mates[int(robot)]

    # ---------------------------------------------------------------- events
    def commanded(self, robot: int, points: np.ndarray) -> None:
        """A move was sent to ``robot``: ``points (k, 2)`` metres, its waypoints in order
        (or one target; call again for each further target of the same move)."""
        mate = self._check(robot)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if mate.route is None or not pts.shape[0]:
            return
        mate.route = np.vstack((mate.route, pts))

    def lost(self, robot: int) -> None:
        """``robot`` is out: its body, wherever it stopped, is an obstacle from now on."""
        mate = self._check(robot)
        mate.alive = False
        mate.pending = []

    def restored(self, robot: int) -> None:
        """``robot`` is back: where its body is, its next observation says."""
        mate = self._check(robot)
        mate.alive, mate.route, mate.pending = True, None, []

    def observed(self, robot: int, vis: Visibility) -> int:
        """Add ``robot``'s observation to the map, dropping body returns; its map index."""
        mate = self._check(robot)
        index = self.emap.add(vis)
        self._index[id(vis)] = index
        self._robot_of[index] = int(robot)
        if self.radius_m is None:
            return index
        here = np.asarray(vis.origin, dtype=float).reshape(1, 2)
        routes = []
        for j, other in enumerate(self._mates):
            if j == robot or not other.alive:
                continue
            if other.route is None or other.route.shape[0] > 1:
                other.pending.append(index)  # not heard of yet, or on its way
            if other.route is not None:
                routes.append(other.route)
        self._mask(index, routes)
        # where this robot has been since its last observation, for the scans of others
        # taken meanwhile (and where it stood before it was first heard of)
        mine = here if mate.route is None else np.vstack((mate.route, here))
        for earlier in mate.pending:
            if self._robot_of.get(earlier) != robot:
                self._mask(earlier, [mine])
        mate.pending = []
        mate.route = here
        return index

    # ---------------------------------------------------------------- queries
    def index_of(self, vis: Visibility) -> int | None:
        """The map index of an observation added through :meth:`observed`."""
        return self._index.get(id(vis))

    def on_body(self, vis: Visibility, points: np.ndarray) -> np.ndarray:
        """``(k,)`` bool: which ``points (k, 2)`` of observation ``vis`` are body returns."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(pts.shape[0], dtype=bool)
        index = self.index_of(vis)
        if self.radius_m is None or index is None:
            return out
        for route in self._routes.get(index, ()):
            out |= near_route(pts, route, self.radius_m)
        return out

    def on_lost_body(self, points: np.ndarray) -> np.ndarray:
        """``(k,)`` bool: which ``points (k, 2)`` lie within ``radius_m`` of where a lost robot
        was last known to be (its chassis is an obstacle from then on, but no surface of
        the environment to see)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.zeros(pts.shape[0], dtype=bool)
        if self.radius_m is None:
            return out
        for mate in self._mates:
            if not mate.alive and mate.route is not None:
                out |= near_route(pts, mate.route, self.radius_m)
        return out

    def _mask(self, index: int, routes: list[np.ndarray]) -> None:
        if not routes or self.radius_m is None:
            return
        self._routes.setdefault(index, []).extend(r.copy() for r in routes)
        raw = self.emap.raw_boundary_of(index)
        drop = np.zeros(raw.shape[0], dtype=bool)
        for route in routes:
            drop |= near_route(raw, route, self.radius_m)
        if drop.any():
            self.emap.drop_boundary(index, drop)
