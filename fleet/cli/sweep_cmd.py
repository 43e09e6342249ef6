"""``fleet sweep``: many seeded runs on local worker processes or Ray, one merged table."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from fleet.cli.errors import UsageError
from fleet.cli.feedback import add_quiet_flag, progress_enabled
from fleet.cli.run_cmd import add_run_flags, config_from_args, run_flags_given
from fleet.config import SWEEP_BACKENDS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="many seeded runs fanned out to worker processes",
        description="Run one configuration once per seed on local worker processes or on "
                    "Ray and merge the summaries into <out>/<sweep-id>/results.csv, results.json "
                    "and results.parquet (written even if the sweep is interrupted).")
    p.add_argument("--config", type=Path, default=None, metavar="TOML",
                   help="base config.toml; flags override it")
    p.add_argument("--seeds", default=None, metavar="SPEC",
                   help="seeds: 0:100 (half-open range), 1,2,5, or a mix (default 0:10)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="runs at once: worker processes (default: CPU count); with ray, "
                        "tasks in flight (default: the cluster's CPUs at the start; give it "
                        "on an autoscaling cluster)")
    p.add_argument("--backend", choices=SWEEP_BACKENDS, default="local",
                   help="local worker processes (default) or ray: a Ray cluster with "
                        "--address, else a Ray instance started on this machine")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="Ray cluster to join (auto, host:6379, ray://host:10001); "
                        "only with --backend ray")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="parent folder (default logs/)")
    p.add_argument("--sweep-id", default=None, help="name of the sweep folder")
    p.add_argument("--record", action="store_true", help="record every run (large)")
    p.add_argument("--resume", type=Path, default=None, metavar="SWEEP_DIR",
                   help="finish a stopped sweep: rerun its interrupted or lost seeds with "
                        "its own settings, in its folder (no run flags, --seeds, --out, "
                        "--sweep-id or --record)")
    add_quiet_flag(p)
    add_run_flags(p)
    p.set_defaults(func=run, gui=None)


def run(args: argparse.Namespace) -> int:
    from fleet.config import OutputConfig
    from fleet.progress import runs_progress
    from fleet.sweep import parse_seeds, read_results, resume_sweep, run_sweep
    from fleet.sweep_table import LOST, resumable

    if args.address is not None and args.backend != "ray":
        raise UsageError("--address names a Ray cluster: use it with --backend ray")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.resume is not None:
        given = run_flags_given(args) + [flag for flag, value in (
            ("--seeds", args.seeds), ("--out", args.out), ("--sweep-id", args.sweep_id),
            ("--record", args.record or None)) if value is not None]
        if given:
            raise UsageError(f"--resume continues a sweep with its own settings: drop {', '.join(given)}")
        _, rows, _ = read_results(args.resume)
        total = sum(resumable(r) for r in rows.values())
    else:
        if args.sweep_id is not None:
            OutputConfig(run_id=args.sweep_id)  # same naming rule as a run id
        if args.seed is not None:
            raise UsageError("a sweep runs once per seed of --seeds; --seed is for fleet run")
        seeds = parse_seeds(args.seeds or "0:10")
        base = config_from_args(args)
        total = len(seeds)
    done = []
    bar = runs_progress(f"fleet sweep{' --resume' if args.resume else ''}", total,
                        enabled=progress_enabled(args))

    def on_result(row) -> None:
        done.append(row)
        ended = str(row.get("ended", ""))
        bar.done(not (ended.startswith("failed") or ended.startswith(LOST)))

    jobs = args.jobs
    if args.backend == "local":
        jobs = min(args.jobs or max(1, os.cpu_count() or 1), max(total, 1))
    common = {"jobs": jobs, "on_result": on_result, "backend": args.backend, "address": args.address}
    with bar:
        if args.resume is not None:
            result = resume_sweep(args.resume, **common)
        else:
            result = run_sweep(base, seeds, out_dir=args.out or Path("logs"),
                               sweep_id=args.sweep_id, record=args.record, **common)
    if args.resume is not None:
        taken = total - len(done)
        crashed = (f" ({len(result.crashed)} crashed: a run folder without its summary)"
                   if result.crashed else "")
        print((f"resumed {total} interrupted or lost run(s): {len(done)} run again{crashed}"
               + (f", {taken} found finished in their folders" if taken else "")) if total else
              "nothing to resume: every run of that sweep has ended")
    ended = [str(e) for e in result.column("ended")]
    steps = [s for s in result.column("steps_total") if isinstance(s, int)]
    from planning.work_left import UNREACHABLE

    stuck = sum(r == UNREACHABLE for r in result.column("stop_reason"))
    failed = sum(e.startswith("failed") for e in ended)
    lost = sum(e.startswith(LOST) for e in ended)
    print(f"sweep {result.sweep_dir.name}: {len(ended)} runs, "
          f"{sum(e == 'finished' for e in ended)} finished"
          + (f" ({stuck} leaving work no robot could get to see)" if stuck else "")
          + f", {failed} failed"
          + (f", {lost} lost (a worker or node died: --resume {result.sweep_dir} runs them again)"
             if lost else ""))
    if steps:
        print(f"  steps total: min {min(steps)}, mean {sum(steps) / len(steps):.1f}, "
              f"max {max(steps)}")
    cov = [c for c in result.column("boundary_coverage") if isinstance(c, (int, float))]
    if cov:
        print(f"  boundary coverage: min {100 * min(cov):.1f} %, mean {100 * sum(cov) / len(cov):.1f} %, "
              f"max {100 * max(cov):.1f} %")
    print(f"  results: {result.csv_path}, {result.json_path} and {result.parquet_path}")
    return 0 if not (failed or lost) else 1
