"""``run(config) -> RunResult``: one headless run from a config to its files.

Order of work: load and check the world (user mistakes raise ``ValueError`` before any file
is written), create the run folder and write ``config.toml``, build the scene, robots and
planner, and drive them through vehicles, a simulated link and a station
(:mod:`fleet.run.fleet_loop`): the planner commands the robots only over MAVLink. In a
``finally`` it writes ``summary.json`` and closes the telemetry log, the recording and the
scene, so that a failed or interrupted run still says how it ended.
"""

from __future__ import annotations

import datetime as _dt
import logging
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import worlds
from fleet.config import (Motion, OutputConfig, PlannerKind, PluginRef, RunConfig,
                          config_to_toml)
from fleet.progress import RunProgress
from fleet.tlog import TlogWriter
from fleet.run.bodies import add_bodies, body_plan, fit_world, lidar_config
from fleet.run.build import build_vehicles, collisions, make_scene, watch_contacts
from fleet.run.ends import is_ok
from fleet.run.files import RunFiles
from fleet.run.ids import create_run_dir
from fleet.run.interrupts import interrupts_deferred
from fleet.run.fleet_loop import FleetLoop, link_config, link_statistics
from fleet.run.kernel_warm import warm_kernels
from fleet.run.kinematic_loop import KinematicFleetLoop
from fleet.run.observed import ObservedPlanner
from fleet.run.outputs import write_atomic, write_json
from fleet.run.placement import start_poses
from fleet.run.planners import make_planner, visibility_config
from fleet.run.recorder import open_recorder
from fleet.run.seeds import RunRandom
from fleet.run.state import RobotRecord, RunState
from fleet.run.summary import build_summary

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunResult(RunFiles):
    """What a finished run left behind.

    Attributes
    ----------
    run_id : str
    run_dir : Path
    ended : str
        How the run ended (:mod:`fleet.run.ends`): ``"finished"``, ``"unreachable"``,
        ``"step_cap"``, ``"time_cap"``, ... , ``"failed: <reason>"`` or ``"interrupted"``.
    summary : dict
        The content of ``summary.json``.
    recording : Path or None
        The recording file, if one was written.
    explored_map : planning.ExploredMap or None
        The planner's map at the end (in memory only; for post-processing).
    error : Exception or None
        What ended a ``failed`` run (without its traceback), e.g. a
        :class:`fleet.run.plugins.PlannerPluginError`.
    """

    run_id: str
    run_dir: Path
    ended: str
    summary: dict[str, Any]
    recording: Path | None
    explored_map: Any = field(default=None, repr=False, compare=False)
    error: BaseException | None = field(default=None, repr=False, compare=False)


def resolve_world(ref: str) -> worlds.World:
    """Load a world by library name, path or ``fig5@<seed>`` (:func:`worlds.load_world`);
    every problem is a one-line ValueError."""
    try:
        return worlds.load_world(ref)
    except FileNotFoundError as exc:
        raise ValueError(f"world {ref!r}: no such library world or file ({exc})") from None


def check_planner_fits(config: RunConfig, world: worlds.World) -> None:
    """Refuse, before anything runs, a planner the world cannot serve."""
    if config.planner is PlannerKind.TARGET and world.target is None:
        raise ValueError(f"world {world.name!r} has no target; --planner target needs one")
    if isinstance(config.planner, PluginRef):
        from fleet.run.plugins import load_planner_class

        load_planner_class(config.planner)  # a plug-in that cannot be found: one line, now


def resolve_robots(config: RunConfig, world: worlds.World) -> int:
    return config.robots if config.robots is not None else max(1, len(world.starts))


def pin_world_file(config: RunConfig, world: worlds.World) -> RunConfig:
    """Pin a file world to its absolute path, so the config reruns from any folder (and a
    sweep's workers find it whatever their working folder)."""
    if world.source is not None and Path(config.world).exists():
        return config.replace(world=str(Path(config.world).resolve()))
    return config


