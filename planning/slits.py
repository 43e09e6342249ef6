"""Slits: gaps in a scan's surface too shallow for an edge, where a notch may hide surface.

Eq. 4 marks an edge between two bins when the slope ``|d rho / d theta|`` exceeds
``sqrt(1 / threshold - 1)``: 13 m/rad with 1080 bins, a jump of 7.6 cm from one bin to the
next. Where two obstacles meet in a concave junction (the notch where two of Fig. 5's
overlapping discs join), a scan from the side sees one face down to the junction and the
other face only from some way out of it: the piece of the second face next to the junction
hides behind the first. When that jump is below eq. 4's, no horizon marks it. Algorithm 1
then never goes to see it, and the map has no unknown cell there to chase either (the
sliver is smaller than a map cell). On the Fig. 5 worlds (point observer, ideal LIDAR
through the link), such notches are where every run that ended ``finished`` below 99 % of
the boundary left most of its unseen surface. In fig5@226 (97.7 %), 6 of the 8 unseen
pieces (34 of the 40 unseen boundary samples) lie at a notch.

A *slit* of a scan is a pair of neighbouring originators, bins ``i`` and ``i + 1``, both
with data and no edge between them, such that:

- the two originators are at least ``min_length_m`` apart (the planner uses the map's cell
  size; at 1.5 m a frontal surface is sampled every 0.9 cm with 1080 bins);
- the scan's polyline turns away from the vantage point (concave) by at least
  ``min_turn_rad`` at one end of the chord: the far face of a notch starts at a kink. The
  turn is the larger of the turn at the end's originator and the turn over its last two
  (from the chord before the one next to it): a sample that falls on the bend itself
  splits the kink in two (fig5@573 with the robust estimators: 0.32 and 0.28 rad, each
  under the 0.3 rad of the test). An end beside an edge has no turn to measure (it is a
  horizon's occluding point); it counts as a kink when the chord is longer than
  :data:`TANGENT_CHORD_RATIO` times its neighbour on the other side. Near a smooth
  tangency the samples' spacing along the surface grows like ``sqrt(n)`` with the bins
  ``n`` from the tangent, so the last chord is at most ``1 / (sqrt 2 - 1) = 2.41`` times
  the one before it; a longer one spans a pocket behind the occluding point (fig5@573
  again: 13 cm against 4.2 cm, the notch's floor and step hidden behind it);
- the ranges of the two differ by more than the sensor's noise can explain:
  :data:`NOISE_SIGMAS` standard deviations of the difference of two independent readings
  (``sqrt 2`` times the noise model's ``sigma`` at that range, from the scan's
  :class:`~perception.VisibilityConfig`). Without it, a noisy scan is full of kinks: on
  fig7 with the ``rplidar`` noise (2 mm + 1 %), seeds 0-3 took 42-67 vantage points against
  14-27 without any look; with this test they take 16-28.

Convex surface bends towards the vantage point: a grazing view of a smooth occluder makes
long chords too, but with convex turns. So the turn test (choice) keeps the slits that can
be notches.

A slit counts as filled once other scans have seen into it:

- a boundary point in the middle of its chord (:data:`FILL_SPAN`), that is, surface seen
  inside the gap (points near either end do not count: they may be the surface on either
  side of the gap, seen from elsewhere);
- and past each concave end, a point of a scan other than the one that found it, within
  :data:`KINK_FILL` of the chord's length: the surface beyond the junction. Without this,
  the runs that still finished below 99 % of the boundary were slits whose chord ran along
  one face at a grazing angle: other scans had seen its middle, and the unseen surface lay
  just past its concave end (fig5@871, fig5@649, fig5@662).

Measured without the look, at the end of the Fig. 5 runs of seeds 0-29 (map cell 5 cm,
0.3 rad): 16 slits were still unfilled, in 11 of the 30 runs, and 13 of them had unseen
boundary within 6 cm.

Each horizon planner that goes on after its list empties (``StopRule.EXPLORED``) looks
into every unfilled slit once (:class:`planning.HorizonPlanner`), from a point in front of
its chord (:meth:`SlitBook.goals`). It does so before it says ``finished``. A slit still
unfilled after that look is no longer work: a sparse grazing view of a smooth surface looks
the same and may never fill.

What the look gives, on 1000 Fig. 5 worlds (point observer, ideal LIDAR through the link,
``bench/planning_compare.py --seeds 1000 --planners horizon``): without it, with the fill
test of the chord's middle alone, and with the test past the kink as well (the default):

==============  ===========================  ======================
perception      runs finished below 99 %     steps: median / max
==============  ===========================  ======================
``paper``       17 / 3 / 0                   21 / 22 / 23; 35 / 36 / 38
``robust``      7 / 4 / 2 (worst 0.988)      19 / 19 / 20; 30 / 30 / 31
==============  ===========================  ======================

With the two-vertex turn and the chord-ratio rule for ends at an edge (above), on the same
1000 worlds: ``paper`` 0 finished below 99 % (985 finished, median 23, max 37; 38 before;
``bench/planning_compare.py --seeds 1000 --planners horizon --perception paper``);
``robust`` 1 (0.986, fig5@888: a dent between two horizons' occluding points, each side
seen near its own horizon only; 993 finished, median 20, max 31; ``fleet reproduce
fig5robust --runs 1000``). 115 of the 1000 robust runs changed, by one step either way in
106 of them. (The robust runs' station now also counts the link's rounding of ranges to
centimetres as noise, ``fleet.run.planners.visibility_config``: then none finished below
99 %, median 20, max 28.)

Where nothing hides: a flat face seen at a grazing angle up to a concave corner makes the
same gap and kink, and the look would find nothing. So a slit whose other side runs on
straight along its chord's line (:data:`STRAIGHT_TOL_M` over :data:`STRAIGHT_SPAN` chord
lengths) is not kept. Measured at the end of runs over the points of the slit's own scan:
at most 2.0 cm off the line on the flat faces of fig4a, fig7, the platform and the test
worlds ``maze`` and ``office``, at least 4.9 cm on the Fig. 5 notches (seeds 0-29, 226, 249,
649, 871). With the tank body that test took fig4a back from 9 vantage points to 8 (as
without any look), ``office`` from 27 to 24 and ``maze`` from 10 to 9; fig6, fig7 and
fig8 never changed. fig7 over the lossy link (``loss 0.2, latency 0.2 s, corrupt 0.01``)
had taken a look at a straight face in 9 of 10 seeds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from planning.free_space import free_path, point_is_safe
from planning.types import StopRule

if TYPE_CHECKING:
    from perception import Visibility
    from planning.config import HorizonConfig
    from planning.explored_map import ExploredMap

#: How many standard deviations of the difference of two noisy ranges a slit's jump in
#: range must exceed (:func:`find_slits`).
NOISE_SIGMAS = 4.0

#: A slit whose other side runs straight on along its chord's line, within this many metres
#: over :data:`STRAIGHT_SPAN` chord lengths, is a flat face seen at a grazing angle up to a
#: concave corner: nothing hides there (:func:`find_slits`).
STRAIGHT_TOL_M = 0.025
STRAIGHT_SPAN = 3.0

#: A slit is filled by a boundary point whose projection on its chord lies within this
#: fraction of the chord's length of its midpoint, and as close to the chord.
FILL_SPAN = 0.25

#: An end of a chord beside an edge has no turn to measure; it counts as a kink when the
#: chord is longer than this many times its neighbour on the other side (:func:`find_slits`).
TANGENT_CHORD_RATIO = 2.5

#: ... and, past each concave end, by a point of another scan within this fraction of the
#: chord's length of that end.
KINK_FILL = 0.5


def _turns(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Signed turn (rad) of the polyline ``p0 -> p1 -> p2`` at ``p1``, rows ``(k, 2)``;
    positive counter-clockwise, NaN where a point is missing."""
    u = p1 - p0
    w = p2 - p1
    return np.arctan2(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0], np.einsum("ij,ij->i", u, w))


