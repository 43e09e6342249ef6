"""Many seeded runs fanned out to local worker processes, merged into one table.

Each run is an ordinary :func:`fleet.run.run` in its own folder under
``<out>/<sweep-id>/runs/``; the sweep folder gets ``results.csv`` and ``results.json`` with
one row per run, in seed order whatever order the workers finished in. Runs are recorded
only on request (a recording per run is large).
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import io
import logging
import multiprocessing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fleet.config import OutputConfig, RunConfig, config_from_toml, config_to_toml
from fleet.run.ids import create_run_dir
from fleet.run.outputs import write_atomic, write_json

log = logging.getLogger(__name__)

#: Columns of ``results.csv``, in order.
COLUMNS = ("seed", "run_id", "ended", "stop_reason", "left_open", "robots", "steps_total", "steps_max",
           "path_length_m", "boundary_coverage", "free_iou", "map_mean_error_m", "sim_time_s", "wall_time_s")


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``"0:10"`` (half-open range), ``"3,5,8"`` or a mix ``"0:3,10"``.

    Raises
    ------
    ValueError
        For anything else, empty ranges, negative or repeated seeds.
    """
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if ":" in part:
                lo, hi = (int(v) for v in part.split(":"))
                if hi <= lo:
                    raise ValueError
                seeds.extend(range(lo, hi))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ValueError(
                f"seeds must look like 0:100 or 1,2,5 (got {text!r} at {part!r})") from None
    if any(s < 0 for s in seeds):
        raise ValueError(f"seeds must be >= 0, got {text!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds repeat in {text!r}")
    return seeds


def result_row(summary: dict[str, Any]) -> dict[str, Any]:
    """The table row of one run's summary."""
    cov = (summary.get("coverage") or {}).get("boundary")
    me = summary.get("map_error") or {}
    end = summary.get("planner_end") or {}
    return {
        "seed": summary["seed"],
        "run_id": summary["run_id"],
        "ended": summary["ended"],
        "stop_reason": end.get("reason"),
        "left_open": end.get("left_open"),
        "robots": summary["robots"],
        "steps_total": summary["steps"]["total"],
        "steps_max": max(summary["steps"]["per_robot"], default=0),
        "path_length_m": summary["path_length_m"]["total"],
        "boundary_coverage": cov,
        "free_iou": me.get("free_iou"),
        "map_mean_error_m": me.get("mean_m"),
        "sim_time_s": summary["sim_time_s"],
        "wall_time_s": summary["wall_time_s"],
    }


def _run_one(config_text: str, runs_dir: str, record: bool) -> dict[str, Any]:
    """Worker body: rebuild the config from TOML (plain text pickles everywhere), run it."""
    from fleet.run import run

    config = config_from_toml(config_text, source="sweep")
    run_id = f"s{config.seed}"
    try:
        result = run(config, OutputConfig(out_dir=Path(runs_dir), run_id=run_id,
                                          no_record=not record, progress=False))
    except ValueError as exc:
        return {"seed": config.seed, "run_id": run_id, "ended": f"failed: {exc}"}
    return result_row(result.summary)


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its folder and one row per run, in seed order."""

    sweep_dir: Path
    rows: list[dict[str, Any]]

    @property
    def csv_path(self) -> Path:
        return self.sweep_dir / "results.csv"

    @property
    def json_path(self) -> Path:
        return self.sweep_dir / "results.json"

    def column(self, name: str) -> list[Any]:
        return [r.get(name) for r in self.rows]


def run_sweep(base: RunConfig, seeds: Sequence[int], *, jobs: int = 1,
              out_dir: Path = Path("logs"), sweep_id: str | None = None,
              record: bool = False,
              on_result: Callable[[dict[str, Any]], None] | None = None) -> SweepResult:
    """Run ``base`` once per seed on ``jobs`` local processes and merge the results.

    Parameters
    ----------
    base : RunConfig
        Every run uses it with its own ``seed``.
    jobs : int
        Worker processes (1 runs in this process, no pool).
    on_result : callable, optional
        Called with each row as runs finish (for progress display).
    """
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    seeds = list(seeds)
    if not seeds:
        raise ValueError("a sweep needs at least one seed")
    from fleet.run import resolve_world

    world = resolve_world(base.world)  # a bad world fails once, here, not in every worker
    name = sweep_id or f"sweep-{world.name}"
    sweep_dir = create_run_dir(out_dir, sweep_id, name if sweep_id else name, seeds[0])
    runs_dir = sweep_dir / "runs"
    runs_dir.mkdir(exist_ok=True)
    write_atomic(sweep_dir / "config.toml", config_to_toml(
        base, comment=f"sweep base config; seeds {seeds[0]}..{seeds[-1]} ({len(seeds)} runs)"))
    texts = {s: config_to_toml(base.replace(seed=s)) for s in seeds}
    rows: dict[int, dict[str, Any]] = {}
    if jobs == 1:
        for s in seeds:
            rows[s] = _run_one(texts[s], str(runs_dir), record)
            if on_result:
                on_result(rows[s])
    else:
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(_run_one, texts[s], str(runs_dir), record): s for s in seeds}
            for fut in cf.as_completed(futures):
                s = futures[fut]
                try:
                    rows[s] = fut.result()
                except Exception as exc:  # a crashed worker is one failed row
                    rows[s] = {"seed": s, "run_id": f"s{s}", "ended": f"failed: {exc}"}
                if on_result:
                    on_result(rows[s])
    ordered = [rows[s] for s in seeds]
    write_results(sweep_dir, ordered, seeds)
    return SweepResult(sweep_dir, ordered)


def write_results(sweep_dir: Path, rows: list[dict[str, Any]], seeds: Sequence[int]) -> None:
    from planning.fleet_base import NOTHING_REACHABLE

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in COLUMNS})
    write_atomic(sweep_dir / "results.csv", buf.getvalue())
    ended = [r["ended"] for r in rows]
    write_json(sweep_dir / "results.json", {
        "runs": len(rows), "seeds": list(seeds),
        "completed": sum(e == "completed" for e in ended),
        "nothing_reachable": sum(r.get("stop_reason") == NOTHING_REACHABLE for r in rows),
        "failed": sum(str(e).startswith("failed") for e in ended),
        "rows": rows,
    })
