"""Many seeded runs fanned out to worker processes or a Ray cluster, merged into one table.

Each run is an ordinary :func:`fleet.run.run` in its own folder under
``<out>/<sweep-id>/runs/``; the sweep folder gets its table (:mod:`fleet.sweep_table`) with
one row per run, in seed order whatever order the workers finished in. Runs are recorded
only on request (a recording per run is large). The table is written when the sweep
starts (every seed ``interrupted``) and again when it stops, even early (Ctrl-C, a lost
cluster): the runs that finished keep their rows and the others say ``interrupted``; after
a kill that left no time to write it, :func:`resume_sweep` finds the finished runs in their
folders. Where the runs execute is the backend's business: local worker
processes (:class:`LocalBackend`) or Ray tasks (:class:`fleet.sweep_ray.RayBackend`); the
folder they leave is the same.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import gc
import json
import multiprocessing
import os
import shutil
from collections.abc import Callable, Sequence
from concurrent.futures.process import BrokenProcessPool
from contextlib import suppress
from multiprocessing import resource_tracker
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fleet.config import SWEEP_BACKENDS, OutputConfig, RunConfig, config_from_toml, config_to_toml
from fleet.run.ids import create_run_dir
from fleet.run.interrupts import interrupts_deferred
from fleet.run.outputs import crashed, write_atomic
from fleet.run.runner import one_line
from fleet.sweep_table import INTERRUPTED, LOST, result_row, resumable, stub_row, write_results
from fleet.sweep_worker import die_with, running, sigint_blocked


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


def failed_row(seed: int, why: str, *, lost: bool = False) -> dict[str, Any]:
    """The row of a run that could not give a summary: its own error, or (``lost``) the
    machinery's (a dead worker or node; ``--resume`` runs it again)."""
    return stub_row(seed, f"{LOST if lost else 'failed: '}{why}")


def run_one(config_text: str, runs_dir: str, record: bool) -> dict[str, Any]:
    """Worker body: rebuild the config from TOML (plain text pickles everywhere), run it
    into ``<runs_dir>/s<seed>/`` and return its table row."""
    from fleet.run import run

    config = config_from_toml(config_text, source="sweep")
    try:
        with running():
            result = run(config, OutputConfig(out_dir=Path(runs_dir), run_id=f"s{config.seed}",
                                              no_record=not record, progress=False))
    except ValueError as exc:
        return failed_row(config.seed, str(exc))
    return result_row(result.summary)


