"""The run's ``summary.json``: what happened, measured against ground truth."""

from __future__ import annotations

import logging
import math
from importlib import metadata
from typing import Any

import numpy as np

import worlds
from fleet import metrics
from fleet.config import RunConfig
from fleet.run.state import RunState
from fleet.station import planner_end

log = logging.getLogger(__name__)

SUMMARY_SCHEMA = 1


def fleet_version() -> str:
    try:
        return metadata.version("horizon-fleet")
    except metadata.PackageNotFoundError:  # pragma: no cover - source checkout only
        return "0+unknown"


def _map_metrics(world: worlds.World, planner: Any) -> dict[str, Any]:
    emap = getattr(planner, "explored_map", None) if planner is not None else None
    if emap is None:
        return {"mean_m": None, "p95_m": None, "max_m": None, "n_points": 0, "free_iou": None}
    err = metrics.map_error(world, emap.boundary_points(), np.asarray(emap.free_mask),
                            emap.cell_centres())
    out = err.as_dict()
    out["explored_fraction"] = float(emap.explored_fraction())
    return out


def _reachable_share(config: RunConfig, world: worlds.World, state: RunState,
                     samples: np.ndarray, seen: np.ndarray) -> float:
    """Share of the boundary the run's body could see at all from where it can go from its
    robots' starts (:mod:`fleet.reachable`), at least the coverage ``seen`` gives."""
    from fleet.reachable import reachable_mask
    from fleet.run.bodies import body_plan

    if samples.shape[0] == 0:
        return 1.0
    starts = np.array([r.vantages[0][:2] for r in state.robots if r.vantages], dtype=float).reshape(-1, 2)
    lam = body_plan(config, world).buffer_m
    return float(reachable_mask(world, lam, starts, samples, seen, state.max_range_m).mean())


def build_summary(config: RunConfig, world: worlds.World | None, state: RunState, *,
                  run_id: str, run_dir: str, wall_time_s: float, started_utc: str,
                  files: dict[str, str], world_name: str | None = None) -> dict[str, Any]:
    """The summary as a JSON-ready dict; metrics that fail are reported, not raised.

    Without a ``world`` (a station run against unknown real vehicles) the ground-truth
    metrics are null.
    """
    summary: dict[str, Any] = {
        "schema": SUMMARY_SCHEMA,
        "version": fleet_version(),
        "run_id": run_id,
        "run_dir": run_dir,
        "started_utc": started_utc,
        "ended": state.ended,
        "world": world.name if world is not None else (world_name or "unknown"),
        "world_ref": config.world,
        "seed": config.seed,
        "robots": len(state.robots),
        "mode": config.mode.value,
        "motion": config.motion.value,
        "planner": config.planner.value,
        "policy": config.policy.value,
        "lidar": config.lidar.value,
        "steps": {"per_robot": [r.steps for r in state.robots], "total": state.total_steps,
                  "counting": "vantage points, the start included"},
        "moves": [r.moves for r in state.robots],
        "path_length_m": {
            "per_robot": [round(r.path_length_m, 9) for r in state.robots],
            "total": round(sum(r.path_length_m for r in state.robots), 9),
        },
        "vantage_points": [[list(v) for v in r.vantages] for r in state.robots],
        "final_poses": [
            {"robot": r.index, "x": float(r.pose[0]), "y": float(r.pose[1]),
             "yaw": float(r.pose[2])} for r in state.robots
        ],
        "decisions": state.decisions,
        "sim_time_s": round(state.sim_time_s, 9),
        "ticks": state.ticks,
        "wall_time_s": round(wall_time_s, 3),
        "link": state.link,
        "events": state.events,
        "files": files,
    }
    finder = state.planner
    if finder is not None:
        summary["planner_end"] = planner_end(finder)
    if world is not None and world.target is not None and hasattr(finder, "target_visible"):
        summary["target"] = {"xy": [float(v) for v in world.target],
                             "seen": bool(finder.target_visible()),
                             "seen_by": getattr(finder, "found_by", None)}
    if world is None:
        summary["coverage"] = {"boundary": None, "error": "no ground truth (no world given)"}
        summary["map_error"] = {"mean_m": None, "p95_m": None, "max_m": None, "n_points": 0,
                                "free_iou": None}
        return summary
    try:
        vantages = state.vantage_xy()
        samples = metrics.boundary_samples(world)
        seen = metrics.seen_mask(world, samples, vantages, state.max_range_m)
        summary["coverage"] = {
            "boundary": float(seen.mean()) if samples.shape[0] else 1.0,
            "reachable": _reachable_share(config, world, state, samples, seen),
            "samples": int(samples.shape[0]),
            "spacing_m": metrics.DEFAULT_SPACING_M,
            "sensor_range_m": None if math.isinf(state.max_range_m) else state.max_range_m,
        }
    except Exception as exc:  # a metric must never hide how the run ended
        log.exception("boundary coverage failed")
        summary["coverage"] = {"boundary": None, "error": str(exc)}
    try:
        summary["map_error"] = _map_metrics(world, state.planner)
    except Exception as exc:
        log.exception("map error failed")
        summary["map_error"] = {"error": str(exc)}
    return summary
