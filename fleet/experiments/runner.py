"""Running experiments: one (``fleet reproduce NAME``) or all of them (``fleet reproduce all``).

Each experiment gets its own folder with ``report.json``, ``report.md`` (the markdown table
the command prints) and its PNG figures; ``all`` puts one such folder per experiment under
``reproduce-all-.../`` beside an ``index.json``, and with a docs folder writes
``RESULTS.md`` there (:mod:`fleet.experiments.results_md`). One sweep backend serves every
experiment of a call (a Ray instance is started once).
"""

from __future__ import annotations

import datetime as _dt
import logging
import subprocess
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from fleet.experiments.base import Context, Experiment
from fleet.experiments.tables import report_markdown

log = logging.getLogger(__name__)


def made_from() -> str:
    """The commit of the sources that run (``<sha>``, ``+ local changes`` when the tree
    differs from it), or the package version outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        sha = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        from fleet.run.summary import fleet_version

        return f"horizon-fleet {fleet_version()} (no git checkout)"
    return sha + (" + local changes" if dirty else "")


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def check_options(runs: int, jobs: int | None, seed: int) -> None:
    for name, v, low in (("runs", runs, 1), ("seed", seed, 0)):
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")


def run_experiment(exp: Experiment, ctx: Context, *, jobs: int, backend: str,
                   stamp: str) -> dict[str, Any]:
    """Run ``exp`` in ``ctx`` and write its ``report.json`` and ``report.md``; an
    experiment that raises (other than by an interrupt) gives a report saying so, with
    no claims, so that ``all`` goes on."""
    from fleet.run.outputs import write_atomic, write_json

    t0 = time.monotonic()
    before = ctx.runs_done
    report: dict[str, Any] = {"experiment": exp.name, "title": exp.title, "explores": exp.explores,
                              "runs": ctx.runs, "seed": ctx.seed, "jobs": jobs, "backend": backend,
                              "made_from": stamp}
    try:
        body = exp.func(ctx)
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # one broken experiment must not hide the others' results
        log.error("experiment %s failed: %s", exp.name, exc)
        body = {"claims": [], "figures": [], "details": {},
                "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc(limit=8)}
    report.update(body)
    report["run_count"] = ctx.runs_done - before
    report["wall_time_s"] = round(time.monotonic() - t0, 1)
    write_json(ctx.out_dir / "report.json", report)
    write_atomic(ctx.out_dir / "report.md", report_markdown(report))
    return report


def reproduce(names: Sequence[str], out_dir: Path = Path("logs"), *, runs: int = 20,
              jobs: int | None = 1, seed: int = 0, record: bool = False, backend: str = "local",
              address: str | None = None, options: dict[str, Any] | None = None,
              docs_dir: Path | None = None, command: str = "fleet reproduce",
              on_run: Callable[[dict[str, Any]], None] | None = None,
              on_experiment: Callable[[str, dict[str, Any]], None] | None = None,
              ) -> tuple[Path, list[dict[str, Any]]]:
    """Run the experiments ``names`` (in order) and return the folder and their reports.

    One name writes ``<out_dir>/reproduce-<name>-s<seed>-<time>/``; several (``all``)
    write ``<out_dir>/reproduce-all-.../<name>/`` each, and ``index.json``. With
    ``docs_dir``, also ``docs_dir/RESULTS.md`` and its figures.

    Raises
    ------
    ValueError
        For an unknown experiment or bad numbers, before anything runs.
    """
    from fleet.experiments.registry import EXPERIMENTS
    from fleet.run.ids import create_run_dir
    from fleet.run.outputs import write_json
    from fleet.sweep import make_backend

    names = [names] if isinstance(names, str) else list(names)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown or not names:
        raise ValueError(f"unknown experiment {unknown[0] if unknown else ''!r}; known: "
                         f"{', '.join(EXPERIMENTS)} or all")
    check_options(runs, jobs, seed)
    executor = make_backend(backend, jobs, address)
    stamp = made_from()
    reports, folders = [], []
    with executor:
        label = names[0] if len(names) == 1 else "all"
        top = create_run_dir(Path(out_dir), None, f"reproduce-{label}", seed)
        for name in names:
            folder = top if len(names) == 1 else top / name
            folder.mkdir(parents=True, exist_ok=True)
            ctx = Context(folder, runs=runs, seed=seed, backend=executor, record=record,
                          options=dict(options or {}), on_run=on_run)
            report = run_experiment(EXPERIMENTS[name], ctx, jobs=jobs or 1, backend=backend, stamp=stamp)
            reports.append(report)
            folders.append(folder)
            if on_experiment is not None:
                on_experiment(name, report)
    if len(names) > 1:
        write_json(top / "index.json", {"made_from": stamp, "date": utc_now(), "command": command,
                                        "experiments": [r["experiment"] for r in reports]})
    if docs_dir is not None:
        from fleet.experiments.results_md import write_results

        write_results(reports, folders, Path(docs_dir), made_from=stamp, date=utc_now(), command=command)
    return top, reports
