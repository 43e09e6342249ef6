"""The public Python API of horizon-fleet: runs, results, worlds, sweeps and plug-ins.

Everything a user needs is here (and re-exported by :mod:`fleet`, except :func:`run` and
:func:`sweep`, whose names the testbed's modules :mod:`fleet.run` and :mod:`fleet.sweep`
take); the other modules are the testbed's own and may change. ``docs/API.md`` shows each in a runnable example.

===========================  ====================================================================
name                         what it is
===========================  ====================================================================
:class:`RunConfig`           every input of a run (world, robots, planner, sensor, link, caps,
                             seed), validated; :func:`load_config` reads a ``config.toml``
:func:`run`                  one run into its folder; returns a :class:`Result`
:class:`Result`              the summary's fields, typed; :func:`load_result` reads a run folder
:func:`open_world`           a world of the library, a world file or ``fig5@<seed>``;
                             :func:`world_names` lists the library
:func:`sweep`                one configuration over many seeds; :func:`resume_sweep`
:class:`Planner`             the protocol a planner plug-in meets; :class:`PlannerSetup` is what
                             it is built with, :class:`PlannerPluginError` what its violations
                             raise
===========================  ====================================================================
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleet.config import (
    PLANNER_ENTRY_POINT_GROUP,
    Body,
    LidarPreset,
    LinkFaults,
    Mode,
    Motion,
    OutputConfig,
    Perception,
    PlannerKind,
    PluginRef,
    Policy,
    RunConfig,
    SceneKind,
    Stop,
    load_config,
)
from fleet.run.plugins import PlannerPluginError, PlannerSetup
from fleet.run.files import RunFiles
from planning.protocol import Planner


@dataclass(frozen=True)
class Result(RunFiles):
    """A finished run: the fields of its ``summary.json``, typed.

    Two results compare equal when the runs did the same (their folders, ids and wall
    times aside): a run repeated from its ``config.toml`` gives an equal result. ``ok``,
    ``config_path`` and ``summary_path`` as for every run result.

    Attributes
    ----------
    run_id : str
    run_dir : Path
        The run's folder (``summary.json``, ``config.toml``, ``telemetry.tlog``, and
        ``recording.rrd`` when recorded).
    ended : str
        How the run ended (:mod:`fleet.run.ends`): ``finished``, ``unreachable``,
        ``step_cap``, ``time_cap``, a plug-in's own reason, ``failed: <reason>`` or
        ``interrupted``.
    stop_reason : str or None
        The planner's ``done_reason`` (``finished``, ``unreachable``, ``step cap`` ...).
    left_open : int or None
        Horizons the planner still listed as unexplored.
    world, planner : str
        The world's name and the planner's (a built-in name or a plug-in's spec).
    seed, robots : int
    steps : tuple of int
        Vantage points per robot, the start included.
    steps_total : int
    path_length_m : tuple of float
        Distance each robot drove, metres.
    path_length_total_m : float
    boundary_coverage : float or None
        Fraction of the true obstacle boundary some vantage point saw (ground truth).
    reachable_coverage : float or None
        Fraction of it the run's body could see at all from where it can go from the
        robots' starts (:mod:`fleet.reachable`; ground truth, at least ``boundary_coverage``).
    free_iou : float or None
        Intersection over union of the mapped and the true free space.
    map_mean_error_m : float or None
        Mean distance of the reconstructed boundary from the true one, metres.
    sim_time_s, wall_time_s : float
    vantage_points : tuple of tuple of (x, y, yaw)
        Per robot, the poses it observed from (metres, radians).
    summary : dict
        ``summary.json`` itself, with every other field (link statistics, events ...).
    recording : Path or None
    explored_map : planning.ExploredMap or None
        The planner's map at the end, when the run happened in this process.
    error : Exception or None
        What ended a failed run, when it happened in this process.
    """

    run_id: str = field(compare=False)
    run_dir: Path = field(compare=False)
    ended: str
    stop_reason: str | None
    left_open: int | None
    world: str
    planner: str
    seed: int
    robots: int
    steps: tuple[int, ...]
    steps_total: int
    path_length_m: tuple[float, ...]
    path_length_total_m: float
    boundary_coverage: float | None
    reachable_coverage: float | None
    free_iou: float | None
    map_mean_error_m: float | None
    sim_time_s: float
    wall_time_s: float = field(compare=False)
    vantage_points: tuple[tuple[tuple[float, ...], ...], ...]
    summary: dict[str, Any] = field(repr=False, compare=False)
    recording: Path | None = field(default=None, compare=False)
    explored_map: Any = field(default=None, repr=False, compare=False)
    error: BaseException | None = field(default=None, repr=False, compare=False)

    @classmethod
    def from_summary(cls, summary: dict[str, Any], run_dir: str | os.PathLike | None = None,
                     **extra: Any) -> Result:
        """The result of a ``summary.json`` dict (a failed run's summary may lack fields:
        they are None or empty)."""
        steps = summary.get("steps") or {}
        path = summary.get("path_length_m") or {}
        end = summary.get("planner_end") or {}
        cov = summary.get("coverage") or {}
        err = summary.get("map_error") or {}
        return cls(
            run_id=str(summary.get("run_id", "")),
            run_dir=Path(run_dir if run_dir is not None else summary.get("run_dir", ".")),
            ended=str(summary.get("ended", "unknown")),
            stop_reason=end.get("reason"), left_open=end.get("left_open"),
            world=str(summary.get("world", "")), planner=str(summary.get("planner", "")),
            seed=int(summary.get("seed", 0)), robots=int(summary.get("robots", 0)),
            steps=tuple(steps.get("per_robot", ())), steps_total=int(steps.get("total", 0)),
            path_length_m=tuple(path.get("per_robot", ())),
            path_length_total_m=float(path.get("total", 0.0)),
            boundary_coverage=cov.get("boundary"), reachable_coverage=cov.get("reachable"),
            free_iou=err.get("free_iou"),
            map_mean_error_m=err.get("mean_m"),
            sim_time_s=float(summary.get("sim_time_s", 0.0)),
            wall_time_s=float(summary.get("wall_time_s", 0.0)),
            vantage_points=tuple(tuple(tuple(v) for v in robot)
                                 for robot in summary.get("vantage_points", ())),
            summary=summary, **extra)


def load_result(run_dir: str | os.PathLike) -> Result:
    """The :class:`Result` of the run in ``run_dir`` (its ``summary.json``).

    Raises
    ------
    ValueError
        When the folder holds no readable summary.
    """
    path = Path(run_dir) / "summary.json"
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: no readable run summary ({exc})") from None
    recording = (summary.get("files") or {}).get("recording")
    rec = None if recording is None else (
        Path(recording) if Path(recording).is_absolute() else Path(run_dir) / recording)
    return Result.from_summary(summary, run_dir, recording=rec)


def run(config: RunConfig | str | os.PathLike, *, out_dir: str | os.PathLike = "logs",
        run_id: str | None = None, record: bool | str | os.PathLike = True,
        progress: bool = False, planner: type | None = None) -> Result:
    """Carry out one run (as ``fleet run`` does) and return its :class:`Result`.

    Parameters
    ----------
    config : RunConfig, or the path of a ``config.toml``
    out_dir : path
        Parent folder of the run folder (created if needed).
    run_id : str, optional
        The run folder's name (default ``<world>-s<seed>-<time>``); refused if it holds a run.
    record : bool or path
        Write the rerun recording (into the run folder, or to this path); False: none.
    progress : bool
        A progress line on stderr.
    planner : class, optional
        A planner class (any class that meets :class:`Planner`, built as
        ``planner(n_robots, setup, rng)``) to run instead of ``config.planner``, without
        making it importable first; it is held to the protocol as plug-ins are and named
        ``module:Class`` in the summary. (A sweep needs it importable: name it in
        ``config.planner``.)

    Raises
    ------
    ValueError
        For a bad config, world or plug-in name, before anything is written.
    """
    from fleet.run import run as run_fleet

    if not isinstance(config, RunConfig):
        config = load_config(config)
    rec = record if not isinstance(record, bool) else None
    output = OutputConfig(out_dir=Path(out_dir), run_id=run_id, record=rec,
                          no_record=record is False, progress=progress)
    factory = None
    if planner is not None:
        config, factory = _with_class(config, planner)
    result = run_fleet(config, output, planner_factory=factory)
    return Result.from_summary(result.summary, result.run_dir, recording=result.recording,
                               explored_map=result.explored_map, error=result.error)


def _with_class(config: RunConfig, cls: type) -> tuple[RunConfig, Any]:
    from fleet.run.planners import plugin_setup
    from fleet.run.plugins import build_checked

    if not isinstance(cls, type):
        raise ValueError(f"planner must be a class, got {type(cls).__name__}")
    name = f"{cls.__module__}:{cls.__qualname__}"
    config = config.replace(planner=name)

    def factory(config: RunConfig, world: Any, n: int, body: Any, rng: Any,
                visibility: Any) -> Any:
        return build_checked(cls, name, plugin_setup(config, world, n, body, visibility), rng)

    return config, factory


def open_world(ref: str | os.PathLike) -> Any:
    """The :class:`worlds.World` named by ``ref``: a library name (``"fig7"``), the path
    of a world file, or ``"fig5@<seed>"`` for a generated world of the paper's Fig. 5.

    Raises
    ------
    ValueError
        One line naming the problem (``file:line: key: problem`` for a malformed file).
    """
    from fleet.run import resolve_world

    return resolve_world(str(ref))


def world_names() -> list[str]:
    """The names of the library's worlds, sorted."""
    import worlds

    return worlds.library_names()


def sweep(config: RunConfig | str | os.PathLike, seeds: Sequence[int], *, jobs: int | None = 1,
          out_dir: str | os.PathLike = "logs", sweep_id: str | None = None,
          record: bool = False, backend: str = "local", address: str | None = None) -> Any:
    """Run ``config`` once per seed (as ``fleet sweep`` does) and merge the rows.

    Returns a :class:`fleet.sweep.SweepResult`: ``rows`` (one dict per run, in ``seeds``
    order: ended, stop reason, steps, path length, coverage, map error, times),
    ``column(name)`` and the paths of ``results.csv``, ``results.json`` and
    ``results.parquet``. ``jobs`` worker processes (1: in this process), or Ray with
    ``backend="ray"``. A plug-in planner is loaded once here first, so that a wrong name
    is one error and not a failed row per seed.
    """
    from fleet.run.runner import check_planner_fits, resolve_world
    from fleet.sweep import run_sweep

    if not isinstance(config, RunConfig):
        config = load_config(config)
    check_planner_fits(config, resolve_world(config.world))
    return run_sweep(config, list(seeds), jobs=jobs, out_dir=Path(out_dir), sweep_id=sweep_id,
                     record=record, backend=backend, address=address)


def resume_sweep(sweep_dir: str | os.PathLike, *, jobs: int | None = 1,
                 backend: str = "local", address: str | None = None) -> Any:
    """Finish a stopped sweep in its folder (``fleet sweep --resume``)."""
    from fleet.sweep import resume_sweep as resume

    return resume(Path(sweep_dir), jobs=jobs, backend=backend, address=address)


__all__ = [
    "PLANNER_ENTRY_POINT_GROUP", "Body", "LidarPreset", "LinkFaults", "Mode", "Motion",
    "Perception", "PlannerKind", "PlannerPluginError", "PlannerSetup", "Planner", "PluginRef",
    "Policy",
    "Result", "RunConfig", "SceneKind", "Stop", "load_config", "load_result", "open_world",
    "resume_sweep", "run", "sweep", "world_names",
]
