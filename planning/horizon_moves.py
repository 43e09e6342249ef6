"""The moves of horizon chasing: the step past one horizon (Algorithm 1 steps 16-25), the
path past it when the straight step cannot get there, and the overshoot after a half step.

:class:`HorizonMoves` is a mixin of :class:`planning.HorizonPlanner`, kept apart from its
bookkeeping and its choice of what to do next; the class using it provides ``config``
(:class:`planning.HorizonConfig`), the explored map ``_map``, the robots' states
``_robots``, their work ``_work`` (:class:`_Work`), the book of horizons ``book``,
``_others_points``, ``_passed_by``, ``_min_step`` and ``_delta_step``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from planning.edge_book import OpenEdge
from planning.free_space import free_path, longest_safe_move, point_is_safe
from planning.horizon_sides import bin_width
from planning.horizon_step import StepGeometry, min_delta, overshoot_length, plan_half_step
from planning.types import Decision, DecisionKind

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


class HorizonMoves:
    """Steps past horizons (the module docstring)."""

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
        aim = f"theta_e={geom.theta_e:.3f} rad, Theta={geom.direction:.3f} (delta={geom.delta:.3f})"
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
                    f"half step towards horizon {edge.id} ({via}) at {aim}, "
                    f"r1={geom.r1:.3f} m -> {length:.3f} m, {kappa_txt}",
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
            f"past horizon {edge.id} ({via}) in one move: {aim}, "
            f"r1={geom.r1:.3f} m + r2={r2:.3f} m -> {length:.3f} m, {kappa_txt}",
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
        ray, free = self._grazing_frame(edge)
        clear = cfg.lam + float(edge.horizon.near_range) * bin_width(edge.vis) + cfg.shadow_tol_m
        r2 = overshoot_length(math.inf, 0.0, kappa, cfg.kappa_min, cfg.flat_radius)
        goals = [edge.near + k * clear * free + ahead * ray for k in (1.0, 1.5, 2.0) for ahead in (r2, cfg.lam)]
        # last resort, where the arena or another obstacle leaves no room beyond: beside the
        # occluding point, turned back towards the vantage point by 30 and 60 degrees
        goals += [edge.near + k * clear * (math.cos(a) * free - math.sin(a) * ray)
                  for k in (1.0, 1.5, 2.0) for a in (math.radians(30.0), math.radians(60.0))]
        found = self._reach_first(r, goals)
        if found is None:
            return None
        goal, waypoints = found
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

    def _reach_first(self, r: int, goals: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray] | None:
        """``(goal, waypoints)`` for the first of ``goals`` that keeps ``lambda`` to every
        seen boundary and ``separation_m`` to the other robots' targets and that robot
        ``r`` can reach along a collision-free path; None when none can be."""
        cfg = self.config
        pos = self._robots[r].position
        others = self._others_points(r)
        for goal in goals:
            if not point_is_safe(self._map, goal, cfg.lam):
                continue
            if others.size and np.min(np.hypot(*(others - goal).T)) < cfg.separation:
                continue
            waypoints = free_path(self._map, pos, goal, cfg.lam)
            if waypoints is not None:
                return goal, waypoints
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