def one_line(exc: BaseException) -> str:
    """``Type: first line of the message``, for a summary or a table row."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def run(config: RunConfig, output: OutputConfig | None = None, *,
        planner_factory: Any = None) -> RunResult:
    """Carry out one run and write its folder; see the module docstring.

    ``planner_factory``, when given, builds the planner instead of ``config.planner``
    (which then only names it in the summary), with the arguments of
    :func:`fleet.run.planners.make_planner`; the Gymnasium environment (:mod:`fleet.gym`)
    puts its agent in the loop this way.

    Raises
    ------
    ValueError
        For user mistakes found before the run starts (unknown world, malformed world
        file, a robot count the world has no room for, an existing ``run_id``).
    KeyboardInterrupt
        Re-raised after the summary (``ended = "interrupted"``) has been written.
    """
    output = output or OutputConfig()
    world = resolve_world(config.world)
    plan = body_plan(config, world)
    world = fit_world(world, plan)
    n = resolve_robots(config, world)
    if planner_factory is None:
        check_planner_fits(config, world)
    signing = signing_config(config)
    rnd = RunRandom.from_seed(config.seed)

    import sim  # the scene is built only once the inputs are known to be good

    lidar_cfg = lidar_config(plan, config.lidar.value)
    footprint = plan.tank if plan.visible else plan.buffer_m  # what the recording draws
    # a tank's start keeps its footprint clear (the scene's test), a point its buffer
    poses = start_poses(world, n, plan.footprint_radius_m if plan.visible else plan.buffer_m,
                        rnd.placement, body=plan.tank if plan.visible else None)

    started = _dt.datetime.now(_dt.timezone.utc)
    wall0 = time.monotonic()
    run_dir = create_run_dir(output.out_dir, output.run_id, world.name, config.seed)
    run_id = run_dir.name
    resolved = pin_world_file(config.replace(robots=n), world)
    write_atomic(run_dir / "config.toml", config_to_toml(
        resolved, comment=f"fleet run {run_id}\nrerun with: fleet run --config <this file>"))
    files = {"config": "config.toml", "summary": "summary.json"}

    state = RunState(
        robots=[RobotRecord(i, np.array([p.x, p.y, p.yaw], dtype=float))
                for i, p in enumerate(poses)],
        max_range_m=float(getattr(lidar_cfg, "max_range_m", math.inf)),
    )
    record_path = None if output.no_record else (output.record or run_dir / "recording.rrd")
    recorder: Any = None
    scene: Any = None
    link: Any = None
    station: Any = None
    tlog: Any = None
    progress = RunProgress(f"fleet run {run_id}", enabled=output.progress)
    interrupted = False
    failure: BaseException | None = None
    file_errors: list[OSError] = []
    try:
        recorder, written = open_recorder(
            record_path, world, spawn=output.spawn, connect=output.connect,
            lidar_decimation=output.lidar_decimation, n_robots=n)
    except ValueError:
        shutil.rmtree(run_dir, ignore_errors=True)  # nothing ran: leave no half folder
        raise
    if written is not None:
        files["recording"] = str(written if written.parent != run_dir else written.name)
    try:
        vis_cfg = visibility_config(config, world, lidar_cfg)
        warm_kernels(config, vis_cfg, lidar_cfg)  # after an install: compiled on both cores
        scene = make_scene(config, world)
        tanks = add_bodies(scene, poses, plan)
        watch_contacts(scene, config)
        lidars = [sim.Lidar(t, lidar_cfg) for t in tanks]
        planner = (planner_factory or make_planner)(config, world, n, plan, rnd.planner, vis_cfg)
        state.planner = planner
        state.event(f"start: {n} robot(s) in {world.name}", recorder=recorder)
        tlog = TlogWriter(run_dir / "telemetry.tlog", epoch_s=started.timestamp())
        files["telemetry"] = "telemetry.tlog"
        driver, link, station = _build_fleet(config, world, scene, tanks, lidars, planner,
                                             state, recorder, rnd, progress, footprint, tlog, signing)
        state.ended = driver.run()
    except KeyboardInterrupt:
        state.ended = "interrupted"
        interrupted = True
    except Exception as exc:
        log.info("run %s failed", run_id, exc_info=True)  # the traceback with -v
        state.ended = f"failed: {one_line(exc)}"
        failure = exc.with_traceback(None)
        note_file_error(exc, file_errors)
    finally:
        summary: dict[str, Any] = {"run_id": run_id, "ended": state.ended}
        try:
            with interrupts_deferred():  # a Ctrl-C now waits until the summary is written
                progress.close()
                if link is not None:
                    try:
                        state.link = link_statistics(link, station)
                    except Exception:  # statistics must not mask how the run ended
                        log.exception("link statistics failed")
                if tlog is not None:
                    try:
                        tlog.close()
                    except OSError as exc:
                        if not note_file_error(exc, file_errors):
                            raise
                if scene is not None:
                    state.sim_time_s = float(scene.time_s)
                state.event(f"run ended: {state.ended}", "INFO" if is_ok(state.ended)
                            else "ERROR", recorder)
                try:
                    summary = build_summary(
                        config.replace(robots=n), world, state, run_id=run_id, run_dir=str(run_dir),
                        wall_time_s=time.monotonic() - wall0, started_utc=started.isoformat(
                            timespec="seconds"), files=files)
                    summary["collisions"] = collisions(scene)
                except Exception as exc:  # still say how the run ended
                    log.exception("building the summary failed")
                    summary["summary_error"] = one_line(exc)
                # The summary is the folder's last file: one that says the run ended means
                # a whole folder (what a sweep's --resume relies on).
                _close_quietly(recorder, state, summary, file_errors)
                recorder = None
                try:
                    write_json(run_dir / "summary.json", summary)
                except OSError as exc:
                    if not note_file_error(exc, file_errors):
                        raise
        finally:
            _close_quietly(recorder, state, summary, file_errors)  # if the block above did not
            if scene is not None:
                try:
                    scene.close()
                except Exception:  # pragma: no cover - closing must not mask the result
                    log.exception("closing the scene failed")
    if interrupted:
        raise KeyboardInterrupt
    if file_errors:  # a file of the run could not be written (a full disk): say which
        raise file_errors[0]
    rec_file = None
    if "recording" in files:
        rec_file = Path(files["recording"])
        rec_file = rec_file if rec_file.is_absolute() or rec_file.parent != Path(".") \
            else run_dir / rec_file
    emap = getattr(state.planner, "explored_map", None)
    return RunResult(run_id, run_dir, state.ended, summary, rec_file, emap, failure)


def signing_config(config: RunConfig) -> Any:
    """The run's MAVLink signing setup from ``config.signing_key``, or None (unsigned).

    Loaded before anything is built, so that a missing, short or world-readable key file is
    a one-line error and not a half-made run folder.
    """
    if config.signing_key is None:
        return None
    from fleet.signing import SigningConfig

    try:
        return SigningConfig.from_file(config.signing_key)
    except OSError as exc:
        raise ValueError(f"signing key {config.signing_key}: {exc.strerror or exc}") from None


def _build_fleet(config: RunConfig, world: worlds.World, scene: Any, tanks: list[Any],
                 lidars: list[Any], planner: Any, state: RunState, recorder: Any,
                 rnd: RunRandom, progress: Any, footprint: Any, tlog: Any,
                 signing: Any = None) -> tuple[Any, Any, Any]:
    """Bodies, vehicles, the simulated link and the station around ``planner``."""
    import sim
    from fleet import metrics
    from fleet.link import SimLink
    from fleet.recording.null import NullRecorder
    from fleet.station import Station, StationConfig

    link = SimLink(link_config(config.link), rnd.link)
    fleet = sim.KinematicFleet(scene, tanks) if config.motion is Motion.KINEMATIC else None
    bodies, vehicles = build_vehicles(config, world, tanks, lidars,
                                      [link.vehicle_end(i + 1) for i in range(len(tanks))],
                                      signing, fleet)
    coverage = None if isinstance(recorder, NullRecorder) else metrics.CoverageTracker(world)
    observed = ObservedPlanner(planner, state, recorder, config.max_steps, coverage)
    station = Station(observed, link.station_end(), StationConfig(n_robots=len(tanks), signing=signing), tlog=tlog)
    parts = (config, scene, tanks, lidars, bodies, vehicles, link, station, observed, state,
             recorder, rnd.lidar)
    loop = (FleetLoop(*parts, progress=progress, footprint=footprint) if fleet is None else
            KinematicFleetLoop(*parts, progress=progress, footprint=footprint, fleet=fleet))
    return loop, link, station


def note_file_error(exc: BaseException, seen: list[OSError]) -> bool:
    """Note ``exc`` in ``seen`` when it is an error writing one of the run's files (it
    names the file: a full disk, a file that may not grow); the run raises the first once
    its files are finalised, so that the command line says which file could not be written."""
    if isinstance(exc, OSError) and exc.filename:
        seen.append(exc)
        return True
    return False


def _close_quietly(recorder: Any, state: RunState, summary: dict[str, Any],
                   file_errors: list[OSError]) -> None:
    if recorder is None:
        return
    try:
        cov = summary.get("coverage", {}).get("boundary")
        scalars = {"steps_total": float(state.total_steps)}
        if cov is not None:
            scalars["boundary_coverage"] = float(cov)
        recorder.log_metrics(state.sim_time_s, **scalars)
    except Exception:
        log.exception("logging the final metrics failed")
    finally:
        try:
            recorder.close()
        except Exception as exc:
            if not note_file_error(exc, file_errors):
                log.exception("closing the recording failed")
