"""What a step of exploration costs, against its floor, along a run and across a sweep.

One process, fixed seeds. Two runs through ``fleet.run.run`` (teleport motion, the point
observer on the planar scene, ideal LIDAR, no recording) on one large generated world
(``--count`` random non-convex blobs in a ``--size`` m square, so that both planners
have hundreds of steps to take):

- Algorithm 1 (horizon chasing, nearest edge), to its end or ``--cap`` steps;
- the random walk, to ``--cap`` steps (400, as in the paper's Fig. 5).

A step's time is the wall time from one observation handed to the planner to the next:
the planner's decision, the MAVLink round trip, the move, the scan, its perception and
the map update; the share of it spent in the station's planning call (the planner's
perception, map and book updates, stopping test and decision) is printed beside it. The
time "at step k" is the median over steps ``k - 5 .. k + 5``. The
floor of a step is one scan of the same sensor in the same scene plus its perception
(``perception.visibility``), timed in the same process after the runs.

Then sweep throughput: ``--sweep-runs`` Algorithm 1 runs on generated Fig. 5 worlds
(``fig5@<seed>``, point observer) through the sweep's local backend with one worker (in
process) and with two (spawned processes), in runs per second. Each spawned worker
starts once (imports, kernels loaded from the cache: a few seconds) and then runs its share,
so the rate of a short sweep is mostly start-up: on an idle machine 12 runs gave a
speed-up of 1.16, 100 runs 1.81.

    python bench/explore_steps.py [--cap 400] [--size 16] [--count 110] [--sweep-runs 100]

Last line: JSON with ``per_step_over_floor`` (the larger of the two planners' median
step time over the floor), ``step400_over_step25`` (the larger of the two planners' time
at their last measured step over step 25, among runs that reached step 100; the mark
used is under ``last_mark``), ``fig5_runs_per_s_1``, ``fig5_runs_per_s_2``
and ``speedup``, with the details under ``runs``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import fleet.run.runner as runner  # noqa: E402
from fleet.station import Station  # noqa: E402
from fleet.config import OutputConfig, RunConfig, config_to_toml  # noqa: E402

WORLD = """\
note = "bench/explore_steps.py: {count} random blobs in a {size} m square."
scale = 1.0
domain = [0.0, 0.0, {size}, {size}]
disjoint = true

