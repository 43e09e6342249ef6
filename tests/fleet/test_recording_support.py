"""Small stand-ins and a scripted run for the recording tests (no tests in here).

Everything handed to the recorder is of the real types: World, Scan, Visibility,
Decision, ExploredMap; only the robot state is a small stand-in with x, y, yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from perception import Scan, visibility
from planning import Decision, DecisionKind, ExploredMap
from worlds.model import Obstacle, ObstacleKind, Pose2, World


def small_world() -> World:
    box = Obstacle("block", ObstacleKind.BOX, shapely.box(0.5, 0.5, 1.0, 1.2), line=3)
    ring = shapely.Point(-0.8, 0.6).buffer(0.3).difference(shapely.Point(-0.8, 0.6).buffer(0.1))
    hole = Obstacle("ring", ObstacleKind.POLYGON, ring, line=9)
    return World(
        name="small", domain=(-2.0, -2.0, 2.0, 2.0), obstacles=(box, hole),
        starts=(Pose2(-1.5, -1.5, 0.0), Pose2(1.5, -1.5, math.pi / 2)), target=(1.5, 1.5),
    )


@dataclass(frozen=True)
class FakeState:
    x: float
    y: float
    yaw: float


def fake_scan(origin: np.ndarray, yaw: float, t_s: float, rng: np.random.Generator,
              n: int = 360) -> Scan:
    angles = np.linspace(-math.pi, math.pi, n, endpoint=False)
    ranges = 1.0 + 0.3 * np.cos(3 * angles) + 0.01 * rng.standard_normal(n)
    ranges[100:130] = np.inf
    return Scan(angles, ranges, np.array([origin[0], origin[1], yaw]), t_s=t_s, max_range_m=2.0)


def scripted_run(recorder, *, n_steps: int = 4, ticks_per_step: int = 30, dt_s: float = 0.05,
                 seed: int = 0, fail_at_step: int | None = None) -> dict:
    """Drive ``recorder`` as a run loop would; return what was given to it.

    Two robots move on straight lines; each step both take a vantage scan, get a
    visibility, a decision, and the map is updated. Raises RuntimeError at
    ``fail_at_step`` (after that step's first tick).
    """
    rng = np.random.default_rng(seed)
    world = small_world()
    explored = ExploredMap(world.domain, 0.05)
    poses = {r: np.array([p.x, p.y, p.yaw]) for r, p in enumerate(world.starts)}
    t = 0.0
    logged_steps = {0: 0, 1: 0}
    for step in range(n_steps):
        for tick in range(ticks_per_step):
            t = round(t + dt_s, 9)
            for r, pose in poses.items():
                pose[0] += 0.01 * (1 if r == 0 else -1)
                pose[1] += 0.01
                pose[2] = (pose[2] + 0.01 + math.pi) % (2 * math.pi) - math.pi
                recorder.log_robot(r, t, FakeState(*pose), (0.3, 0.2))
                if tick % 3 == 0:
                    recorder.log_scan(r, t, fake_scan(pose[:2], pose[2], t, rng))
            if fail_at_step is not None and step == fail_at_step:
                raise RuntimeError(f"failure injected at step {step}")
        for r, pose in poses.items():
            scan = fake_scan(pose[:2], pose[2], t, rng)
            vis = visibility(scan)
            recorder.log_scan(r, t, scan, vis)
            explored.add(vis)
            recorder.log_visibility(r, step, t, vis)
            logged_steps[r] += 1
            target = pose[:2] + np.array([0.3, 0.3])
            decision = Decision(r, target, np.array([pose[:2] + 0.15, target]), DecisionKind.APPROACH,
                                    f"nearest open horizon of robot {r}",
                                    vis.horizons[step % len(vis.horizons)], step)
            recorder.log_decision(r, step, t, decision)
        recorder.log_map(None, t, explored)  # after the fleet's latest vantage step
        recorder.log_metrics(t, coverage=float(explored.free_mask.mean()),
                             planned_length={0: 0.1 * step, 1: 0.2 * step}, open_horizons=2 - step % 2)
        recorder.log_link(0, t, loss=0.01 * step, latency_s=0.02)
        recorder.log_event(t, f"round {step} done", step=2 * (step + 1))
    recorder.log_event(t, "robot 1 lost: no telemetry for 3.0 s", level="WARN")
    return {
        "final_poses": {r: (t, *p) for r, p in poses.items()},
        "steps": logged_steps,
        "map": explored,
        "t_end": t,
    }
