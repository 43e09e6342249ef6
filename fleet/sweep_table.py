"""The table of a sweep: one row per run, written as ``results.csv``, ``results.json``
and ``results.parquet`` in the sweep folder.

The Parquet file has a fixed schema (:data:`SCHEMA`), whatever the rows hold: a column with
no value in any row (coverage when every run failed) is still typed, so that the tables of
many sweeps concatenate. Each file is written to a temporary name and renamed into place.
"""

from __future__ import annotations

import csv
import io
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from fleet.run.outputs import write_atomic, write_json

#: The columns in order, with their Parquet types (all nullable: the row of a failed or
#: interrupted run has only the first three).
SCHEMA = pa.schema([
    ("seed", pa.int64()), ("run_id", pa.string()), ("ended", pa.string()),
    ("stop_reason", pa.string()), ("left_open", pa.int64()), ("robots", pa.int64()),
    ("steps_total", pa.int64()), ("steps_max", pa.int64()), ("path_length_m", pa.float64()),
    ("boundary_coverage", pa.float64()), ("reachable_coverage", pa.float64()), ("free_iou", pa.float64()),
    ("map_mean_error_m", pa.float64()), ("sim_time_s", pa.float64()), ("wall_time_s", pa.float64()),
])
#: Columns of the three files, in order.
COLUMNS = tuple(SCHEMA.names)

#: ``ended`` of a seed whose run did not finish because the sweep stopped first.
INTERRUPTED = "interrupted"
#: Start of ``ended`` for a run lost to the machinery, not to its own error: its worker
#: process or node died, or its result was lost. ``--resume`` runs these again too.
LOST = "lost: "


def stub_row(seed: int, ended: str) -> dict[str, Any]:
    """The row of a run that gave no summary (not run yet, interrupted, failed or lost)."""
    return {"seed": seed, "run_id": f"s{seed}", "ended": ended}


def resumable(row: dict[str, Any]) -> bool:
    """Whether ``--resume`` runs this row's seed again (interrupted or lost)."""
    ended = str(row.get("ended", ""))
    return ended == INTERRUPTED or ended.startswith(LOST)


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
        "reachable_coverage": (summary.get("coverage") or {}).get("reachable"),
        "free_iou": me.get("free_iou"),
        "map_mean_error_m": me.get("mean_m"),
        "sim_time_s": summary["sim_time_s"],
        "wall_time_s": summary["wall_time_s"],
    }


def write_results(sweep_dir: Path, rows: list[dict[str, Any]], seeds: Sequence[int], record: bool) -> None:
    """Write the three files of ``rows`` (in the order of ``seeds``) into ``sweep_dir``;
    the JSON file also holds the seeds, whether runs are recorded, and the counts of each
    way a run ended."""
    from fleet.run.ends import is_ok
    from planning.work_left import UNREACHABLE

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in COLUMNS})
    write_atomic(sweep_dir / "results.csv", buf.getvalue())
    write_parquet(sweep_dir / "results.parquet", rows)
    ended = [r["ended"] for r in rows]
    write_json(sweep_dir / "results.json", {
        "runs": len(rows), "seeds": list(seeds), "record": bool(record),
        "completed": sum(is_ok(e) for e in ended),
        "ends": dict(sorted(Counter(str(e) for e in ended).items())),
        "unreachable": sum(r.get("stop_reason") == UNREACHABLE for r in rows),
        "failed": sum(str(e).startswith("failed") for e in ended),
        "interrupted": sum(e == INTERRUPTED for e in ended),
        "lost": sum(str(e).startswith(LOST) for e in ended),
        "rows": rows,
    })


def write_parquet(path: Path, rows: list[dict[str, Any]]) -> None:
    """``rows`` as a Parquet table of :data:`SCHEMA`, written atomically."""
    table = pa.Table.from_pylist([{k: row.get(k) for k in COLUMNS} for row in rows], schema=SCHEMA)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    write_atomic(path, sink.getvalue().to_pybytes())
