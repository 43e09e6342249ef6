"""Horizon chasing (Algorithm 1) against frontier exploration and the random walk.

Every planner runs through ``fleet run``'s own machinery (teleport motion, ideal LIDAR,
no recording) on the same worlds and seeds: generated Fig. 5 worlds ``fig5@0 ..
fig5@<n-1>`` and the library worlds named by ``--worlds``, with the body of ``--body``
(the paper's point observer by default); run ``i`` has seed ``i``. Coverage is the run summary's boundary coverage
(from the ground truth). Per planner it prints the median and largest step count, the
median path length, the median and smallest coverage, how the runs ended, and the share
of runs that ended ``finished`` below 0.99 coverage -- a run that says it saw everything
when it did not; that share must be 0 for horizon chasing. Then the ratios of the
frontier and random-walk medians to horizon chasing's. The last line is one JSON object.

    python bench/planning_compare.py [--seeds 10] [--worlds fig4a fig7 fig8] [--jobs 2]
                                     [--planners horizon frontier random] [--perception robust]
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fleet.config import RunConfig, config_to_toml  # noqa: E402
from fleet.sweep import LocalBackend  # noqa: E402

PLANNERS = ("horizon", "frontier", "random")


def run_all(planner: str, refs: list[str], body: str, cap: int, jobs: int, out: Path,
            perception: str = "paper") -> list[dict]:
    texts = {i: config_to_toml(RunConfig(world=ref, planner=planner, body=body, seed=i, max_steps=cap,
                                         perception=perception))
             for i, ref in enumerate(refs)}
    rows: dict[int, dict] = {}
    runs_dir = out / planner
    runs_dir.mkdir()
    with LocalBackend(jobs) as backend:
        backend.run(texts, runs_dir, False, lambda i, row: rows.__setitem__(i, row))
    return [dict(rows[i], world=refs[i]) for i in sorted(rows)]


def summarise(rows: list[dict]) -> dict:
    ok = [r for r in rows if r.get("steps_total") is not None]
    cov = np.array([r["boundary_coverage"] for r in ok])
    ends = collections.Counter(r["ended"] for r in rows)
    false_finish = [r["world"] for r in ok if r["ended"] == "finished" and r["boundary_coverage"] < 0.99]
    return {
        "runs": len(rows),
        "median_steps": float(np.median([r["steps_total"] for r in ok])),
        "max_steps": int(max(r["steps_total"] for r in ok)),
        "median_path_m": float(np.median([r["path_length_m"] for r in ok])),
        "median_coverage": float(np.median(cov)),
        "min_coverage": float(cov.min()),
        "share_finished_below_0.99": len(false_finish) / len(rows),
        "finished_below_0.99": false_finish,
        "ended": dict(ends),
        "rows": [{"world": r["world"], "steps": r.get("steps_total"), "coverage": r.get("boundary_coverage"),
                  "ended": r["ended"]} for r in rows],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="generated Fig. 5 worlds (default 10)")
    ap.add_argument("--worlds", nargs="*", default=["fig4a", "fig6", "fig7", "fig8"],
                    help="library worlds run as well")
    ap.add_argument("--body", choices=("point", "tank"), default="point")
    ap.add_argument("--cap", type=int, default=400, help="step cap (the paper's 400)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--planners", nargs="*", choices=PLANNERS, default=list(PLANNERS))
    ap.add_argument("--perception", choices=("paper", "robust"), default="paper",
                    help="the station's estimators (fleet run --perception)")
    args = ap.parse_args()
    refs = [f"fig5@{s}" for s in range(args.seeds)] + list(args.worlds)
    summary = {}
    with tempfile.TemporaryDirectory() as tmp:
        for planner in args.planners:
            summary[planner] = s = summarise(run_all(planner, refs, args.body, args.cap, args.jobs, Path(tmp),
                                                     args.perception))
            print(f"{planner:9s} runs={s['runs']:3d} steps median {s['median_steps']:5.1f} max {s['max_steps']:4d}  "
                  f"path median {s['median_path_m']:7.2f} m  coverage median {s['median_coverage']:.3f} "
                  f"min {s['min_coverage']:.3f}  finished below 0.99: {s['share_finished_below_0.99']:.2f}  "
                  f"ended {s['ended']}")
    base = summary.get("horizon")
    ratios = {f"{k}_over_horizon": {m: summary[k][m] / base[m] for m in ("median_steps", "median_path_m")}
              for k in ("frontier", "random") if k in summary and base is not None}
    for k, r in ratios.items():
        print(k, " ".join(f"{m}={v:.2f}" for m, v in r.items()))
    print(json.dumps({"bench": "planning_compare", "body": args.body, "perception": args.perception, "worlds": refs,
                      "summary": summary, "ratios": ratios}))


if __name__ == "__main__":
    main()
