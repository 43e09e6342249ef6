"""What the link's rounding of ranges to whole centimetres costs Algorithm 1 on Fig. 5.

The MAVLink profile carries every scan as ``OBSTACLE_DISTANCE`` sectors in centimetres
(``fleet.mavlink_profile``), so the station never sees a range closer than 5 mm to the
truth, even from the ideal sensor. The paper's simulations had the exact ranges. This
bench runs the same generated Fig. 5 worlds (point observer, teleport, ideal LIDAR, seed
``i`` on ``fig5@i``) through the link as every run does, and again with each scan's exact
ranges handed to the station beside the link (a counterfactual the product does not
offer: it patches the vehicle's encoder and the station's decoder of this process only),
for the paper's estimators and the robust ones. Per setting it prints how the runs ended,
the median and largest step count of the finished runs, and how many finished below 0.99
of the boundary; then the ratios of the rounded runs' figures to the exact ones', and
one JSON object on the last line.

    python bench/link_rounding.py [--seeds 200] [--jobs 2] [--perception paper robust]

Measured with ``--seeds 1000`` (11 min 37 s on two workers):

===============  ========  ===================  ==========================
estimators       ranges    finished, of 1000    steps of finished: median / max
===============  ========  ===================  ==========================
paper            link      985 (0 below 0.99)   23 / 37
paper            exact     994 (0 below 0.99)   20 / 28
robust           link      997 (0 below 0.99)   20 / 28
robust           exact     1000 (1 below 0.99)  20 / 27
===============  ========  ===================  ==========================

The rounding, not the method, makes up the paper's estimators' difference to the paper's
mode of 19-20 steps: their ENO curvature at a tangent horizon comes from second
derivatives of ``rho`` and reads the rounding (fig6's disc, 1.667/m, from one pose: 1.68/m
from the exact ranges, -3.5 and +4.7/m from the rounded ones), so the overshoots past
tangent horizons go astray. The robust estimators, which count the rounding as noise
(``fleet.run.planners.visibility_config``), lose nothing to it.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _carry_exact_ranges() -> None:
    """Hand the station each scan's exact ranges in place of the decoded centimetres
    (same beams, same no-returns), keyed by the scan's ``time_usec``."""
    import fleet.mavlink_profile as profile
    import fleet.station.telemetry as station
    import fleet.vehicle.telemetry as vehicle

    sent: dict[int, np.ndarray] = {}
    encode, decode = profile.scan_to_messages, profile.messages_to_sectors

    def scan_to_messages(scan, sensor_type=None):
        msgs = encode(scan, sensor_type)
        angles = np.asarray(scan.angles, dtype=float)
        sent[int(msgs[0].time_usec)] = np.asarray(scan.ranges, dtype=float)[np.argsort(angles, kind="stable")]
        return msgs

    def messages_to_sectors(msgs):
        got = decode(msgs)
        exact = sent.pop(int(msgs[0].time_usec), None)
        if exact is None or exact.shape != got.ranges.shape:
            raise RuntimeError("link_rounding: a scan arrived without its exact ranges")
        ranges = got.ranges.copy()
        ranges[np.isfinite(ranges)] = exact[np.isfinite(ranges)]
        return type(got)(angles=got.angles, ranges=ranges, t_s=got.t_s, min_range_m=got.min_range_m,
                         max_range_m=got.max_range_m)

    vehicle.scan_to_messages = scan_to_messages
    station.messages_to_sectors = messages_to_sectors


def _run(job: tuple[int, str]) -> tuple[str, int, int, float]:
    seed, perception = job
    from fleet.config import OutputConfig, RunConfig
    from fleet.run import run

    with tempfile.TemporaryDirectory() as tmp:
        r = run(RunConfig(world=f"fig5@{seed}", seed=seed, body="point", perception=perception),
                OutputConfig(out_dir=tmp, run_id="x", no_record=True, progress=False))
    return r.ended, seed, int(r.summary["steps"]["total"]), float(r.summary["coverage"]["boundary"])


def summarise(rows: list[tuple[str, int, int, float]]) -> dict:
    done = [r for r in rows if r[0] == "finished"]
    steps = np.array([r[2] for r in done])
    return {"runs": len(rows), "finished": len(done), "median_steps": float(np.median(steps)),
            "max_steps": int(steps.max()), "finished_below_0.99": sum(r[3] < 0.99 for r in done)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=200, help="generated Fig. 5 worlds (default 200)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--perception", nargs="*", choices=("paper", "robust"), default=["paper", "robust"])
    args = ap.parse_args()
    result: dict = {"bench": "link_rounding", "seeds": args.seeds}
    for perception in args.perception:
        for exact in (False, True):
            # workers of their own: the exact channel patches the modules of the process
            with Pool(args.jobs, initializer=_carry_exact_ranges if exact else None) as pool:
                rows = pool.map(_run, [(s, perception) for s in range(args.seeds)], chunksize=4)
            key = f"{perception}_{'exact' if exact else 'link'}"
            result[key] = s = summarise(rows)
            print(f"{key:13s} finished {s['finished']:4d}/{s['runs']}  steps median {s['median_steps']:4.1f} "
                  f"max {s['max_steps']:3d}  finished below 0.99: {s['finished_below_0.99']}")
        link, exact_ = result[f"{perception}_link"], result[f"{perception}_exact"]
        result[f"{perception}_link_over_exact"] = {m: link[m] / exact_[m] for m in ("median_steps", "max_steps")}
        print(f"{perception} link/exact: median {result[f'{perception}_link_over_exact']['median_steps']:.2f}, "
              f"max {result[f'{perception}_link_over_exact']['max_steps']:.2f}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
