"""Every library world (and the test worlds never tuned for) in the testbed's own setting.

The tank body, physics motion, the ``rplidar`` noise and a lossy link (``--loss 0.2
--latency 0.2 --corrupt 0.01`` by default), one run per world and seed through ``fleet
run``'s machinery, no recording. Prints per run how it ended, the boundary coverage from
the ground truth, the share of the boundary the tank could see at all from where it can go
(:mod:`fleet.reachable`) and the coverage as a share of that, and the steps; then the
share of runs that ended ``finished`` below ``--bar`` coverage (which must be 0), the runs
below the bar, those below it of what their body could see, and the runs that ended
neither ``finished`` nor ``unreachable``. The last line is one JSON object.

    python bench/field_worlds.py [--seeds 0] [--jobs 2] [--worlds fig7 platform ...] [--perception robust]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import worlds  # noqa: E402
from fleet.config import LinkFaults, RunConfig, config_to_toml  # noqa: E402
from fleet.sweep import LocalBackend  # noqa: E402

TEST_WORLDS = Path(__file__).resolve().parents[1] / "tests" / "data" / "worlds"
#: Library worlds left out by default: fig1 (a point cloud figure) and fig10 (a path
#: figure whose world is one disc) are not exploration experiments.
SKIP = ("fig1",)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", nargs="*", default=None,
                    help="worlds to run (default: the library and the test worlds)")
    ap.add_argument("--seeds", type=int, nargs="*", default=[0])
    ap.add_argument("--motion", choices=("physics", "teleport"), default="physics")
    ap.add_argument("--lidar", default="rplidar")
    ap.add_argument("--loss", type=float, default=0.2)
    ap.add_argument("--latency", type=float, default=0.2)
    ap.add_argument("--corrupt", type=float, default=0.01)
    ap.add_argument("--perception", choices=("paper", "robust"), default="paper",
                    help="the station's estimators (fleet run --perception)")
    ap.add_argument("--bar", type=float, default=0.97)
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    refs = args.worlds if args.worlds is not None else (
        [w for w in sorted(worlds.library_names()) if w not in SKIP]
        + [str(p) for p in sorted(TEST_WORLDS.glob("*.toml"))])
    faults = LinkFaults(loss=args.loss, latency_s=args.latency, corrupt=args.corrupt)
    out: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp, LocalBackend(args.jobs) as backend:
        for k, ref in enumerate(refs):  # a folder per world: run folders are named by seed
            texts = {seed: config_to_toml(RunConfig(world=ref, seed=seed, motion=args.motion,
                                                    lidar=args.lidar, link=faults, body="tank",
                                                    perception=args.perception))
                     for seed in args.seeds}
            folder = Path(tmp) / str(k)
            folder.mkdir()
            rows: dict[int, dict] = {}
            backend.run(texts, folder, False, lambda seed, row: rows.__setitem__(seed, row))
            for seed in args.seeds:
                r = dict(rows[seed], world=Path(ref).stem)  # a test world by its name, not its path
                out.append(r)
                cov, reach = r.get("boundary_coverage") or 0.0, r.get("reachable_coverage") or 1.0
                print(f"{Path(ref).stem:12s} s{seed:<3d} {r['ended']:28s} coverage {cov:.3f} of reachable "
                      f"{reach:.3f} ({cov / reach:.3f}) steps {r.get('steps_total')}", flush=True)
    false_finish = [r["world"] for r in out if r["ended"] == "finished" and r["boundary_coverage"] < args.bar]
    other = [(r["world"], r["ended"]) for r in out if r["ended"] not in ("finished", "unreachable")]
    covs = [r["boundary_coverage"] for r in out if r.get("boundary_coverage") is not None]
    below = [r["world"] for r in out if (r.get("boundary_coverage") or 0.0) < args.bar]
    below_reach = [r["world"] for r in out
                   if (r.get("boundary_coverage") or 0.0) < args.bar * (r.get("reachable_coverage") or 1.0)]
    print(f"{len(out)} runs: finished below {args.bar}: {len(false_finish)}; below {args.bar} at all: "
          f"{below}; below {args.bar} of what the tank can see: "
          f"{below_reach}; smallest coverage {min(covs):.3f}; other ends: {other}")
    print(json.dumps({"bench": "field_worlds", "perception": args.perception, "runs": len(out),
                      "share_finished_below_bar": len(false_finish) / len(out), "bar": args.bar,
                      "min_coverage": min(covs), "below_bar": below, "below_bar_of_reachable": below_reach,
                      "other_ends": other,
                      "rows": [{k: r.get(k) for k in ("world", "seed", "ended", "boundary_coverage",
                                                       "reachable_coverage", "steps_total", "path_length_m")}
                               for r in out]}))


if __name__ == "__main__":
    main()
