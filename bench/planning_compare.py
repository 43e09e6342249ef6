"""Algorithm 1 against the random walk and frontier exploration on Fig. 5 worlds.

Runs every planner on the same seeded Fig. 5 worlds (teleport motion, ideal ray-cast scans),
side by side in one process, and prints per-planner medians of the vantage-point count,
path length, boundary coverage (share of boundary samples with ``Xi >= -tol``, ``tol`` one
bin of arc at the arena diagonal) and planning time per decision, then their ratios to
Algorithm 1. The last line is one JSON object.

    python bench/planning_compare.py [--seeds 10] [--walk-seeds 3]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import worlds  # noqa: E402
from perception import Scan, VisibilityConfig  # noqa: E402
from planning import (  # noqa: E402
    BaselineConfig,
    FrontierPlanner,
    HorizonConfig,
    HorizonPlanner,
    RandomWalkPlanner,
    drive,
)
from planning.grid_path import polyline_length  # noqa: E402

VIS = VisibilityConfig(n_bins=360)
LAM = 0.15


def boundary_samples(world, spacing=0.03):
    pts = []
    for o in world.obstacles:
        for poly in getattr(o.geometry, "geoms", [o.geometry]):
            ring = poly.exterior
            d = np.linspace(0, ring.length, max(8, int(ring.length / spacing)), endpoint=False)
            pts.append(np.array([ring.interpolate(x).coords[0] for x in d]))
    return np.concatenate(pts)


def run_one(kind: str, world, seed: int) -> dict:
    caster = worlds.ray_caster(world)
    angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)

    def sense(robot, pose):
        return Scan(angles=angles, ranges=caster.cast(pose[:2], angles + pose[2]), pose=pose)

    rng = np.random.default_rng(seed)
    if kind == "horizon":
        p = HorizonPlanner(1, HorizonConfig(bounds=world.domain, resolution_m=0.1, buffer_m=LAM,
                                            visibility=VIS, step_cap=400), rng)
    else:
        cfg = BaselineConfig(bounds=world.domain, resolution_m=0.1, buffer_m=LAM, step_cap=400, visibility=VIS)
        p = (FrontierPlanner if kind == "frontier" else RandomWalkPlanner)(1, cfg, rng)
    s = world.starts[0]
    t0 = time.perf_counter()
    res = drive(p, sense, [(s.x, s.y, s.yaw)])
    dt = time.perf_counter() - t0
    diag = math.hypot(world.width_m, world.height_m)
    cov = float(np.mean(p.explored_map.xi(boundary_samples(world)) >= -math.radians(1.0) * diag))
    n = p.steps[0]
    return {"steps": n, "length_m": polyline_length(res.paths[0]), "coverage": cov,
            "s_per_step": dt / max(n, 1), "finished": res.finished}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--walk-seeds", type=int, default=3)
    args = ap.parse_args()
    rows: dict[str, list[dict]] = {"horizon": [], "frontier": [], "random": []}
    for seed in range(args.seeds):
        world = worlds.fig5_world(seed)
        for kind in rows:
            if kind == "random" and seed >= args.walk_seeds:
                continue
            rows[kind].append(run_one(kind, world, seed))
    summary = {}
    for kind, rs in rows.items():
        summary[kind] = {k: float(np.median([r[k] for r in rs])) for k in ("steps", "length_m", "coverage", "s_per_step")}
        summary[kind]["runs"] = len(rs)
        summary[kind]["max_steps"] = int(max(r["steps"] for r in rs))
        print(f"{kind:9s} runs={len(rs):3d} median steps={summary[kind]['steps']:6.1f} "
              f"max={summary[kind]['max_steps']:4d} length={summary[kind]['length_m']:7.2f} m "
              f"coverage={summary[kind]['coverage']:.3f} time/step={summary[kind]['s_per_step'] * 1e3:7.1f} ms")
    base = summary["horizon"]
    ratios = {f"{k}_over_horizon": {m: summary[k][m] / base[m] for m in ("steps", "length_m", "s_per_step")}
              for k in ("frontier", "random")}
    for k, r in ratios.items():
        print(k, " ".join(f"{m}={v:.2f}" for m, v in r.items()))
    print(json.dumps({"bench": "planning_compare", "seeds": args.seeds, "summary": summary, "ratios": ratios}))


if __name__ == "__main__":
    main()
