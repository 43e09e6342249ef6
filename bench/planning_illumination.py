"""Exposure gain of the path post-processing (Section 4) on the Fig. 10 and Fig. 11 worlds.

Explores each world with Algorithm 1 (teleport motion, ideal ray-cast scans), then runs
the flow (11) of Problem 4.1 on the explored map with the paper's parameters (Fig. 10:
``C = 15``, Fig. 11: ``C = 20``; ``lambda = 0.1``, ``mu = 1``) and prints the exposure ratio
``int I(t) / int I(0)`` over the iterations, next to the paper's figures (about 1 % and
about 23 %). The last line is one JSON object.

    python bench/planning_illumination.py [--iters 100] [--res 0.05]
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
from planning import HorizonConfig, HorizonPlanner, IlluminationConfig, drive, optimise_path  # noqa: E402

PAPER = {"fig10": (15.0, 0.01), "fig11": (20.0, 0.23)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iters", type=int, default=100)
    ap.add_argument("--res", type=float, default=0.05)
    args = ap.parse_args()
    out = {}
    for name, (C, paper_gain) in PAPER.items():
        w = worlds.load_world(name)
        caster = worlds.ray_caster(w)
        angles = np.linspace(-math.pi, math.pi, 720, endpoint=False)

        def sense(robot, pose, caster=caster):
            return Scan(angles=angles, ranges=caster.cast(pose[:2], angles + pose[2]), pose=pose)

        p = HorizonPlanner(1, HorizonConfig(bounds=w.domain, resolution_m=args.res, buffer_m=0.15,
                                            visibility=VisibilityConfig(n_bins=360)), np.random.default_rng(0))
        s = w.starts[0]
        path = drive(p, sense, [(s.x, s.y, s.yaw)]).paths[0]
        m = p.explored_map
        cfg = IlluminationConfig(C=C, lam=0.1, mu=1.0, n_iter=args.iters, length_scale_m=w.scale,
                                 min_clearance_m=0.1)
        t0 = time.perf_counter()
        res = optimise_path(path, ~m.free_mask, m.bounds, m.resolution_m, cfg, free_mask=m.free_mask)
        dt = time.perf_counter() - t0
        gain = float(res.exposure_ratio[-1] - 1.0)
        out[name] = {"vantage_points": int(path.shape[0]), "gain": gain, "peak_gain": float(res.exposure_ratio.max() - 1),
                     "paper_gain": paper_gain,
                     "gain_over_paper": gain / paper_gain, "seconds": dt, "rejected_updates": res.rejected}
        marks = res.exposure_ratio[:: max(1, args.iters // 10)]
        print(f"{name}: {path.shape[0]} vantage points, exposure ratio " + " ".join(f"{v:.3f}" for v in marks)
              + f" -> gain {100 * gain:.1f} % (paper about {100 * paper_gain:.0f} %), {dt:.1f} s")
    print(json.dumps({"bench": "planning_illumination", "iters": args.iters, "res_m": args.res, "worlds": out}))


if __name__ == "__main__":
    main()
