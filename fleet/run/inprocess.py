"""The in-process driver: the planner moves the sim bodies directly, with no link.

This path exists until the vehicles, station and links carry the commands; it is kept in
this one module so that it can be removed without touching the rest of the run.
"""

from __future__ import annotations

import logging
import math
from enum import Enum
from typing import Any

import numpy as np

import worlds
from fleet.config import Motion, RunConfig
from fleet.run.state import RunState

log = logging.getLogger(__name__)

POSE_LOG_PERIOD_S = 0.1  # robots' poses go to the recording at 10 Hz of sim time


class _Phase(Enum):
    SETTLING = "settling"  # at rest, waiting for a fresh scan to observe
    READY = "ready"  # observed; may be given a target
    MOVING = "moving"  # following waypoints


def _heading(a: np.ndarray, b: np.ndarray, default: float) -> float:
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    if math.hypot(d[0], d[1]) < 1e-9:
        return default
    return math.atan2(d[1], d[0])


class InProcessDriver:
    """Step the scene, scan, feed the planner and carry out its decisions.

    Parameters
    ----------
    config : RunConfig
    scene, tanks, lidars
        The sim scene and one tank and lidar per robot.
    planner
        Anything with the ``planning.Planner`` protocol.
    state : RunState
    recorder
        A ``Recorder`` or ``NullRecorder``.
    lidar_rng : numpy.random.Generator
    progress
        A :class:`fleet.progress.Progress` (or None).
    """

    def __init__(self, config: RunConfig, scene: Any, tanks: list[Any], lidars: list[Any],
                 planner: Any, state: RunState, recorder: Any, lidar_rng: np.random.Generator,
                 controllers: list[Any] | None = None, progress: Any = None,
                 footprint: Any = None) -> None:
        self.config = config
        self.scene = scene
        self.tanks = tanks
        self.lidars = lidars
        self.planner = planner
        self.state = state
        self.recorder = recorder
        self.rng = lidar_rng
        self.controllers = controllers or []
        self.progress = progress
        self.footprint = footprint
        n = len(tanks)
        self.phase = [_Phase.SETTLING] * n
        self.settle_after = [-math.inf] * n
        self.route: list[list[np.ndarray]] = [[] for _ in range(n)]
        self.next_pose_log = 0.0

    # -------------------------------------------------------------- helpers
    def _sync_pose(self, i: int) -> None:
        s = self.tanks[i].state()
        self.state.robots[i].move_to(float(s.x), float(s.y), float(s.yaw))

    def _log_poses(self, t: float) -> None:
        if t + 1e-12 < self.next_pose_log:
            return
        self.next_pose_log = t + POSE_LOG_PERIOD_S
        for i, tank in enumerate(self.tanks):
            self.recorder.log_robot(i, t, tank.state(), self.footprint)

    def _start_move(self, i: int, decision: Any) -> None:
        rec = self.state.robots[i]
        self.state.decisions += 1
        self.recorder.log_decision(i, rec.steps, self.scene.time_s, decision)
        if not decision.moves:
            self.phase[i] = _Phase.READY
            return
        rec.moves += 1
        if self.config.motion is Motion.TELEPORT:
            self._teleport_along(i, np.asarray(decision.waypoints, dtype=float))
            self.phase[i] = _Phase.SETTLING
            self.settle_after[i] = self.scene.time_s
        else:
            self.route[i] = [np.asarray(w, dtype=float) for w in decision.waypoints]
            self.controllers[i].set_target(self.route[i][0])
            self.phase[i] = _Phase.MOVING

    def _teleport_along(self, i: int, waypoints: np.ndarray) -> None:
        """Teleport to the last waypoint; the path length counts every waypoint leg."""
        rec = self.state.robots[i]
        yaw = float(rec.pose[2])
        prev = rec.pose[:2].copy()
        for w in waypoints:
            yaw = _heading(prev, w, yaw)
            rec.move_to(float(w[0]), float(w[1]), yaw)
            prev = w
        target = waypoints[-1]
        from sim import TeleportError  # local: the in-process path only

        try:
            self.tanks[i].teleport(worlds.Pose2(float(target[0]), float(target[1]), yaw))
        except TeleportError as exc:
            self.state.event(f"robot {i}: teleport refused: {exc}", "WARN", self.recorder)
            s = self.tanks[i].state()
            rec.pose = np.array([s.x, s.y, s.yaw], dtype=float)

    def _advance_physics(self, i: int, scan: Any) -> None:
        from sim import ControllerStatus

        status = self.controllers[i].update(scan)
        if status is ControllerStatus.ARRIVED:
            self.route[i].pop(0)
            if self.route[i]:
                self.controllers[i].set_target(self.route[i][0])
                return
            self.controllers[i].hold()
            self.phase[i] = _Phase.SETTLING
            self.settle_after[i] = self.scene.time_s
        elif status in (ControllerStatus.STUCK, ControllerStatus.BLOCKED):
            self.controllers[i].hold()
            self.state.event(f"robot {i}: {status.name.lower()} on the way; observing here",
                             "WARN", self.recorder)
            self.route[i] = []
            self.phase[i] = _Phase.SETTLING
            self.settle_after[i] = self.scene.time_s

    # -------------------------------------------------------------- the loop
    def run(self) -> str:
        """Drive until the planner is done or a cap is hit; return how the run ended."""
        cfg = self.config
        scene = self.scene
        n = len(self.tanks)
        physics = cfg.motion is Motion.PHYSICS
        while True:
            if self.planner.done and all(p is not _Phase.MOVING for p in self.phase):
                return "completed"
            if scene.time_s >= cfg.max_sim_time_s:
                return "time_cap"
            scene.step(1)
            t = scene.time_s
            self.state.sim_time_s = t
            self.state.ticks += 1
            due = [i for i in range(n) if self.lidars[i].due(t)]
            scans: dict[int, Any] = {}
            if due:
                for i, scan in zip(due, scene.scan([self.lidars[i] for i in due], self.rng)):
                    scans[i] = scan
            if physics:
                for i in range(n):
                    if self.phase[i] is _Phase.MOVING:
                        self._advance_physics(i, scans.get(i))
                        self._sync_pose(i)
            self._log_poses(t)
            observed = False
            for i, scan in scans.items():
                if self.phase[i] is not _Phase.SETTLING or scan.t_s < self.settle_after[i]:
                    continue
                vis = self.planner.observe(i, scan)
                rec = self.state.robots[i]
                rec.vantages.append(tuple(float(v) for v in scan.pose))
                rec.steps = int(self.planner.steps.get(i, len(rec.vantages)))
                self.recorder.log_scan(i, t, scan, vis)
                self.recorder.log_visibility(i, rec.steps, t, vis)
                self.phase[i] = _Phase.READY
                observed = True
            if not observed:
                continue
            self.recorder.log_map(self.state.total_steps, t, self.planner.explored_map)
            if self.progress is not None:
                self.progress.update(t, self.state.max_robot_steps, cfg.max_steps)
            if self.planner.done:
                continue
            if self.state.max_robot_steps >= cfg.max_steps:
                if all(p is not _Phase.MOVING for p in self.phase):
                    return "step_cap"
                continue
            ready = [i for i in range(n) if self.phase[i] is _Phase.READY]
            decisions = self.planner.next_targets(ready)
            for i, decision in sorted(decisions.items()):
                if self.phase[i] is not _Phase.READY:
                    raise RuntimeError(f"planner gave robot {i} a target while it was moving")
                self._start_move(i, decision)
            if not self.planner.done and all(p is _Phase.READY for p in self.phase):
                raise RuntimeError("planner left the whole fleet idle but is not done")