[generator]
kind = "random"
seed = {seed}
count = {count}
size_range = [0.3, 0.9]
nonconvexity = 0.5
min_gap = 0.35
"""

MARKS = (25, 100, 400)


class StepClock:
    """Wraps the planner a run makes and stamps every observation it is handed; sums the
    time spent in the station's planning call (:meth:`fleet.station.Station._plan`: the
    planner's perception, observation, stopping test and decisions), the rest of a step
    being the MAVLink round trip, the vehicles, the move and the scan."""

    def __init__(self) -> None:
        self.stamps: list[float] = []
        self.planner = None
        self.planning_s = 0.0
        self._make = runner.make_planner
        self._plan = Station._plan

    def __enter__(self) -> StepClock:
        def make(*args, **kwargs):
            planner = self._make(*args, **kwargs)
            observe = planner.observe

            def timed(*a, **k):
                out = observe(*a, **k)
                self.stamps.append(time.perf_counter())
                return out

            planner.observe = timed
            self.planner = planner
            return planner

        def plan(station):
            t0 = time.perf_counter()
            self._plan(station)
            self.planning_s += time.perf_counter() - t0

        runner.make_planner = make
        Station._plan = plan
        return self

    def __exit__(self, *exc: object) -> None:
        runner.make_planner = self._make
        Station._plan = self._plan

    def step_times(self) -> np.ndarray:
        """``(n - 1,)`` seconds between successive observations (the first is the start's)."""
        return np.diff(np.array(self.stamps))


def timed_run(config: RunConfig, out: Path, run_id: str) -> dict:
    with StepClock() as clock:
        result = runner.run(config, OutputConfig(out_dir=out, run_id=run_id, no_record=True,
                                                 progress=False))
    dt = clock.step_times()  # dt[i]: the step to vantage point i + 1 (0 is the start)
    at = {}
    for k in MARKS:
        if dt.shape[0] >= k - 1:
            window = dt[max(k - 6, 0):min(k + 5, dt.shape[0])]  # steps k - 5 .. k + 5
            at[k] = float(np.median(window))
    s = result.summary
    return {"ended": s["ended"], "steps": s["steps"]["total"], "coverage": s["coverage"]["boundary"],
            "median_step_s": float(np.median(dt)), "at_step_s": at, "wall_s": s["wall_time_s"],
            "planning_share": clock.planning_s / float(np.sum(dt))}


def floor_s(config: RunConfig, repeats: int) -> float:
    """Median seconds of one scan plus its perception, in the run's own scene and sensor."""
    import perception
    import sim
    from fleet.run.bodies import add_bodies, body_plan, fit_world, lidar_config
    from fleet.run.planners import visibility_config

    world = runner.resolve_world(config.world)
    world = fit_world(world, body_plan(config, world))
    plan = body_plan(config, world)
    lidar_cfg = lidar_config(plan, config.lidar.value)
    scene = runner.make_scene(config, world)
    try:
        rng = np.random.default_rng(0)
        lidar = sim.Lidar(add_bodies(scene, list(world.starts[:1]), plan)[0], lidar_cfg)
        vis_cfg = visibility_config(config, world, lidar_cfg)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            scan, = scene.scan([lidar], rng)
            perception.visibility(scan, vis_cfg)
            times.append(time.perf_counter() - t0)
    finally:
        scene.close()
    return float(np.median(times))


def sweep_rate(jobs: int, seeds: list[int], out: Path) -> float:
    from fleet.sweep import LocalBackend

    texts = {s: config_to_toml(RunConfig(world=f"fig5@{s}", body="point", seed=s, max_steps=100))
             for s in seeds}
    rows = {}
    runs_dir = out / f"sweep{jobs}"
    runs_dir.mkdir()
    t0 = time.perf_counter()
    with LocalBackend(jobs) as backend:
        backend.run(texts, runs_dir, False, lambda s, row: rows.__setitem__(s, row))
    dt = time.perf_counter() - t0
    bad = [s for s, r in rows.items() if not str(r.get("ended", "")).startswith(("finished", "unreachable"))]
    if bad:
        print(f"warning: sweep runs {bad} did not end finished/unreachable", file=sys.stderr)
    return len(seeds) / dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cap", type=int, default=400, help="step cap of both runs (default 400)")
    ap.add_argument("--size", type=float, default=16.0, help="side of the square world, m")
    ap.add_argument("--count", type=int, default=110, help="obstacles in it")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--floor-repeats", type=int, default=200)
    ap.add_argument("--sweep-runs", type=int, default=100,
                    help="runs per sweep (default 100: with 12, the spawned workers' start-up "
                         "held the 2-worker rate to 1.16x)")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        world_file = out / "bench_world.toml"
        world_file.write_text(WORLD.format(size=args.size, count=args.count, seed=args.seed))
        base = RunConfig(world=str(world_file), body="point", seed=args.seed, max_steps=args.cap)
        runs = {"horizon": timed_run(base, out, "horizon"),
                "random": timed_run(base.replace(planner="random"), out, "random")}
        floor = floor_s(base, args.floor_repeats)
        print(f"floor (one scan + its perception): {floor * 1e3:.2f} ms")
        for name, r in runs.items():
            at = " ".join(f"step {k}: {v * 1e3:.1f} ms ({v / floor:.2f}x)" for k, v in r["at_step_s"].items())
            print(f"{name:8s} {r['steps']:4d} steps, ended {r['ended']}, coverage {r['coverage']:.3f}; "
                  f"median step {r['median_step_s'] * 1e3:.1f} ms = {r['median_step_s'] / floor:.2f}x floor; {at}")
            rest = (1.0 - r["planning_share"]) * r["median_step_s"]
            print(f"{'':8s} {r['planning_share']:.0%} of the steps' time in planning; the rest "
                  f"(link, vehicles, move, scan) about {rest * 1e3:.1f} ms = {rest / floor:.2f}x floor a step")
        seeds = list(range(args.sweep_runs))
        rate1 = sweep_rate(1, seeds, out)
        rate2 = sweep_rate(2, seeds, out)
        print(f"fig5 sweep, {len(seeds)} Algorithm 1 runs: {rate1:.3f} runs/s with 1 worker, "
              f"{rate2:.3f} with 2 ({rate2 / rate1:.2f}x)")

    def growth(r: dict) -> float | None:
        """Time at the run's last measured mark over step 25 (None with one mark only)."""
        at = r["at_step_s"]
        return at[max(at)] / at[25] if 25 in at and len(at) > 1 else None

    grown = [g for g in (growth(r) for r in runs.values()) if g is not None]

    print(json.dumps({
        "bench": "explore_steps",
        "per_step_over_floor": max(r["median_step_s"] for r in runs.values()) / floor,
        "step400_over_step25": max(grown) if grown else None,
        "last_mark": {k: max(r["at_step_s"]) if r["at_step_s"] else None for k, r in runs.items()},
        "fig5_runs_per_s_1": rate1, "fig5_runs_per_s_2": rate2, "speedup": rate2 / rate1,
        "floor_s": floor,
        "runs": {k: {**v, "over_floor": v["median_step_s"] / floor, "growth": growth(v)} for k, v in runs.items()},
    }))


if __name__ == "__main__":
    main()
