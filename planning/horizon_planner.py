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
   along a collision-free path, to a point past the horizon
   (:meth:`planning.horizon_moves.HorizonMoves._routed_pass`).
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
5. Nothing left in ``L``: with the stop rule ``EXPLORED`` (the default) the robot goes once
   more past each closed horizon whose hidden side the map has not seen, then looks into
   each slit of the seen surface that no scan has filled (:mod:`planning.slits`: a notch
   behind a jump too small for eq. 4), then takes frontier steps (:mod:`planning.cover`)
   to see what the map still leaves unseen and reachable; otherwise, or when there is
   nothing reachable, DONE. Algorithm 1 as printed
   (``StopRule.HORIZONS``) ends when ``L`` is empty and no step is half done; either ends
   at the step cap (see :mod:`planning.fleet_base` for the end reasons).

Every move is trimmed on the explored map (:mod:`planning.free_space`): it never crosses a
seen boundary and its end keeps ``lambda``; robots' targets keep ``separation_m``.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from planning.config import HorizonConfig
from planning.edge_book import EdgeBook, OpenEdge
from planning.horizon_moves import HorizonMoves, Phase, _Work
from planning.fleet_base import FleetPlanner
from planning.free_space import free_path
from planning.slits import slit_book
from planning.types import Decision, DecisionKind, EdgePolicy, StopRule

if TYPE_CHECKING:
    from perception import Visibility

log = logging.getLogger(__name__)


class HorizonPlanner(HorizonMoves, FleetPlanner):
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
        self.slits = slit_book(config)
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
        if self.slits is not None:
            self.slits.observe(vis, len(self._map.visibilities) - 1, self.bodies.on_body)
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
            d = self._look_into_slit(r)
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

    def _look_into_slit(self, r: int) -> Decision | None:
        """To the nearest slit of the seen surface that no scan has filled and a robot can
        look into (:meth:`planning.slits.SlitBook.to_look`), by a path to the first of its
        :meth:`~planning.slits.SlitBook.goals` that robot ``r`` can reach; a slit counts
        as looked into once a robot has observed from in front of it."""
        if self.slits is None:
            return None
        pos = self._robots[r].position
        idx = self._slits_to_look()
        mids = self.slits.mids
        for i in idx[np.argsort(np.hypot(*(mids[idx] - pos).T), kind="stable")]:
            found = self._reach_first(r, self.slits.goals(int(i)))
            if found is None:
                continue
            goal, waypoints = found
            self.slits.look(int(i))
            self._work[r].orthogonal_run = 0
            chord = self.slits.chords[i]
            length = float(np.hypot(*(chord[1] - chord[0])))
            reason = (f"no horizon left; look into a slit of the seen surface at {mids[i].round(3).tolist()} "
                      f"({100 * length:.1f} cm between neighbouring bins of the scan from "
                      f"{self.slits.vantages[i].round(2).tolist()}, no surface seen inside it) "
                      f"from {goal.round(3).tolist()}, {len(waypoints)} waypoint(s)")
            return Decision(r, goal.copy(), waypoints, DecisionKind.SURVEY, reason, None, self._steps[r])
        return None

    def _slits_to_look(self) -> np.ndarray:
        assert self.slits is not None
        return self.slits.to_look(self._map, self._positions())

    def _surface_to_see(self) -> bool:
        if not self.goes_on:
            return False
        if any(not e.surveyed for e in self._unseen_behind()):
            return True
        return self.slits is not None and self._slits_to_look().size > 0

    def _hidden_left(self) -> np.ndarray:
        """``(k, 2)`` occluding points of the surveyed horizons still hiding surface, one
        per centimetre cell (detections of one corner from several places count once)."""
        pts = np.array([e.near for e in self._unseen_behind() if e.surveyed]).reshape(-1, 2)
        _, first = np.unique(np.round(pts / 0.01).astype(np.int64), axis=0, return_index=True)
        return pts[np.sort(first)]

    def _surface_version(self) -> tuple[int, int]:
        return self._surface_changes, 0 if self.slits is None else self.slits.version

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
