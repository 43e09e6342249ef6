"""Sweep throughput: local worker processes against Ray tasks on this machine.

Runs the same sweep (``fig7``, noisy ``rplidar`` scans, teleport motion) three ways with the
same number of workers, in rotating order so that machine load hits all alike, and prints
the median wall time of each, the runs per second and the ratios:

``local``
    ``fleet sweep``'s default: a pool of spawned worker processes, started per sweep.
``ray``
    ``fleet sweep --backend ray`` without an address: each sweep starts a Ray instance
    and stops it, as the command does (its start-up is inside the time).
``ray_warm``
    the same tasks in a Ray session that outlives the sweeps (a cluster, or a notebook
    that keeps Ray up): workers stay warm between sweeps.

Each Ray run ships its folder back to the driver. All three must give the same rows (wall
times aside): the script checks it and reports ``rows_identical``. The last line is one
JSON object.

    python bench/sweep_backends.py [--seeds 24] [--jobs N (default: CPUs)] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ray  # noqa: E402

from fleet.config import RunConfig  # noqa: E402
from fleet.sweep import run_sweep  # noqa: E402


def _rows(result):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in result.rows]


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=24, help="runs per sweep (default 24)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="workers (default: CPUs)")
    ap.add_argument("--rounds", type=int, default=3, help="sweeps per backend (default 3)")
    args = ap.parse_args(argv)
    base = RunConfig(world="fig7", lidar="rplidar")
    seeds = list(range(args.seeds))
    sides = ("local", "ray", "ray_warm")
    times: dict[str, list[float]] = {side: [] for side in sides}
    rows: dict[str, list] = {}
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            for side in sides[k % 3:] + sides[:k % 3]:
                if side == "ray_warm":
                    ray.init(num_cpus=args.jobs, include_dashboard=False, log_to_driver=False,
                             logging_level="error")
                    run_sweep(base, seeds[:args.jobs], jobs=args.jobs, out_dir=Path(tmp),
                              sweep_id=f"warm-up-{k}", backend="ray")  # workers up and warm
                try:
                    t = time.perf_counter()
                    result = run_sweep(base, seeds, jobs=args.jobs, out_dir=Path(tmp),
                                       sweep_id=f"{side}-{k}", backend=side.removesuffix("_warm"))
                    times[side].append(time.perf_counter() - t)
                finally:
                    if side == "ray_warm":
                        ray.shutdown()
                rows.setdefault(side, _rows(result))
    med = {side: statistics.median(times[side]) for side in sides}
    out = {"runs": args.seeds, "jobs": args.jobs, "rounds": args.rounds}
    for side in sides:
        out[f"{side}_s"] = med[side]
        out[f"{side}_runs_per_s"] = args.seeds / med[side]
    out["ray_over_local"] = med["ray"] / med["local"]
    out["ray_warm_over_local"] = med["ray_warm"] / med["local"]
    out["rows_identical"] = rows["local"] == rows["ray"] == rows["ray_warm"]
    print(f"{args.seeds} runs of fig7 (rplidar) on {args.jobs} workers, median of {args.rounds} sweeps each:")
    for side, label in zip(sides, ("local processes", "Ray, own instance", "Ray, warm session")):
        print(f"  {label:18s} {med[side]:7.2f} s  ({args.seeds / med[side]:.2f} runs/s)")
    print(f"  ray / local {out['ray_over_local']:.3f}, warm ray / local {out['ray_warm_over_local']:.3f}; "
          f"rows identical: {out['rows_identical']}")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
