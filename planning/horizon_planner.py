"""Algorithm 1 (one observer) and Algorithm 2 (N observers): chasing the horizons.

Per robot, a decision is made from its latest visibility ``rho_{x_k}``:

1. In the middle of a step (after a HALF_STEP): the OVERSHOOT ``x_{k+1}`` (step 25).
2. Back at the vantage point of a horizon it backtracked to: the step for that horizon.
3. Otherwise the open horizons its current view shows (not seen by any vantage point of any
   observer -- Algorithm 2 step 6 -- and not claimed by another robot): pick one by the
   edge policy (step 9); the rest stay in ``L`` (step 10). The step (steps 16-21) is a
   HALF_STEP to ``x_{k+1/2}``, or -- in the paper's modified variant, when ``x_{k+1/2}`` would
   not halve the range to the horizon, or ``r1 <= half_step_min_m`` -- a single APPROACH of
   length ``r1 + r2``. When that straight move is shorter than ``lambda`` and ends short
   of the occluding point (another obstacle or the buffer cuts it), the robot goes instead,
   along a collision-free path, to a point past the horizon (:meth:`HorizonPlanner._routed_pass`).
   The horizon is closed once its step is sent, and listed again (once more at most, within
   ``max_approaches``) if the observation where the step ends still leaves a hidden side of
   it unseen (:meth:`planning.edge_book.EdgeBook.reopen_if_unseen`); such a horizon is then
   gone past by the path, from wherever the robot is.
4. No horizon in view: with several observers, a robot that has not yet approached any
   horizon moves orthogonally to its nearest neighbour (Algorithm 2 step 10, at most
   ``max_orthogonal_moves`` times in a row); otherwise it backtracks (step 14) along a
   collision-free path through known free space to the recorded vantage point of the
   nearest open, unclaimed horizon of the fleet. Its visibility function is on record, so
   the step for that horizon is planned from there at once and the robot goes by way of the
   vantage point to the step's end without observing on the way (``observe_on_backtrack``
   observes there first, a vantage point more).
5. Nothing left in ``L``: with the stop rule ``EXPLORED`` (the default) a frontier step
   (:mod:`planning.cover`) goes to see what the map still leaves unseen and reachable;
   otherwise, or when there is nothing reachable, DONE. Algorithm 1 as printed
   (``StopRule.HORIZONS``) ends when ``L`` is empty and no step is half done; either ends
   at the step cap (see :mod:`planning.fleet_base` for the end reasons).

Every move is trimmed on the explored map (:mod:`planning.free_space`): it never crosses a
seen boundary and its end keeps ``lambda``; robots' targets keep ``separation_m``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from planning.config import HorizonConfig
from planning.edge_book import EdgeBook, OpenEdge
from planning.horizon_sides import bin_width
from planning.fleet_base import FleetPlanner
from planning.free_space import free_path, longest_safe_move, point_is_safe
from planning.horizon_step import StepGeometry, min_delta, overshoot_length, plan_half_step
from planning.types import Decision, DecisionKind, EdgePolicy, StopRule

if TYPE_CHECKING:
    from perception import Visibility

log = logging.getLogger(__name__)


class Phase(str, Enum):
    READY = "ready"
    HALF = "half"  # sent to x_{k+1/2}; the overshoot is next
    BACKTRACK = "backtrack"  # on the way back to the vantage point of ``edge``


@dataclass
class _Work:
    phase: Phase = Phase.READY
    edge: OpenEdge | None = None
    geom: StepGeometry | None = None
    shown: tuple[OpenEdge, ...] = ()
    orthogonal_run: int = 0
    approached: int = 0


class HorizonPlanner(FleetPlanner):
    """Horizon chasing for ``n_robots`` observers (Algorithms 1 and 2).

    Parameters
    ----------
    n_robots : int
    config : HorizonConfig
    rng : numpy.random.Generator
        Used by the RANDOM edge policy only.
    """

    def __init__(self, n_robots: int, config: HorizonConfig, rng: np.random.Generator) -> None:
        if not isinstance(config, HorizonConfig):
            raise ValueError(f"config must be a HorizonConfig, got {type(config).__name__}")
        super().__init__(
            n_robots,
            bounds=config.bounds,
            resolution_m=config.resolution_m,
            mode=config.mode,
            order=config.order,
            step_cap=config.step_cap,
            visibility_config=config.visibility,
            teammate_radius_m=config.lam if config.teammates_visible else None,
            lam=config.lam,
            separation_m=config.separation,
            work=config.work,
            goes_on=config.stop is StopRule.EXPLORED,
        )
        self.config = config
        self.rng = rng
        self.book = EdgeBook(self._map, config.probe, config.merge, config.shadow_tol_m,
                             shadow_tol_sigmas=config.shadow_tol_sigmas,
                             max_approaches=config.max_approaches,
                             skip_grazing=config.skip_grazing_edges,
                             on_body=self.bodies.on_body)
        self._work = [_Work() for _ in range(n_robots)]
        self._passed: list[list[OpenEdge]] = [[] for _ in range(n_robots)]
        self._min_step = max(config.resolution_m, 0.25 * config.lam)
        self._surface_changes = 0
        self._delta_step = math.radians(3.0)

    # ---------------------------------------------------------------- state updates
    def _after_observe(self, robot: int, vis: Visibility) -> None:
        index = self.bodies.index_of(vis)
        self.book.prune(vis, None if index is None else self._map.boundary_of(index))
        self.book.remark()
        self._work[robot].shown = tuple(self.book.ingest(robot, vis))
        for edge in self._passed[robot]:
            if self.book.reopen_if_unseen(edge):
                log.debug("robot %d: horizon %d still hides unseen surface; listed again", robot, edge.id)
        self._passed[robot] = []

    def _passed_by(self, r: int, edge: OpenEdge) -> None:
        """``r`` was sent past ``edge``: close it, and look at it again once ``r`` has
        observed from where the step ends (:meth:`EdgeBook.reopen_if_unseen`)."""
        self.book.close(edge)
        if not edge.retry:
            self._passed[r].append(edge)

    def _on_removed(self, robot: int) -> None:
        self.book.release(robot)
        self._passed[robot] = []
        self._work[robot] = _Work()

    def _finished(self) -> bool:
        busy = any(self._work[r].phase is not Phase.READY for r in self.live)
        return not self.book.open and not busy

    @property
    def left_open(self) -> int:
        return len(self.book.open)

    @property
    def open_edges(self) -> list[OpenEdge]:
        """The list ``L``: horizons not yet seen nor gone past."""
        return list(self.book.open.values())

    # ---------------------------------------------------------------- decisions
    def _decide(self, r: int) -> Decision:
        w = self._work[r]
        if w.phase is Phase.HALF:
            d = self._overshoot(r)
            if d is not None:
                return d
        if w.phase is Phase.BACKTRACK:
            w.phase = Phase.READY
            edge = w.edge
            w.edge = None
            if edge is not None and edge.id in self.book.open:
                d = self._step_for(r, edge, via="backtracked to its vantage point")
                if d is not None:
                    return d
            elif edge is not None:
                log.debug("robot %d: horizon %d was seen while backtracking", r, edge.id)
        # a horizon cast by a teammate's body comes after the orthogonal move and after
        # every other open horizon of the fleet (the backtracking pool lists it last): it
        # will likely open by itself once that teammate moves on
        candidates = [e for e in w.shown if e.id in self.book.open and e.claimed_by in (None, r)
                      and not e.by_teammate]
        while candidates:
            edge = self._choose(r, candidates)
            candidates.remove(edge)
            d = self._step_for(r, edge, via="visible")
            if d is not None:
                return d
        if len(self.live) > 1 and w.approached == 0 and w.orthogonal_run < self.config.max_orthogonal_moves:
            d = self._orthogonal(r)
            if d is not None:
                return d
        d = self._backtrack(r)
        if d is not None:
            return d
        why = (f"no reachable unclaimed horizon ({len(self.book.open)} open, claimed or unreachable)"
               if self.book.open else "no unexplored horizon left")
        if self.goes_on:
            d = self._survey(r)
            if d is not None:
                return d
            d = self._cover(r, why)
            if d is not None:
                return d
        return self._hold(r, why)

    # unseen surface behind horizons already gone past ------------------------------
    def _unseen_behind(self) -> list[OpenEdge]:
        """:meth:`planning.edge_book.EdgeBook.hidden_left`, less the horizons on a lost
        teammate's chassis (its own surface is no part of the environment)."""
        left = self.book.hidden_left()
        if not left:
            return left
        body = self.bodies.on_lost_body(np.array([e.near for e in left]))
        return [e for e, b in zip(left, body) if not b]

    def _survey(self, r: int) -> Decision | None:
        """Once more past a closed horizon whose hidden side the map still has not seen
        (:meth:`_unseen_behind`), by a path to the points of :meth:`_routed_pass`; each such
        horizon is surveyed once (a second look from the same points would show the
        same), nearest first."""
        pos = self._robots[r].position
        pool = [e for e in self._unseen_behind() if not e.surveyed and e.claimed_by in (None, r)]
        pool.sort(key=lambda e: float(np.hypot(*(e.near - pos))))
        for edge in pool:
            edge.surveyed = True
            edge.retry = True  # the pass is the last look: not listed again after it
            self._surface_changes += 1
            d = self._routed_pass(r, edge, abs(float(edge.horizon.curvature)), via="gone past",
                                  why="its hidden side is still unseen")
            if d is not None:
                return d
        return None

    def _surface_to_see(self) -> bool:
        return self.goes_on and any(not e.surveyed for e in self._unseen_behind())

    def _hidden_left(self) -> np.ndarray:
        """``(k, 2)`` occluding points of the surveyed horizons still hiding surface, one
        per centimetre cell (detections of one corner from several places count once)."""
        pts = np.array([e.near for e in self._unseen_behind() if e.surveyed]).reshape(-1, 2)
        _, first = np.unique(np.round(pts / 0.01).astype(np.int64), axis=0, return_index=True)
        return pts[np.sort(first)]

    def _surface_version(self) -> int:
        return self._surface_changes

    # edge choice (step 9) ------------------------------------------------------
    def _choose(self, r: int, candidates: list[OpenEdge]) -> OpenEdge:
        pos = self._robots[r].position
        policy = self.config.policy
        dist = [float(np.hypot(*(e.near - pos))) for e in candidates]
        if policy is EdgePolicy.RANDOM:
            return candidates[int(self.rng.integers(len(candidates)))]
        if policy is EdgePolicy.MAX_CURVATURE:
            return max(candidates, key=lambda e: (abs(float(e.horizon.curvature)), -dist[candidates.index(e)]))
        if policy is EdgePolicy.RIGHTMOST:
            # the occluder's clockwise end (occluding piece counter-clockwise of the jump):
            # going past it keeps the obstacle on the left, i.e. circles it counter-clockwise
            right = [e for e in candidates if int(e.horizon.side) > 0]
            pool = right or candidates
            return min(pool, key=lambda e: float(np.hypot(*(e.near - pos))))
        return candidates[int(np.argmin(dist))]

    # one step past a horizon (steps 16-25) -------------------------------------
    def _trim(self, r: int, start: np.ndarray, unit: np.ndarray, length: float) -> float:
        cfg = self.config
        length = longest_safe_move(self._map, start, unit, length, cfg.lam)
        others = self._others_points(r)
        if others.size and length > 0:
            step = 0.5 * cfg.resolution_m
            while length >= self._min_step:
                p = start + length * unit
                if np.min(np.hypot(*(others - p).T)) >= cfg.separation:
                    break
                length -= step
        return length if length >= self._min_step else 0.0

    def _direction(self, r: int, edge: OpenEdge, origin: np.ndarray | None = None) -> tuple[StepGeometry, float]:
        """Steps 16-20: the smallest ``delta`` whose whole step keeps the buffer ``lambda``.

        The paper asks for ``delta`` "so that there is always a buffer of size lambda between
        the observer and any obstacle boundaries". Passing the occluding point at ``lambda``
        (``delta = asin((lambda + m) / rho(theta_e))``, with the margin ``m`` of one bin of arc
        at ``rho(theta_e)`` plus ``shadow_tol_m``, since the true tangent point lies up to a bin
        beyond the last sample of the occluder) is the least turn; when the observer is
        itself close to the occluder that ray still runs into the buffer, so ``delta`` grows in
        steps of ``delta_step_rad`` until the planned move ``r1 + r2`` fits in known free space
        with the buffer (or the longest fitting move is taken). Returns the geometry, planned
        from the robot's actual position, and the free length along it.
        """
        cfg = self.config
        pos = self._robots[r].position if origin is None else np.asarray(origin, dtype=float)
        rho_e = float(edge.horizon.near_range)
        # the tangent point lies up to one bin past the last sample of the occluder
        margin = rho_e * bin_width(edge.vis) + cfg.shadow_tol_m
        d0 = min_delta(rho_e, cfg.lam + margin)
        best: tuple[StepGeometry, float] | None = None
        deltas = list(np.arange(d0, 0.5 * math.pi + 1e-9, self._delta_step))
        for delta in deltas:
            g = plan_half_step(edge.vis, edge.horizon, lam=cfg.lam, kappa_min=cfg.kappa_min,
                               flat_shift_m=cfg.flat_shift, delta=float(delta))
            g = StepGeometry(pos.copy(), g.theta_e, g.direction, g.delta, g.rho_e, g.rho_dir,
                             g.kappa, g.r1)
            planned = g.r1 + overshoot_length(g.rho_dir, g.r1, g.kappa, cfg.kappa_min, cfg.flat_radius)
            free = longest_safe_move(self._map, pos, g.unit, planned, cfg.lam)
            if best is None or free > best[1] + 1e-9:
                best = (g, free)
            if planned > 0 and free >= 0.95 * planned:
                return g, free
        assert best is not None
        return best

    def _step_for(self, r: int, edge: OpenEdge, *, via: str, origin: np.ndarray | None = None,
                  lead: np.ndarray | None = None) -> Decision | None:
        """Steps 16-25 for ``edge``, planned from ``origin`` (default the robot's position;
        a vantage point to backtrack to, reached along the waypoints ``lead (k, 2)``, which
        then come first in the decision)."""
        cfg = self.config
        pos = self._robots[r].position if origin is None else np.asarray(origin, dtype=float)
        geom, _ = self._direction(r, edge, origin)
        unit = geom.unit
        kappa_txt = "kappa=0 (flat)" if geom.kappa == 0 else f"kappa={geom.kappa:.3g}/m"
        dtxt = f"delta={geom.delta:.3f}"
        # x_{k+1/2} only when approaching a cast horizon (HorizonConfig)
        half = (not cfg.half_step_only_when_approaching) or (
            edge.near_seen and not edge.far_seen and geom.r1 > cfg.half_step_min)
        w = self._work[r]
        if half:
            length = self._trim(r, pos, unit, geom.r1)
            if length > 0 or not cfg.half_step_only_when_approaching:
                # as written, Algorithm 1 always observes at x_{k+1/2}, even when r1 = 0
                # makes it x_k itself
                edge.claimed_by = r
                w.phase, w.edge, w.geom = Phase.HALF, edge, geom
                return self._straight_step(
                    r, edge, pos + length * unit, DecisionKind.HALF_STEP,
                    f"half step towards horizon {edge.id} ({via}) at theta_e={geom.theta_e:.3f} rad, "
                    f"Theta={geom.direction:.3f} ({dtxt}), r1={geom.r1:.3f} m -> {length:.3f} m, {kappa_txt}",
                    lead)
        r2 = overshoot_length(geom.rho_dir, geom.r1, geom.kappa, cfg.kappa_min, cfg.flat_radius)
        planned = geom.r1 + r2
        length = self._trim(r, pos, unit, planned)
        if length < cfg.lam and not self._gets_past(edge, pos + length * unit) and lead is None:
            d = self._routed_pass(r, edge, geom.kappa, via=via,
                                  why=f"the move along Theta={geom.direction:.3f} stops short of it after {length:.3f} m")
            if d is not None:
                return d
        if length <= 0 or (lead is not None and length < cfg.lam and not self._gets_past(edge, pos + length * unit)):
            if lead is not None:
                return None  # from its vantage point the step goes nowhere: not worth the way there
            self.book.close(edge)
            log.debug("robot %d: horizon %d has no safe move past it; closed", r, edge.id)
            return None
        self._passed_by(r, edge)
        w.phase, w.edge, w.geom = Phase.READY, None, None
        return self._straight_step(
            r, edge, pos + length * unit, DecisionKind.APPROACH,
            f"past horizon {edge.id} ({via}) in one move: theta_e={geom.theta_e:.3f} rad, "
            f"Theta={geom.direction:.3f} ({dtxt}), r1={geom.r1:.3f} m + r2={r2:.3f} m -> {length:.3f} m, {kappa_txt}",
            lead)

    def _straight_step(self, r: int, edge: OpenEdge, target: np.ndarray, kind: DecisionKind,
                       reason: str, lead: np.ndarray | None = None) -> Decision:
        """A straight move to ``target (2,)`` for ``edge`` (after the waypoints ``lead``, if
        any), counted as an approach."""
        w = self._work[r]
        w.orthogonal_run = 0
        w.approached += 1
        waypoints = target[None, :] if lead is None else np.vstack((lead, target[None, :]))
        return Decision(r, target, waypoints, kind, reason, edge.horizon, self._steps[r])

    @staticmethod
    def _grazing_frame(edge: OpenEdge) -> tuple[np.ndarray, np.ndarray]:
        """``(ray, free)``: unit vectors along the grazing ray from the horizon's vantage point
        through its occluding point, and across it towards the free side (away from the
        occluder)."""
        ray = edge.near - edge.vantage
        ray = ray / max(float(np.hypot(*ray)), 1e-12)
        side = int(edge.horizon.side)
        free = np.array([ray[1], -ray[0]]) if side > 0 else np.array([-ray[1], ray[0]])
        return ray, free

    def _gets_past(self, edge: OpenEdge, end: np.ndarray) -> bool:
        """Whether a move ending at ``end (2,)`` comes at least abreast of the occluding
        point (beyond the line through it across the grazing ray): only from there does the
        surface behind the horizon turn towards the observer."""
        ray, _ = self._grazing_frame(edge)
        return float((np.asarray(end, dtype=float) - edge.near) @ ray) >= 0.0

    def _routed_pass(self, r: int, edge: OpenEdge, kappa: float, *, via: str,
                     why: str) -> Decision | None:
        """The step past a horizon when the straight move along ``Theta`` cannot get past it.

        The straight move of steps 16-25 may be cut short (by another obstacle the ray of
        ``Theta`` runs into, or by the buffer) before it comes abreast of the occluding
        point. A cut move longer than ``lambda`` still shows a new view, from which the
        horizon is listed again if it still hides surface; a shorter one barely changes the
        view, and going that short way and closing the horizon would drop surface that a
        robot standing past the horizon would see. The same holds for a horizon listed again
        after its step (``retry``): repeating the step from its vantage point would repeat
        the move that did not show it. The point Algorithm 1 aims at, ``lambda`` (plus
        the margin of :meth:`_direction`) beside the occluding point on the free side and the
        overshoot ``r2`` beyond it along the grazing ray, lies in space the horizon's own scan
        saw (the free side of the grazing ray, before the far surface), so the robot is sent
        there along a collision-free path through known free space, as it backtracks
        (Algorithm 1 step 14). Candidates, nearest the occluder first: offsets ``1, 1.5, 2``
        times that clearance, overshoots ``r2`` and ``lambda``; then, where the arena wall or
        another obstacle leaves no room beyond the occluding point (a box near a wall), the
        same distances from it turned back from the free normal towards the vantage point by
        30 and 60 degrees (a surface that turns sharply behind a corner shows from there).
        The first that keeps ``lambda`` to every seen boundary, ``separation_m`` to the other
        robots' targets and can be reached is taken. None when none can (the horizon is then
        closed as before).
        """
        cfg = self.config
        pos = self._robots[r].position
        ray, free = self._grazing_frame(edge)
        clear = cfg.lam + float(edge.horizon.near_range) * bin_width(edge.vis) + cfg.shadow_tol_m
        r2 = overshoot_length(math.inf, 0.0, kappa, cfg.kappa_min, cfg.flat_radius)
        others = self._others_points(r)
        goals = [edge.near + k * clear * free + ahead * ray for k in (1.0, 1.5, 2.0) for ahead in (r2, cfg.lam)]
        # last resort, where the arena or another obstacle leaves no room beyond: beside the
        # occluding point, turned back towards the vantage point by 30 and 60 degrees
        goals += [edge.near + k * clear * (math.cos(a) * free - math.sin(a) * ray)
                  for k in (1.0, 1.5, 2.0) for a in (math.radians(30.0), math.radians(60.0))]
        for goal in goals:
            if not point_is_safe(self._map, goal, cfg.lam):
                continue
            if others.size and np.min(np.hypot(*(others - goal).T)) < cfg.separation:
                continue
            waypoints = free_path(self._map, pos, goal, cfg.lam)
            if waypoints is None:
                continue
            self._passed_by(r, edge)
            w = self._work[r]
            w.phase, w.edge, w.geom = Phase.READY, None, None
            w.orthogonal_run = 0
            w.approached += 1
            off = goal - edge.near
            reason = (
                f"past horizon {edge.id} ({via}) by a path: {why}; to {goal.round(3).tolist()}, "
                f"{float(off @ free):.3f} m beside its occluding point and {float(off @ ray):.3f} m beyond, "
                f"{len(waypoints)} waypoint(s)"
            )
            return Decision(r, goal.copy(), waypoints, DecisionKind.APPROACH, reason,
                            edge.horizon, self._steps[r])
        return None

    def _overshoot(self, r: int) -> Decision | None:
        cfg = self.config
        w = self._work[r]
        geom, edge = w.geom, w.edge
        w.phase, w.geom, w.edge = Phase.READY, None, None
        if geom is None or edge is None:
            return None
        pos = self._robots[r].position
        done_r1 = float(np.dot(pos - geom.origin, geom.unit))
        kappa_e = geom.kappa
        src = "as at x_k"
        vis = self._robots[r].vis
        if edge.vis is vis and vis is not None:  # detected again from x_{k+1/2}
            kappa_e = abs(float(edge.horizon.curvature))
            src = "re-measured at x_{k+1/2}"
        r2 = overshoot_length(geom.rho_dir, max(done_r1, 0.0), kappa_e, cfg.kappa_min, cfg.flat_radius)
        length = self._trim(r, pos, geom.unit, r2)
        if length <= 0:
            self.book.close(edge)
            log.debug("robot %d: no safe overshoot past horizon %d", r, edge.id)
            return None
        self._passed_by(r, edge)
        target = pos + length * geom.unit
        ktxt = "kappa_e=0 (flat)" if kappa_e < cfg.kappa_min else f"kappa_e={kappa_e:.3g}/m ({src})"
        reason = (
            f"overshoot past horizon {edge.id}: r2=min(rho(Theta)-r1, 2 tan(pi/3)/kappa_e)="
            f"{r2:.3f} m -> {length:.3f} m, {ktxt}"
        )
        return Decision(r, target, target[None, :], DecisionKind.OVERSHOOT, reason, edge.horizon,
                        self._steps[r])

    # Algorithm 2 step 10 -------------------------------------------------------
    def _orthogonal(self, r: int) -> Decision | None:
        cfg = self.config
        st = self._robots[r]
        ids = [i for i in self.live if i != r]
        if not ids or st.vis is None:
            return None
        others_arr = np.array([self._robots[i].position for i in ids])
        k = int(np.argmin(np.hypot(*(others_arr - st.position).T)))
        v = others_arr[k] - st.position
        n = float(np.hypot(*v))
        if n < 1e-9:
            return None
        perp = np.array([-v[1], v[0]]) / n
        options = []
        for u in (perp, -perp):
            ang = math.atan2(u[1], u[0])
            rho = float(np.asarray(st.vis.rho_at(np.array([ang])), dtype=float)[0])
            options.append((rho, u))
        options.sort(key=lambda t: -t[0])
        for rho, u in options:
            want = cfg.orthogonal_step_m if cfg.orthogonal_step_m is not None else 0.5 * rho
            length = self._trim(r, st.position, u, want)
            if length > 0:
                self._work[r].orthogonal_run += 1
                target = st.position + length * u
                reason = (
                    f"no new horizon in view: move {length:.3f} m orthogonal to the nearest "
                    f"observer, robot {ids[k]} at {others_arr[k].round(3).tolist()}"
                )
                return Decision(r, target, target[None, :], DecisionKind.ORTHOGONAL, reason, None,
                                self._steps[r])
        return None

    # Algorithm 1 steps 13-14 ---------------------------------------------------
    def _backtrack(self, r: int) -> Decision | None:
        pos = self._robots[r].position
        pool = [e for e in self.book.open.values() if e.claimed_by is None]
        if self.config.policy is EdgePolicy.RANDOM:
            pool = [pool[i] for i in self.rng.permutation(len(pool))]
            pool.sort(key=lambda e: e.by_teammate)
        else:
            pool.sort(key=lambda e: (e.by_teammate, float(np.hypot(*(e.vantage - pos)))))
        return self._backtrack_in_order(r, pool)

    def _backtrack_in_order(self, r: int, pool: list[OpenEdge]) -> Decision | None:
        cfg = self.config
        pos = self._robots[r].position
        for edge in pool:
            if edge.retry:
                d = self._routed_pass(r, edge, abs(float(edge.horizon.curvature)), via="listed again",
                                      why="the step from its vantage point did not show its hidden side")
                if d is not None:
                    return d
                self.book.close(edge)
                continue
            if float(np.hypot(*(edge.vantage - pos))) <= cfg.merge:
                d = self._step_for(r, edge, via="listed, seen from here")
                if d is not None:
                    return d
                continue
            end = min(cfg.lam, float(self._map.clearance(edge.vantage)[0]))
            waypoints = free_path(self._map, pos, edge.vantage, cfg.lam, end_clearance_m=end)
            if waypoints is None:
                continue
            others = self._others_points(r)
            if others.size and np.min(np.hypot(*(others - edge.vantage).T)) < cfg.separation:
                continue
            if not cfg.observe_on_backtrack:
                via = (f"backtracked by way of its vantage point {edge.vantage.round(3).tolist()}, "
                       f"{len(waypoints)} waypoint(s) there")
                d = self._step_for(r, edge, via=via, origin=edge.vantage, lead=waypoints)
                if d is not None:
                    return d
                continue
            edge.claimed_by = r
            w = self._work[r]
            w.phase, w.edge = Phase.BACKTRACK, edge
            reason = (
                f"no open horizon in view: backtrack to vantage {edge.vantage.round(3).tolist()} "
                f"of horizon {edge.id} (seen by robot {edge.robot}), {len(waypoints)} waypoint(s)"
            )
            return Decision(r, edge.vantage.copy(), waypoints, DecisionKind.BACKTRACK, reason,
                            edge.horizon, self._steps[r])
        return None