def find_slits(vis: Visibility, min_length_m: float, min_turn_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """The slits of ``vis`` (the module docstring): ``(chords, kinks)``, ``chords (k, 2, 2)``
    float64, metres, each the two originators of its chord in bin order, and ``kinks (k, 2)``
    bool, which of its two ends is a concave kink.

    Bins run counter-clockwise about the vantage point, so a surface bending towards the
    vantage point turns clockwise (negative) along them and a concave kink turns positive.
    """
    o = np.asarray(vis.originators, dtype=float)
    m = o.shape[0]
    none = (np.zeros((0, 2, 2)), np.zeros((0, 2), dtype=bool))
    if m < 4:
        return none
    a, b = o, np.roll(o, -1, axis=0)
    length = np.hypot(*(b - a).T)
    edges = np.asarray(vis.edges, dtype=bool)
    rho = np.asarray(vis.rho, dtype=float)
    cfg = vis.config
    noise = NOISE_SIGMAS * math.sqrt(2.0) * (cfg.noise_sigma_m + cfg.noise_sigma_rel * rho)
    with np.errstate(invalid="ignore"):
        jump = np.abs(np.roll(rho, -1) - rho)
        cand = np.flatnonzero(~edges & (length >= min_length_m) & (jump > noise))
    if cand.size == 0:
        return none
    with np.errstate(invalid="ignore"):
        kinks = np.column_stack((_end_kink(o, edges, length, cand, -1, min_turn_rad),
                                 _end_kink(o, edges, length, cand, +1, min_turn_rad)))
    keep = kinks.any(axis=1)
    for n in np.flatnonzero(keep & (kinks.sum(axis=1) == 1)):
        i = int(cand[n])
        if kinks[n, 1]:  # the kink at b: the face runs on back from a
            keep[n] = not _straight(a[i], b[i], a[i], _run_back(o, edges, i, -1))
        else:
            keep[n] = not _straight(a[i], b[i], b[i], _run_back(o, edges, (i + 1) % m, +1))
    cand = cand[keep]
    return np.stack((a[cand], b[cand]), axis=1), kinks[keep]


def _end_kink(o: np.ndarray, edges: np.ndarray, length: np.ndarray, cand: np.ndarray, step: int,
              min_turn_rad: float) -> np.ndarray:
    """``(k,) bool``: whether the chords ``cand`` (bin ``i`` to ``i + 1``) have a concave
    kink at their start (``step = -1``, the originator of bin ``i``) or at their end
    (``step = +1``, that of bin ``i + 1``); see :func:`find_slits` (which calls it with
    invalid-value warnings off: missing originators are NaN)."""
    m = o.shape[0]
    a, b = o[cand], o[(cand + 1) % m]
    if step < 0:
        p1, p2 = o[(cand - 1) % m], o[(cand - 2) % m]
        e1, e2 = edges[(cand - 1) % m], edges[(cand - 2) % m]
        t1 = _turns(p1, a, b)
        t2 = _turns(p2, p1, a) + t1
        other = length[(cand + 1) % m]
        other_edge = edges[(cand + 1) % m]
    else:
        p1, p2 = o[(cand + 2) % m], o[(cand + 3) % m]
        e1, e2 = edges[(cand + 1) % m], edges[(cand + 2) % m]
        t1 = _turns(a, b, p1)
        t2 = t1 + _turns(b, p1, p2)
        other = length[(cand - 1) % m]
        other_edge = edges[(cand - 1) % m]
    # a turn counts only across a continuous piece: no edge beside the chord, nor before
    # the second vertex for the turn over two
    t1 = np.where(e1, np.nan, t1)
    t2 = np.where(e1 | e2, np.nan, t2)
    turned = np.fmax(np.nan_to_num(t1, nan=-math.inf), np.nan_to_num(t2, nan=-math.inf)) >= min_turn_rad
    # an end at an edge: no turn to measure; a chord out of line with a tangency's spacing
    long = e1 & ~other_edge & (length[cand] > TANGENT_CHORD_RATIO * other)
    return turned | long


def _run_back(o: np.ndarray, edges: np.ndarray, j: int, step: int) -> np.ndarray:
    """``(k, 2)`` the originators after bin ``j`` in direction ``step`` (+1 or -1), along
    its continuous piece, at most 25 bins."""
    m = o.shape[0]
    out = []
    k = j
    for _ in range(25):
        nk = (k + step) % m
        if edges[k if step > 0 else nk] or not np.isfinite(o[nk, 0]):
            break
        k = nk
        out.append(o[k])
    return np.array(out).reshape(-1, 2)


def _straight(a: np.ndarray, b: np.ndarray, end: np.ndarray, back: np.ndarray) -> bool:
    """Whether the surface ``back (k, 2)`` beyond the chord's end ``end`` (``a`` or ``b``)
    lies along the chord's line, within :data:`STRAIGHT_TOL_M`, for :data:`STRAIGHT_SPAN`
    chord lengths from ``end`` (a flat face seen at a grazing angle). False when the piece
    is too short to tell."""
    length = float(np.hypot(*(b - a)))
    far = np.flatnonzero(np.hypot(*(back - end).T) >= STRAIGHT_SPAN * length)
    if far.size == 0:
        return False
    normal = np.array([-(b - a)[1], (b - a)[0]]) / length
    return bool(np.max(np.abs((back[: far[0] + 1] - a) @ normal)) <= STRAIGHT_TOL_M)


class SlitBook:
    """The slits found so far, and which have been looked into.

    Parameters
    ----------
    min_length_m, min_turn_rad : float
        The slit test of :func:`find_slits`.
    lam : float
        The buffer ``lambda`` a robot keeps to the seen boundary, metres.
    margin_m : float
        The map's tolerance, metres: the looks of :meth:`goals` stand that much farther
        out, a robot within it of one has looked, and a slit's end within it of the arena's
        walls lies on them.
    separation_m : float
        How far a robot's target keeps from the other robots, metres.
    arena : (xmin, ymin, xmax, ymax) or None, metres
        The arena's walls. A slit with both ends on them spans a stretch of wall or one of
        the arena's corners, seen between two beams: straight walls meeting in a rectangle
        hide nothing from inside (on fig6, fig7 and the platform, the only slits left at the
        end lay on the walls).
    """

    def __init__(self, min_length_m: float, min_turn_rad: float, *, lam: float, margin_m: float,
                 separation_m: float = 0.0, arena: tuple[float, float, float, float] | None = None) -> None:
        self.min_length_m = float(min_length_m)
        self.min_turn_rad = float(min_turn_rad)
        self.lam = float(lam)
        self.margin_m = float(margin_m)
        self.separation_m = float(separation_m)
        self.arena = arena
        self.chords = np.zeros((0, 2, 2))
        self.kinks = np.zeros((0, 2), dtype=bool)
        self.scans = np.zeros(0, dtype=int)
        self.vantages = np.zeros((0, 2))
        self.arcs = np.zeros(0)
        self.looked = np.zeros(0, dtype=bool)
        self.version = 0
        self._unfilled: tuple[tuple[int, int], np.ndarray] | None = None
        self._to_look: tuple[tuple, np.ndarray] | None = None

    def __len__(self) -> int:
        return int(self.chords.shape[0])

    @property
    def mids(self) -> np.ndarray:
        """``(k, 2)`` midpoints of the chords, metres."""
        return self.chords.mean(axis=1)

    @property
    def lengths(self) -> np.ndarray:
        """``(k,)`` chord lengths, metres."""
        return np.hypot(*(self.chords[:, 1] - self.chords[:, 0]).T)

    def add(self, vis: Visibility, index: int,
            on_body: Callable[[Visibility, np.ndarray], np.ndarray] | None = None) -> int:
        """Record the slits of ``vis``, observation ``index`` of the explored map;
        ``on_body(vis, points (k, 2)) -> (k,) bool`` (optional) tells the chord midpoints on
        a teammate's chassis, which are dropped. A slit whose midpoint lies within the slit
        length of one already recorded is the same notch seen again and is not added.
        Returns how many were added."""
        new, kinks = find_slits(vis, self.min_length_m, self.min_turn_rad)
        keep = np.ones(new.shape[0], dtype=bool)
        if on_body is not None and new.shape[0]:
            keep &= ~np.asarray(on_body(vis, new.mean(axis=1)), dtype=bool)
        if self.arena is not None and new.shape[0]:
            x0, y0, x1, y1 = self.arena
            pts = new.reshape(-1, 2)
            wall = np.min(np.stack((pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1])), axis=0)
            keep &= ~(wall <= self.margin_m).reshape(-1, 2).all(axis=1)
        if len(self) and new.shape[0]:
            mids, old = new.mean(axis=1), self.mids
            d = np.hypot(mids[:, None, 0] - old[None, :, 0], mids[:, None, 1] - old[None, :, 1])
            keep &= d.min(axis=1) >= self.min_length_m
        new, kinks = new[keep], kinks[keep]
        if new.shape[0] == 0:
            return 0
        origin = np.asarray(vis.origin, dtype=float)[:2]
        self.chords = np.concatenate((self.chords, new))
        self.kinks = np.concatenate((self.kinks, kinks))
        self.scans = np.concatenate((self.scans, np.full(new.shape[0], int(index))))
        self.vantages = np.concatenate((self.vantages, np.repeat(origin[None, :], new.shape[0], axis=0)))
        self.arcs = np.concatenate((self.arcs, np.hypot(*(new.mean(axis=1) - origin).T) * vis.bin_width_rad))
        self.looked = np.concatenate((self.looked, np.zeros(new.shape[0], dtype=bool)))
        self.version += 1
        return int(new.shape[0])

    def unfilled(self, emap: ExploredMap) -> np.ndarray:
        """Indices of the slits not yet looked into whose gap no scan of ``emap`` has
        filled (the module docstring), in the order they were found."""
        key = (emap.version, self.version)
        if self._unfilled is not None and self._unfilled[0] == key:
            return self._unfilled[1]
        idx = np.array([i for i in np.flatnonzero(~self.looked) if not self._filled(emap, int(i))], dtype=int)
        self._unfilled = (key, idx)
        return idx

    def to_look(self, emap: ExploredMap, positions: np.ndarray) -> np.ndarray:
        """Indices of the :meth:`unfilled` slits that a robot at one of ``positions (k, 2)``
        can look into: some point of :meth:`goals` keeps ``lam`` to the seen boundary and
        ``separation_m`` to the other robots, and can be reached from that robot's position
        through known free space (:func:`planning.free_space.free_path`). Judged on the map
        and the robots' positions alone, so the planner that looks and one that only
        watches agree (the environment's, :mod:`fleet.gym.commanded`)."""
        positions = np.asarray(positions, dtype=float).reshape(-1, 2)
        key = (emap.version, self.version, positions.tobytes())
        if self._to_look is not None and self._to_look[0] == key:
            return self._to_look[1]
        keep = []
        for i in self.unfilled(emap):
            goals = [g for g in self.goals(int(i)) if point_is_safe(emap, g, self.lam)]
            if any(self._reachable(emap, positions, k, g) for g in goals for k in range(positions.shape[0])):
                keep.append(int(i))
        out = np.array(keep, dtype=int)
        self._to_look = (key, out)
        return out

    def _reachable(self, emap: ExploredMap, positions: np.ndarray, k: int, goal: np.ndarray) -> bool:
        """Whether the robot at ``positions[k]`` can go to ``goal`` keeping ``separation_m``
        to the others."""
        others = np.delete(positions, k, axis=0)
        if others.size and float(np.min(np.hypot(*(others - goal).T))) < self.separation_m:
            return False
        return free_path(emap, positions[k], goal, self.lam) is not None

    def _filled(self, emap: ExploredMap, i: int) -> bool:
        """Whether other scans of ``emap`` have seen into slit ``i`` (the module docstring):
        a boundary point in the middle of its chord (projection in the middle half, within a
        quarter of the chord's length of it: a point near either end may be the surface
        either side of the gap, seen from elsewhere), and past each concave end a point of
        another scan than the one that found it, within :data:`KINK_FILL` of the chord's
        length of that end."""
        a, b = self.chords[i]
        v = b - a
        length = float(np.hypot(*v))
        pts = emap.boundary_near(0.5 * (a + b), 0.5 * length)
        if pts.shape[0] == 0:
            return False
        t = (pts - a) @ v / length**2
        off = np.abs((pts - a) @ np.array([-v[1], v[0]])) / length
        if not np.any((t >= 0.5 - FILL_SPAN) & (t <= 0.5 + FILL_SPAN) & (off <= FILL_SPAN * length)):
            return False
        for end, other, kink in ((a, b, self.kinks[i, 0]), (b, a, self.kinks[i, 1])):
            if kink:
                past = emap.boundary_near(end, KINK_FILL * length, exclude=int(self.scans[i]))
                if not np.any((past - end) @ (end - other) > 0):
                    return False
        return True

    def look(self, i: int) -> None:
        """Slit ``i`` has been looked into; so have those whose midpoints lie within its
        chord's length of its own (one look shows a notch's whole mouth)."""
        mids = self.mids
        near = np.hypot(*(mids - mids[i]).T) <= max(self.lengths[i], self.min_length_m)
        self.looked |= near
        self.looked[i] = True
        self.version += 1

    def _clear(self, i: int) -> float:
        """How far from slit ``i``'s midpoint it is looked into from, metres: ``lam`` plus
        ``margin_m`` plus one bin of arc of the scan that found it (where the chord's
        midpoint may lie off the true surface)."""
        return self.lam + self.margin_m + float(self.arcs[i])

    def _normal(self, i: int) -> np.ndarray:
        """``(2,)`` unit normal of slit ``i``'s chord on the side of the vantage point that
        found it."""
        a, b = self.chords[i]
        u = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
        n = np.array([-u[1], u[0]])
        return n if float((self.vantages[i] - 0.5 * (a + b)) @ n) >= 0 else -n

    def goals(self, i: int) -> list[np.ndarray]:
        """Points to look into slit ``i`` from, best first: on the normal of its chord on
        the side of the vantage point that found it, ``1, 1.5, 2`` times
        :meth:`_clear` from the chord's midpoint, then the same distances turned 30 and
        then 60 degrees to either side (a notch opens at an angle of its own)."""
        mid = self.mids[i]
        n = self._normal(i)
        clear_m = self._clear(i)
        out = []
        for turn in (0.0, 30.0, -30.0, 60.0, -60.0):
            c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
            d = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1]])
            out += [mid + k * clear_m * d for k in (1.0, 1.5, 2.0)]
        return out

    def observe(self, vis: Visibility, index: int,
                on_body: Callable[[Visibility, np.ndarray], np.ndarray] | None = None) -> None:
        """Take in observation ``index`` of the map: record its slits (:meth:`add`), and
        count as looked into every slit it was taken in front of, where :meth:`goals` lie
        (within twice :meth:`_clear` of the chord's midpoint and 60 degrees of its normal,
        give or take ``margin_m``). A planner that chose that look and one that only
        watches the robots (the environment's, :mod:`fleet.gym.commanded`) then agree on
        which slits are still work."""
        self.add(vis, index, on_body)
        origin = np.asarray(vis.origin, dtype=float)[:2]
        for i in np.flatnonzero(~self.looked):
            off = origin - self.mids[i]
            dist = float(np.hypot(*off))
            if dist <= 2.0 * self._clear(i) + self.margin_m \
                    and float(off @ self._normal(i)) >= 0.5 * dist - self.margin_m:
                self.look(int(i))


def slit_book(config: HorizonConfig) -> SlitBook | None:
    """The book of slits a horizon planner with ``config`` keeps (None when it does not
    look into slits)."""
    if not config.look_into_slits or config.stop is not StopRule.EXPLORED:
        return None
    return SlitBook(config.resolution_m, config.slit_turn_rad, lam=config.lam, margin_m=config.shadow_tol_m,
                    separation_m=config.separation, arena=config.bounds)