def check_jobs(jobs: int | None) -> int | None:
    """``jobs`` itself, or ValueError unless it is None or an integer >= 1."""
    if jobs is not None and (not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    return jobs


#: ``emit(seed, row)``: how a backend hands over each finished run.
Emit = Callable[[int, dict[str, Any]], None]


class LocalBackend:
    """Runs on ``jobs`` local worker processes (spawned), or in this process when 1.

    Leaving the backend (``with``) after a sweep that ended also stops the resource
    tracker process that :mod:`multiprocessing` starts beside spawned workers, when the
    sweep started it: it otherwise outlived a finished sweep for a moment, a child without
    a task. (A stopped sweep leaves it: it ends with the process.)
    """

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = check_jobs(1 if jobs is None else jobs)
        self._started_tracker = False

    def __enter__(self) -> LocalBackend:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        # Only after a sweep that ended and whose workers are all gone: the tracker ends
        # when every process holding its pipe has, and waiting for it while a worker
        # lives (an interrupted sweep) would wait for ever.
        tracker = getattr(resource_tracker, "_resource_tracker", None)
        stop = getattr(tracker, "_stop", None)
        if self._started_tracker and stop is not None and exc_type is None:
            gc.collect()  # the pool's semaphores unregister first, or the tracker warns
            if not multiprocessing.active_children():
                with suppress(Exception):
                    stop()
        return None

    def run(self, texts: dict[int, str], runs_dir: Path, record: bool, emit: Emit) -> None:
        """Run every config text (by seed), calling ``emit`` as each finishes."""
        if self.jobs == 1 or len(texts) == 1:
            for s, text in texts.items():
                emit(s, run_one(text, str(runs_dir), record))
            return
        ctx = multiprocessing.get_context("spawn")
        tracker = getattr(resource_tracker, "_resource_tracker", None)
        self._started_tracker |= getattr(tracker, "_fd", 0) is None
        # workers die with this process (fleet.sweep_worker), whatever they are doing
        pool = cf.ProcessPoolExecutor(max_workers=min(self.jobs, len(texts)), mp_context=ctx,
                                      initializer=die_with, initargs=(os.getpid(),))
        with sigint_blocked():  # the workers it spawns start with Ctrl-C held back
            futures = {pool.submit(run_one, text, str(runs_dir), record): s for s, text in texts.items()}

        def take(fut: cf.Future) -> None:
            s = futures.pop(fut)
            try:
                row = fut.result()
            except BrokenProcessPool as exc:  # a worker died: this run was lost with it
                row = failed_row(s, one_line(exc), lost=True)
            except Exception as exc:
                row = failed_row(s, one_line(exc))
            emit(s, row)

        try:
            for fut in cf.as_completed(list(futures)):
                take(fut)
        finally:  # on an interrupt: runs not yet started never start, finished ones count
            pool.shutdown(wait=True, cancel_futures=True)
            # Only runs that gave a row (a worker the interrupt broke leaves its seed
            # 'interrupted'); we are unwinding already, so a progress callback that
            # raises again does not stop the others being kept.
            for fut in [f for f in futures if f.done() and not f.cancelled() and f.exception() is None]:
                with suppress(Exception, KeyboardInterrupt):
                    take(fut)


def make_backend(name: str, jobs: int | None = None, address: str | None = None) -> Any:
    """The backend called ``name``; ValueError for an unknown one, for an ``address``
    without Ray, or for Ray when it is not installed (before any folder is made)."""
    if name == "local":
        if address is not None:
            raise ValueError("an address is for the ray backend (--backend ray --address ...)")
        return LocalBackend(jobs)
    if name == "ray":
        from fleet.sweep_ray import RayBackend

        return RayBackend(jobs, address)
    raise ValueError(f"backend must be one of {', '.join(SWEEP_BACKENDS)}, got {name!r}")


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its folder and one row per run, in seed order."""

    sweep_dir: Path
    rows: list[dict[str, Any]]
    crashed: tuple[int, ...] = ()
    """Seeds that ``--resume`` found with a run folder but no summary (killed outright) and
    ran again."""

    @property
    def csv_path(self) -> Path:
        return self.sweep_dir / "results.csv"

    @property
    def json_path(self) -> Path:
        return self.sweep_dir / "results.json"

    @property
    def parquet_path(self) -> Path:
        return self.sweep_dir / "results.parquet"

    def column(self, name: str) -> list[Any]:
        return [r.get(name) for r in self.rows]


def run_sweep(base: RunConfig, seeds: Sequence[int], *, jobs: int | None = None,
              out_dir: Path = Path("logs"), sweep_id: str | None = None,
              record: bool = False,
              on_result: Callable[[dict[str, Any]], None] | None = None,
              backend: str = "local", address: str | None = None) -> SweepResult:
    """Run ``base`` once per seed and merge the results.

    Parameters
    ----------
    base : RunConfig
        Every run uses it with its own ``seed``. A world given as a file is pinned to its
        absolute path (with Ray, every node must see the file at that path).
    jobs : int, optional
        Runs at once: local worker processes (default 1, in this process with no pool),
        or with Ray the tasks in flight (default: the cluster's CPUs when the sweep
        starts - give it on an autoscaling cluster; a local Ray instance gets ``jobs``
        CPUs).
    on_result : callable, optional
        Called with each row as runs finish (for progress display).
    backend : {"local", "ray"}
        Where the runs execute (:data:`fleet.config.SWEEP_BACKENDS`).
    address : str, optional
        The Ray cluster to join (``"auto"``, ``"host:6379"``, ``"ray://host:10001"``);
        None starts a local Ray instance for the sweep.

    Raises
    ------
    ValueError
        For a bad world, seed list, ``jobs`` or backend, before any run starts.
    KeyboardInterrupt
        Re-raised after the table (:mod:`fleet.sweep_table`) has been written with the
        rows of the runs that finished (the others ``interrupted``).
    """
    seeds = list(seeds)
    if not seeds:
        raise ValueError("a sweep needs at least one seed")
    executor = make_backend(backend, jobs, address)
    from fleet.run.runner import pin_world_file, resolve_world

    world = resolve_world(base.world)  # a bad world fails once, here, not in every worker
    base = pin_world_file(base, world)
    texts = {s: config_to_toml(base.replace(seed=s)) for s in seeds}
    if sweep_id is not None:
        existing = Path(out_dir) / sweep_id
        if any((existing / f).exists() for f in ("config.toml", "results.json")):
            raise ValueError(f"sweep folder {existing} already holds a sweep: choose another "
                             f"--sweep-id, or finish that one with --resume {existing}")
    with executor:  # Ray connects (or starts) here: an unreachable cluster makes no folder
        name = sweep_id or f"sweep-{world.name}"
        sweep_dir = create_run_dir(out_dir, sweep_id, name, seeds[0])
        (sweep_dir / "runs").mkdir(exist_ok=True)
        write_atomic(sweep_dir / "config.toml", config_to_toml(
            base, comment=f"sweep base config; seeds {seeds[0]}..{seeds[-1]} ({len(seeds)} runs)"))
        return _execute(executor, texts, sweep_dir, seeds, {}, record, on_result)


def resume_sweep(sweep_dir: Path, *, jobs: int | None = None,
                 on_result: Callable[[dict[str, Any]], None] | None = None,
                 backend: str = "local", address: str | None = None) -> SweepResult:
    """Finish a stopped sweep in its own folder: run again, with the sweep's
    ``config.toml`` and recording choice, the seeds whose rows say ``interrupted`` or
    ``lost: ...`` (their half-written run folders are replaced); rows of runs that ended
    (completed, capped or failed) stay as they are. A seed whose row says ``interrupted``
    or ``lost`` but whose run folder holds the summary of a run that ended (the sweep was
    killed before its table caught up - the table lists every seed as ``interrupted``
    from the start - or the worker died after the summary was written) gets its row from
    that summary and is not run again. A run's summary is its folder's last file written
    (:func:`fleet.run.run`; :func:`fleet.sweep_ray.unpack_run`), so a summary that ended
    means a whole folder. The other parameters are those of :func:`run_sweep`.

    Raises
    ------
    ValueError
        When the folder holds no sweep (its ``config.toml`` or ``results.json`` missing
        or malformed, naming the file), or for a bad ``jobs``, backend or world.
    """
    sweep_dir = Path(sweep_dir)
    base = config_from_toml(_read_text(sweep_dir / "config.toml"), source=str(sweep_dir / "config.toml"))
    seeds, rows, record = read_results(sweep_dir)
    executor = make_backend(backend, jobs, address)
    open_seeds = [s for s in seeds if resumable(rows[s])]
    recovered = {s: row for s in open_seeds
                 if (row := finished_row(sweep_dir / "runs" / f"s{s}", s)) is not None}
    todo = [s for s in open_seeds if s not in recovered]
    crashed_seeds = tuple(s for s in todo if crashed(sweep_dir / "runs" / f"s{s}"))
    rows.update(recovered)
    if not todo:
        if recovered:
            with interrupts_deferred():
                write_results(sweep_dir, [rows[s] for s in seeds], seeds, record)
        return SweepResult(sweep_dir, [rows[s] for s in seeds])
    from fleet.run import resolve_world

    resolve_world(base.world)  # a world file moved since: one error, before any run
    texts = {s: config_to_toml(base.replace(seed=s)) for s in todo}
    with executor:
        for s in todo:
            del rows[s]
            shutil.rmtree(sweep_dir / "runs" / f"s{s}", ignore_errors=True)
        result = _execute(executor, texts, sweep_dir, seeds, rows, record, on_result)
    return dataclasses.replace(result, crashed=crashed_seeds)


def finished_row(run_dir: Path, seed: int) -> dict[str, Any] | None:
    """The table row of the run in ``run_dir`` when its ``summary.json`` is that of seed
    ``seed`` and says it ended (anything but ``interrupted``); None otherwise."""
    try:
        summary = json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))
        if summary.get("seed") != seed or summary.get("ended") in (None, INTERRUPTED):
            return None
        return result_row(summary)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError):
        return None


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file (is {path.parent} a sweep folder?)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read: {exc}") from None


def read_results(sweep_dir: Path) -> tuple[list[int], dict[int, dict[str, Any]], bool]:
    """The seeds, the rows (by seed) and whether runs are recorded, from
    ``sweep_dir/results.json``; ValueError naming the file when it is not a sweep's table."""
    path = Path(sweep_dir) / "results.json"
    try:
        data = json.loads(_read_text(path))
        seeds = [int(s) for s in data["seeds"]]
        rows = {int(r["seed"]): r for r in data["rows"]}
        record = bool(data.get("record", False))
        ok = sorted(rows) == sorted(seeds) and all(isinstance(r.get("ended"), str) for r in rows.values())
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, ValueError) and str(exc).startswith(str(path)):
            raise
        raise ValueError(f"{path}: not a sweep's results table ({one_line(exc)})") from None
    if not ok:
        raise ValueError(f"{path}: not a sweep's results table (its rows do not match its seeds)")
    return seeds, rows, record


def _execute(executor: Any, texts: dict[int, str], sweep_dir: Path, seeds: list[int],
             rows: dict[int, dict[str, Any]], record: bool,
             on_result: Callable[[dict[str, Any]], None] | None) -> SweepResult:
    """Run ``texts`` on ``executor`` into ``sweep_dir/runs``; write the table of
    ``seeds`` from ``rows`` (updated in place) whatever happens."""

    def emit(seed: int, row: dict[str, Any]) -> None:
        rows[seed] = row
        if on_result:
            on_result(row)

    pending = {s: stub_row(s, INTERRUPTED) for s in texts}
    with interrupts_deferred():  # every seed listed before any runs: a killed sweep resumes
        write_results(sweep_dir, [rows.get(s) or pending[s] for s in seeds], seeds, record)
    try:
        executor.run(texts, sweep_dir / "runs", record, emit)
    finally:
        for s in texts:  # the runs that did not finish
            rows.setdefault(s, pending[s])
        ordered = [rows[s] for s in seeds]
        with interrupts_deferred():  # a second Ctrl-C waits for the table
            write_results(sweep_dir, ordered, seeds, record)
    return SweepResult(sweep_dir, ordered)
