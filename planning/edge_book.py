"""The list ``L`` of unexplored horizons (Algorithm 1 steps 2, 10, 11, 24; Algorithm 2 step 6).

When a horizon counts as seen is in :mod:`planning.side_tests` (:class:`~planning.side_tests.SideTests`,
which the book inherits).

Two detections are the same horizon when their occluding points lie within ``merge_m`` and
they occlude on the same side; the newer detection replaces the older one (its vantage
point is the more recent). A horizon that an observer has already gone past (its Algorithm 1
step is done) is *closed*. The corner of a polygon stays the same point from every vantage
point, so a closed horizon may be listed again when seen anew, but only up to
``max_approaches`` times in all: that bounds the work on horizons whose hidden side cannot
be reached. Going past a horizon closes it only if the observation from where the step
ended leaves none of its hidden sides unseen (:meth:`EdgeBook.reopen_if_unseen`): otherwise
it is listed again, marked ``retry``, within the same ``max_approaches`` bound.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree

from planning.explored_map import ExploredMap
from planning.horizon_sides import SHADOW_TOL_SIGMAS, is_grazing
from planning.side_tests import SideTests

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
    near_seen, far_seen : bool
        Whether the hidden surface behind the occluding point, and the cast shadow next to
        the far point, have been seen (the horizon is explored when both have).
    by_teammate : bool
        The occluding point is a teammate's body return (:mod:`planning.teammates`) in the
        scan it was last detected in. Nothing of the environment lies behind a body, so
        its near side counts as seen; what is left is the shadow the body casts on the far
        surface, which will likely open by itself once the teammate moves on, so such a
        horizon is chosen only when nothing else is left.
    retry : bool
        It was gone past once and the step's observation left a hidden side unseen
        (:meth:`EdgeBook.reopen_if_unseen`); the planner's next attempt goes to a point past
        it by a path rather than repeating the step from the same vantage point.
    surveyed : bool
        Closed with a hidden side still unseen, a robot was sent past it once more by a
        path (:meth:`EdgeBook.hidden_left`); if that did not show it either, it is work
        no robot could do.
    redetected : bool
        Never listed: a detection of a horizon already gone past ``max_approaches`` times
        that still hides surface (:meth:`EdgeBook.ingest`), kept among the closed ones so
        that :meth:`EdgeBook.hidden_left` knows of it.
    """

    id: int
    horizon: Horizon
    vis: Visibility
    robot: int
    probe: np.ndarray
    claimed_by: int | None = None
    near_seen: bool = False
    far_seen: bool = False
    by_teammate: bool = False
    retry: bool = False
    surveyed: bool = False
    redetected: bool = False

    @property
    def vantage(self) -> np.ndarray:
        return np.asarray(self.vis.origin, dtype=float)

    @property
    def near(self) -> np.ndarray:
        return np.asarray(self.horizon.near, dtype=float)


