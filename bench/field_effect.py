"""The perception's effect in the field: the paper's estimators against the robust ones on
noisy runs.

Every run goes through ``fleet run``'s machinery (the tank, teleport motion, no recording)
with ``--lidar rplidar`` (2 mm + 1 % range noise, beam jitter, dropouts) on the worlds of
``--worlds`` and seeds ``0 .. --seeds - 1``, once with ``--perception paper`` and once
with ``--perception robust``. Per world and perception it prints the boundary coverage
(mean and worst, from the ground truth), how many runs ended ``finished``, the finished
runs below 0.97 coverage (a run that says it saw everything when it did not) and the
median of the vantage steps. The last line is one JSON object.

    python bench/field_effect.py [--seeds 20] [--worlds fig4b fig7 fig8 platform] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fleet.config import RunConfig, config_to_toml  # noqa: E402
from fleet.sweep import LocalBackend  # noqa: E402

PERCEPTIONS = ("paper", "robust")


def run_world(world: str, perception: str, seeds: int, lidar: str, jobs: int, out: Path) -> list[dict]:
    texts = {s: config_to_toml(RunConfig(world=world, seed=s, lidar=lidar, perception=perception))
             for s in range(seeds)}
    rows: dict[int, dict] = {}
    runs_dir = out / f"{world}-{perception}"
    runs_dir.mkdir()
    with LocalBackend(jobs) as backend:
        backend.run(texts, runs_dir, False, lambda s, row: rows.__setitem__(s, row))
    return [rows[s] for s in sorted(rows)]


def summarise(rows: list[dict]) -> dict:
    cov = np.array([r.get("boundary_coverage") or 0.0 for r in rows])
    steps = [r["steps_total"] for r in rows if r.get("steps_total") is not None]
    finished = [r for r in rows if r["ended"] == "finished"]
    return {"runs": len(rows), "coverage_mean": float(cov.mean()), "coverage_worst": float(cov.min()),
            "finished": len(finished),
            "finished_below_0.97": sum(1 for r in finished if (r.get("boundary_coverage") or 0.0) < 0.97),
            "median_steps": float(np.median(steps)) if steps else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--worlds", nargs="*", default=["fig4b", "fig7", "fig8", "platform"])
    ap.add_argument("--lidar", default="rplidar")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for world in args.worlds:
            out[world] = {}
            for perception in PERCEPTIONS:
                s = out[world][perception] = summarise(
                    run_world(world, perception, args.seeds, args.lidar, args.jobs, Path(tmp)))
                print(f"{world:9s} {perception:7s} coverage mean {s['coverage_mean']:.3f} worst "
                      f"{s['coverage_worst']:.3f}  finished {s['finished']:2d}/{s['runs']}  finished below 0.97: "
                      f"{s['finished_below_0.97']}  median steps {s['median_steps']}", flush=True)
    print(json.dumps({"bench": "field_effect", "lidar": args.lidar, "seeds": args.seeds, "worlds": out}))


if __name__ == "__main__":
    main()
