"""The list ``L`` of unexplored horizons (Algorithm 1 steps 2, 10, 11, 24; Algorithm 2 step 6).

When is a horizon "seen"? A horizon found from vantage ``x`` hides the surface that goes on
behind its occluding point ``near``. We call it seen (explored) once some vantage point, of
any observer, has reconstructed boundary points within ``probe_m`` of ``near`` that lie on
the hidden side of it (beyond ``near`` along the grazing ray, on the occluder's side; see
:func:`hidden_side_seen`), or once a free-space probe on the grazing ray just behind
``near`` (:func:`probe_point`) is visible from another vantage point or lies outside the
arena (a wall of the arena seen edge-on hides nothing). That is the paper's "remove those edges
from L that are currently visible" and, for several observers, "exclude those theta_{j,k}
for which Xi >= 0", asked of the hidden surface next to the horizon rather than of a single
point far out: a probe far along the tangent ray of a disc is visible from the front of the
disc while the surface right behind the horizon is not, so the probe stays within a few
bins of arc of ``near``.

Two detections are the same horizon when their occluding points lie within ``merge_m`` and
they occlude on the same side; the newer detection replaces the older one (its vantage
point is the more recent). A horizon that an observer has already gone past (its Algorithm 1
step is done) is *closed*: later detections of the same horizon are not listed again, which
bounds the work on horizons whose hidden side can never be reached.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from planning.explored_map import ExploredMap

if TYPE_CHECKING:
    from perception import Horizon, Visibility


@dataclass
class OpenEdge:
    """One listed horizon.

    Attributes
    ----------
    id : int
        Unique, increasing.
    horizon : perception.Horizon
        The latest detection.
    vis : perception.Visibility
        The visibility function it was detected in (its ``origin`` is the vantage point
        Algorithm 1 step 14 backtracks to).
    robot : int
        The observer that detected it.
    probe : (2,) float64, metres
        The occluding point the hidden surface is searched around.
    claimed_by : int or None
        The robot currently working on it.
    """

    id: int
    horizon: Horizon
    vis: Visibility
    robot: int
    probe: np.ndarray
    claimed_by: int | None = None

    @property
    def vantage(self) -> np.ndarray:
        return np.asarray(self.vis.origin, dtype=float)

    @property
    def near(self) -> np.ndarray:
        return np.asarray(self.horizon.near, dtype=float)


def is_grazing(vis: Visibility, horizon: Horizon, *, tol_m: float) -> bool:
    """Whether an edge hides nothing: a flat surface seen edge-on, or a concave turn.

    The edge detector of eq. 4 flags any steep jump of ``rho``. A straight wall seen almost
    edge-on jumps steeply between neighbouring bins (often several times in a row), and so
    does a concave corner of the room seen obliquely, although nothing lies hidden behind
    either. With ``prev`` the sample before the occluding point ``near`` on its piece, the
    edge is dismissed when the far point lies within ``tol_m + 0.05 |far - near|`` of the line
    ``prev -> near`` (the surface simply goes on) or on the observer's side of it (the surface
    turns towards the observer). A piece of a single sample is tested against the far side
    instead: ``near`` on the line through the far point and the next far sample. A true
    occluder fails the test: past a convex horizon the near piece turns away from the
    observer, so the far surface lies beyond the line, away from the observer.
    """
    if horizon.far is None:
        return False
    m = int(np.asarray(vis.theta).shape[0])
    piece = np.asarray(vis.piece)
    orig = np.asarray(vis.originators, dtype=float)
    side = int(horizon.side)
    i0 = int(horizon.index)
    near = np.asarray(horizon.near, dtype=float)
    far = np.asarray(horizon.far, dtype=float)
    origin = np.asarray(vis.origin, dtype=float)
    jump = float(np.hypot(*(far - near)))
    prev = (i0 + side) % m
    if piece[prev] == piece[i0] and np.all(np.isfinite(orig[prev])):
        t = near - orig[prev]
        n = float(np.hypot(*t))
        if n > 1e-9:
            normal = np.array([-t[1], t[0]]) / n
            s_far = float((far - near) @ normal)
            s_obs = float((origin - near) @ normal)
            if abs(s_far) < tol_m + 0.05 * jump:
                return True
            return s_far * s_obs > 0
    j = (i0 - 2 * side) % m
    if np.all(np.isfinite(orig[j])):
        t = orig[j] - far
        n = float(np.hypot(*t))
        if n > 1e-9:
            normal = np.array([-t[1], t[0]]) / n
            return abs(float((near - far) @ normal)) < tol_m + 0.05 * jump
    return False


def probe_point(vis: Visibility, horizon: Horizon, tol_m: float) -> np.ndarray:
    """``(2,)`` a free-space probe just behind the horizon, on its grazing ray, metres.

    At ``2 a_min`` past ``near`` along the ray from the vantage point (``a_min`` as in
    :func:`hidden_side_seen`): hidden from that vantage point by construction, close enough
    to the occluder that only vantage points seeing round it see the probe.
    """
    origin = np.asarray(vis.origin, dtype=float)
    near = np.asarray(horizon.near, dtype=float)
    ray = near - origin
    rng = max(float(np.hypot(*ray)), 1e-12)
    a = 2.0 * (rng * float(vis.bin_width_rad) + tol_m)
    return near + a * ray / rng


def hidden_side_seen(vis: Visibility, horizon: Horizon, points: np.ndarray, radius_m: float,
                     tol_m: float) -> bool:
    """Whether some of ``points`` lie on the hidden side of ``horizon`` close to it.

    With ``t`` the unit ray from the vantage point through the occluding point ``near`` and
    ``n`` the unit normal towards the occluding side, a point ``q`` counts when
    ``|q - near| <= radius_m``, ``(q - near) . t >= a_min`` and ``(q - near) . n >= -tol_m``,
    where ``a_min`` is one bin of arc at ``|near - origin|`` plus ``tol_m``: it lies beyond the
    horizon along the grazing ray, on the occluder's side of it -- where the surface goes on
    out of sight. The test is geometric rather than ``Xi < 0`` because the hidden surface of a
    smooth occluder crowds into the one bin next to the jump, where binned ``rho`` cannot
    tell it from the far side.
    """
    if points.shape[0] == 0:
        return False
    origin = np.asarray(vis.origin, dtype=float)
    near = np.asarray(horizon.near, dtype=float)
    d = points - near
    close = np.hypot(d[:, 0], d[:, 1]) <= radius_m
    if not close.any():
        return False
    ray = near - origin
    rng = float(np.hypot(*ray))
    if rng < 1e-12:
        return False
    t = ray / rng
    n = np.array([-t[1], t[0]]) * int(horizon.side)
    a_min = rng * float(vis.bin_width_rad) + tol_m
    d = d[close]
    return bool(np.any((d @ t >= a_min) & (d @ n >= -tol_m)))


@dataclass
class EdgeBook:
    """Open and closed horizons of a fleet over one explored map.

    Attributes
    ----------
    probe_m : float
        Radius around a horizon's occluding point searched for hidden surface, metres.
    merge_m : float
        Detections closer than this are one horizon, metres.
    shadow_tol_m : float
        How far inside the shadow (``-Xi``) a boundary point must lie to count, metres.
    grazing_tol_m : float
        Straightness tolerance of :func:`is_grazing`, metres.
    """

    emap: ExploredMap
    probe_m: float
    merge_m: float
    shadow_tol_m: float
    grazing_tol_m: float = 0.02
    open: dict[int, OpenEdge] = field(default_factory=dict)
    closed_near: list[tuple[np.ndarray, int]] = field(default_factory=list)
    _next_id: int = 0

    def _hidden_surface_seen(
        self, vis: Visibility, horizon: Horizon, points: np.ndarray, probe_seen: Callable[[np.ndarray], bool]
    ) -> bool:
        near = np.asarray(horizon.near, dtype=float)
        probe = probe_point(vis, horizon, self.shadow_tol_m)
        if not bool(self.emap.in_bounds(np.array([near, probe])).all()):
            return True
        if hidden_side_seen(vis, horizon, points, self.probe_m, self.shadow_tol_m):
            return True
        return probe_seen(probe)

    def prune(self, vis: Visibility) -> list[OpenEdge]:
        """Drop the listed horizons whose hidden side ``vis`` shows; returns them."""
        if not self.open:
            return []
        pts = np.asarray(vis.originators, dtype=float)
        pts = pts[np.all(np.isfinite(pts), axis=1)]

        def seen_by_new(p: np.ndarray) -> bool:
            return bool(np.asarray(vis.xi(p[None, :]), dtype=float)[0] >= 0.0)

        gone = [e for e in self.open.values()
                if e.vis is not vis and self._hidden_surface_seen(e.vis, e.horizon, pts, seen_by_new)]
        for e in gone:
            del self.open[e.id]
        return gone

    def _is_closed(self, near: np.ndarray, side: int) -> bool:
        return any(
            s == side and float(np.hypot(*(near - p))) < self.merge_m for p, s in self.closed_near
        )

    def _match_open(self, near: np.ndarray, side: int) -> OpenEdge | None:
        best, best_d = None, self.merge_m
        for e in self.open.values():
            if int(e.horizon.side) != side:
                continue
            d = float(np.hypot(*(e.near - near)))
            if d < best_d:
                best, best_d = e, d
        return best

    def ingest(self, robot: int, vis: Visibility) -> list[OpenEdge]:
        """List the horizons of ``vis`` not yet seen; returns the open edges ``vis`` shows.

        ``vis`` must already be in the explored map.
        """
        shown: list[OpenEdge] = []
        horizons = list(vis.horizons)
        if not horizons:
            return shown
        own = len(self.emap.visibilities) - 1

        def seen_by_others(p: np.ndarray) -> bool:
            return bool(self.emap.xi(p[None, :], exclude=own)[0] >= 0.0)

        for h in horizons:
            near = np.asarray(h.near, dtype=float)
            side = int(h.side)
            around = self.emap.boundary_near(near, self.probe_m, exclude=own)
            if self._hidden_surface_seen(vis, h, around, seen_by_others) or self._is_closed(near, side):
                continue
            if is_grazing(vis, h, tol_m=self.grazing_tol_m):
                continue
            match = self._match_open(near, side)
            if match is not None:
                match.horizon, match.vis, match.probe, match.robot = h, vis, near.copy(), robot
                if match not in shown:
                    shown.append(match)
                continue
            edge = OpenEdge(self._next_id, h, vis, robot, near.copy())
            self._next_id += 1
            self.open[edge.id] = edge
            shown.append(edge)
        return shown

    def close(self, edge: OpenEdge) -> None:
        """Mark a horizon as gone past: drop it and never list it again."""
        self.open.pop(edge.id, None)
        self.closed_near.append((edge.near.copy(), int(edge.horizon.side)))

    def release(self, robot: int) -> None:
        """Free every claim held by ``robot``."""
        for e in self.open.values():
            if e.claimed_by == robot:
                e.claimed_by = None