@dataclass
class EdgeBook(SideTests):
    """Open and closed horizons of a fleet over one explored map.

    Attributes
    ----------
    probe_m : float
        Radius around a horizon's occluding point searched for hidden surface, metres.
    merge_m : float
        Detections closer than this are one horizon, metres.
    shadow_tol_m : float
        How far inside the shadow (``-Xi``) a boundary point must lie to count, metres; at
        least, see :meth:`shadow_tol`.
    shadow_tol_sigmas : float
        With a noisy sensor, how many standard deviations of its range noise (at the range
        of the point tested, from the horizon's vantage point) a boundary point must lie
        inside the shadow to count (:meth:`shadow_tol`).
    grazing_tol_m : float
        Straightness tolerance of :func:`~planning.horizon_sides.is_grazing`, metres.
    max_approaches : int
        How many times the same horizon (same place, same side) may be gone past before
        further detections of it are ignored.
    near_gap_m : float or None
        See :meth:`near_gap`.
    refresh_matches : bool
        A new detection of a listed horizon replaces the listed one (its vantage point is
        the more recent, which is where horizon chasing backtracks to). ``False`` keeps the
        listed one and skips the new detection's test (a planner that never goes back to
        a horizon, the random walk, needs only to know whether it is seen, which
        :meth:`prune` keeps up to date).
    drop_without_room : bool
        List no horizon, and drop a listed one, once the map leaves no room for surface
        unseen at its unseen sides (:meth:`_room_to_hide`). The room test is a cell's
        resolution: a sliver of surface thinner than a cell can slip it (on one of fifty
        layouts of discs, Appendix C's setting, horizon chasing saw 99.3 % instead of all
        of the boundary with it), so only the random walk, which never goes for a listed
        horizon and only asks whether one hides surface, uses it.
    on_body : callable or None
        ``on_body(vis, points (k, 2)) -> (k,) bool``: which points of the observation
        ``vis`` are teammates' body returns (:meth:`planning.teammates.TeammateBodies.on_body`).
        A horizon whose occluding point is one hides nothing behind it (near side seen);
        one whose far point is one casts its shadow on a robot, not on the environment,
        so only its near side is left to see (far side seen).
    """

    emap: ExploredMap
    probe_m: float
    merge_m: float
    shadow_tol_m: float
    grazing_tol_m: float = 0.02
    shadow_tol_sigmas: float = SHADOW_TOL_SIGMAS
    max_approaches: int = 2
    near_gap_m: float | None = None
    refresh_matches: bool = True
    drop_without_room: bool = False
    skip_grazing: bool = False
    on_body: Callable[[Visibility, np.ndarray], np.ndarray] | None = None
    open: dict[int, OpenEdge] = field(default_factory=dict)
    closed_near: list[tuple[np.ndarray, int]] = field(default_factory=list)
    closed_count: int = 0
    closed: dict[int, OpenEdge] = field(default_factory=dict)
    _next_id: int = 0
    _hidden_cache: tuple[int, list[OpenEdge]] | None = None
    _closed_arrays: tuple[np.ndarray, np.ndarray] | None = None  # closed_near as (n, 2), (n,)

    def remark(self) -> list[OpenEdge]:
        """Apply :attr:`on_body` again to every listed horizon (a teammate's position may
        become known after the scan that showed it); drop those now seen, return them."""
        gone = []
        for e in self.open.values():
            near_body, far_body = self._body_sides(e.vis, e.horizon)
            e.by_teammate = near_body
            if self._mark(e, near_body, far_body):
                gone.append(e)
        return self._drop(gone)

    @staticmethod
    def _mark(edge: OpenEdge, near_ok: bool, far_ok: bool) -> bool:
        """Record sides now seen; whether both are."""
        edge.near_seen |= near_ok
        edge.far_seen |= far_ok
        return edge.near_seen and edge.far_seen

    def _drop(self, gone: list[OpenEdge]) -> list[OpenEdge]:
        for e in gone:
            del self.open[e.id]
        return gone

    def prune(self, vis: Visibility, points: np.ndarray | None = None) -> list[OpenEdge]:
        """Drop the listed horizons whose hidden sides are now seen; returns them.

        ``points (k, 2)``: the boundary points ``vis`` added to the map (default: its
        finite originators).
        """
        if not self.open:
            return []
        if points is None:
            pts = np.asarray(vis.originators, dtype=float)
            pts = pts[np.all(np.isfinite(pts), axis=1)]
        else:
            pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if pts.shape[0] == 0:
            return []
        # the new scan may have closed the last unknown space near one: no room left at
        # its unseen sides, whatever the new points show of them
        gone = [e for e in self.open.values() if not self._room_to_hide(e)] if self.drop_without_room else []
        dropped = {e.id for e in gone}
        tree = cKDTree(pts)
        origin = np.asarray(vis.origin, dtype=float)
        for e in self.open.values():
            if e.vis is vis or e.id in dropped:
                continue
            # only the new points around the horizon can show its sides
            near_pts = pts[tree.query_ball_point(e.near, self.probe_m)]
            far = e.horizon.far
            far_pts = pts[tree.query_ball_point(np.asarray(far, dtype=float), self.probe_m)] \
                if far is not None else pts[:0]
            if near_pts.shape[0] == 0 and far_pts.shape[0] == 0:
                continue
            before = (e.near_seen, e.far_seen)
            seers = np.broadcast_to(origin, near_pts.shape)
            if self._mark(e, *self._sides_seen(e.vis, e.horizon, near_pts, far_pts, seers)):
                gone.append(e)
            elif self.drop_without_room and (e.near_seen, e.far_seen) != before and not self._room_to_hide(e):
                gone.append(e)  # a side newly seen leaves no room at the other
        return self._drop(gone)

    def _is_closed(self, near: np.ndarray, side: int) -> bool:
        """Whether the horizon has been gone past ``max_approaches`` times already."""
        if not self.closed_near:
            return False
        if self._closed_arrays is None or self._closed_arrays[0].shape[0] != len(self.closed_near):
            self._closed_arrays = (np.array([p for p, _ in self.closed_near]),
                                   np.array([s for _, s in self.closed_near]))
        pts, sides = self._closed_arrays
        count = np.count_nonzero((sides == side) & (np.hypot(*(near - pts).T) < self.merge_m))
        return count >= self.max_approaches

    def _match_open(self, near: np.ndarray, side: int) -> OpenEdge | None:
        best, best_d = None, self.merge_m
        for e in self.open.values():
            if int(e.horizon.side) != side:
                continue
            d = float(np.hypot(*(e.near - near)))
            if d < best_d:
                best, best_d = e, d
        return best

    def ingest(self, robot: int, vis: Visibility, index: int | None = None) -> list[OpenEdge]:
        """List the horizons of ``vis`` not yet seen; returns the open edges ``vis`` shows.

        ``vis`` must already be in the explored map, at ``index`` (default: the latest
        added); its own points are left out of the side tests. Horizons whose occluding
        point is a teammate's body return (:attr:`on_body`) are listed with
        ``by_teammate`` set.
        """
        shown: list[OpenEdge] = []
        horizons = list(vis.horizons)
        if not horizons:
            return shown
        own = len(self.emap.visibilities) - 1 if index is None else int(index)
        for h in horizons:
            near = np.asarray(h.near, dtype=float)
            side = int(h.side)
            if self.skip_grazing and is_grazing(vis, h, tol_m=self.grazing_tol_m):
                continue
            if self._is_closed(near, side):
                self._keep_redetected(robot, vis, h, own)
                continue
            if not self.refresh_matches and self._match_open(near, side) is not None:
                continue  # listed already; :meth:`prune` keeps its sides up to date
            if self.drop_without_room and not self._room_to_hide_sides(h, False, False):
                continue  # no room at either side: the side tests below could not list it
            n_ok, f_ok = self._sides_seen_around(vis, h, own)
            by_teammate, far_body = self._body_sides(vis, h)
            n_ok |= by_teammate
            f_ok |= far_body
            if (n_ok and f_ok) or (self.drop_without_room and not self._room_to_hide_sides(h, n_ok, f_ok)):
                continue
            match = self._match_open(near, side)
            if match is not None:
                match.horizon, match.vis, match.probe, match.robot = h, vis, near.copy(), robot
                match.near_seen, match.far_seen = n_ok, f_ok
                match.by_teammate = by_teammate
                if match not in shown:
                    shown.append(match)
                continue
            edge = OpenEdge(self._next_id, h, vis, robot, near.copy(), near_seen=n_ok, far_seen=f_ok,
                            by_teammate=by_teammate)
            self._next_id += 1
            self.open[edge.id] = edge
            shown.append(edge)
        return shown

    def _keep_redetected(self, robot: int, vis: Visibility, h: Horizon, own: int) -> None:
        """Keep a detection of a horizon gone past ``max_approaches`` times among the closed
        ones (``redetected``, one per place and side: the latest) when it hides surface.

        Why: the side tests ask whether the hidden surface *starts* seen, and leave what
        lies further behind to the horizons of the views that saw the start; one standing
        where closed ones do is not listed. On ``fig4b`` (tank, robust estimators) a third
        view of the right spiral's tip saw its end but not the inner face behind it, and
        without this record the run said ``finished`` with that face unseen.
        """
        n_ok, f_ok = self._sides_seen_around(vis, h, own)
        near_body, far_body = self._body_sides(vis, h)
        n_ok |= near_body
        f_ok |= far_body
        near = np.asarray(h.near, dtype=float)
        side = int(h.side)
        kept = next((e for e in self.closed.values() if e.redetected and int(e.horizon.side) == side
                     and float(np.hypot(*(e.near - near))) < self.merge_m), None)
        if n_ok and f_ok and kept is None:
            return
        self._hidden_cache = None
        if kept is None:
            kept = OpenEdge(self._next_id, h, vis, robot, near.copy(), redetected=True)
            self._next_id += 1
            self.closed[kept.id] = kept
        kept.horizon, kept.vis, kept.probe, kept.robot = h, vis, near.copy(), robot
        kept.near_seen, kept.far_seen, kept.by_teammate = n_ok, f_ok, near_body

    def reopen_if_unseen(self, edge: OpenEdge) -> bool:
        """List a horizon that was gone past again when its hidden sides are still unseen.

        Called once the observer sent past ``edge`` has observed from where its step ended.
        The step aims at a point past the horizon, but the buffer or another obstacle may
        have turned it away before the surface behind the horizon came into view; closing
        the horizon then drops surface that a later step could show. It is listed again
        (``retry`` set, unclaimed) when, with every boundary point of the map now known,
        :meth:`_sides_seen` still finds a side unseen, no open horizon stands at the same
        place, and it has been gone past fewer than ``max_approaches`` times. Returns
        whether it was listed again.
        """
        near = edge.near
        side = int(edge.horizon.side)
        if edge.id in self.open or self._is_closed(near, side) or self._match_open(near, side) is not None:
            return False
        own = next((i for i, v in enumerate(self.emap.visibilities) if v is edge.vis), None)
        if self._mark(edge, *self._sides_seen_around(edge.vis, edge.horizon, own)):
            return False
        edge.retry = True
        edge.claimed_by = None
        self.open[edge.id] = edge
        return True

    def close(self, edge: OpenEdge) -> None:
        """Mark a horizon as gone past: drop it from the list (it is listed again only
        within ``max_approaches``, see the module docstring); it is kept among the closed
        ones for :meth:`hidden_left`."""
        self.open.pop(edge.id, None)
        self.closed_near.append((edge.near.copy(), int(edge.horizon.side)))
        self.closed_count += 1
        self.closed[edge.id] = edge
        self._hidden_cache = None

    def hidden_left(self) -> list[OpenEdge]:
        """Closed horizons whose hidden sides the map still has not seen (rechecked
        against the whole map; horizons listed again, or standing where a listed one
        stands, left out), in the order they were found.

        Going past a horizon by Algorithm 1's step does not always show what it hides (the
        buffer or another obstacle turns the step away, a dent hides its floor from every
        point of the step); such surface is the "obstacle boundary not yet seen" that
        a run may not call finished while a robot could still go and look at it.
        """
        if self._hidden_cache is not None and self._hidden_cache[0] == self.emap.version:
            return list(self._hidden_cache[1])
        left = []
        for edge in self.closed.values():
            if edge.id in self.open or self._match_open(edge.near, int(edge.horizon.side)) is not None:
                continue
            if edge.near_seen and edge.far_seen:
                continue
            own = next((i for i, v in enumerate(self.emap.visibilities) if v is edge.vis), None)
            if not self._mark(edge, *self._sides_seen_around(edge.vis, edge.horizon, own)) \
                    and self._room_to_hide(edge):
                left.append(edge)
        self._hidden_cache = (self.emap.version, left)
        return list(left)

    def _room_to_hide(self, edge: OpenEdge) -> bool:
        """Whether the map leaves room for surface unseen at each unseen side of ``edge``:
        unknown space touching free space within ``probe_m`` of it
        (:meth:`planning.explored_map.ExploredMap.open_unknown_near`).

        Why: with range noise the point tests of :meth:`_sides_seen` can fail on surface
        that is seen. A face seen at grazing incidence by a noisy scan breaks into false
        horizons in its middle; later scans show the face on, but the noise scatters its
        points around the grazing ray, and the near-side test finds none clearly behind
        or ahead. When every cell around such a side is known, seen free or holding a
        boundary point with only the obstacle's inside unknown behind it, there is no
        surface left there to see. On ``fig7`` with the ``rplidar`` noise, seed 4, three
        such horizons in the middle of flat faces ended a run that had seen all of the
        boundary as ``unreachable``. With ``drop_without_room`` the same rule keeps such
        horizons off the list (:meth:`ingest`, :meth:`prune`): a random walk on a Fig. 5
        world had seen every boundary sample and still walked to its 400-step cap for two
        corner horizons.
        """
        return self._room_to_hide_sides(edge.horizon, edge.near_seen, edge.far_seen)

    def release(self, robot: int) -> None:
        """Free every claim held by ``robot``."""
        for e in self.open.values():
            if e.claimed_by == robot:
                e.claimed_by = None
