"""The two halves of a run in separate processes, over a real MAVLink link.

- :func:`serve_vehicles`: only the simulated robots (scene, bodies, vehicles) behind one real
  link (``udpout:host:port``, ``tcpin:...``, a serial port); no planner.
- :func:`run_station`: only the station and its planner against external vehicles (these,
  or real robots, or ArduPilot Rover SITL). A world, when given, supplies the arena bounds
  and the ground truth for the summary's metrics; nothing of it reaches the planner.

With a real link both loops pace themselves to the wall clock (``speed`` times real time,
the same on both sides, since timeouts and the failsafe are measured in each side's own
sim time).
"""

from __future__ import annotations

import datetime as _dt
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

import worlds
from fleet.config import OutputConfig, RunConfig, config_to_toml
from fleet.run.fleet_loop import COMMS_RATE_HZ, forward_station_events, link_statistics
from fleet.run.ids import create_run_dir
from fleet.run.interrupts import interrupts_deferred
from fleet.run.observed import ObservedPlanner
from fleet.run.outputs import write_atomic, write_json
from fleet.run.placement import start_poses
from fleet.run.planners import make_planner, visibility_config
from fleet.run.kernel_warm import warm_station_kernels
from fleet.run.recorder import open_recorder
from fleet.run.runner import (RunResult, build_vehicles, check_planner_fits, collisions,
                              note_file_error, one_line, resolve_robots, signing_config,
                              watch_contacts)
from fleet.run.seeds import RunRandom
from fleet.run.shared_link import HeartbeatKeeper, Pacer, SharedLink
from fleet.run.bodies import body_plan
from fleet.run.ends import from_planner
from fleet.run.state import RobotRecord, RunState
from fleet.run.summary import build_summary

log = logging.getLogger(__name__)


def _open(url: str, source_system: int) -> Any:
    from fleet.link import UrlLink

    try:
        return UrlLink(url, source_system=source_system)
    except Exception as exc:  # pymavlink raises anything from OSError to int() errors
        if isinstance(exc, ValueError) and str(exc).startswith("UrlLink"):
            raise
        raise ValueError(f"cannot open link {url!r}: {exc}") from None


@dataclass(frozen=True)
class VehiclesReport:
    """How a :func:`serve_vehicles` session went."""

    ended: str
    sim_time_s: float
    final_poses: list[tuple[float, float, float]]
    heard_station: bool
    signing: dict[str, int] | None = None
    """Signature checks summed over the vehicles (accepted, unsigned, bad_signature,
    replayed), or None on an unsigned link."""
    collisions: dict[str, Any] | None = None
    """The robots' contacts (:func:`fleet.run.build.collisions`)."""


def warm_vehicle_kernels(scene: Any, tanks: list[Any], lidar_cfg: Any) -> None:
    """Compile (or load from numba's cache) the kernels the vehicles' loop runs, before any
    vehicle says a word: compiled at first use inside the loop, they kept it from running
    for seconds on a loaded machine, and a station that had heard the vehicles declared them
    lost. One scan with spare lidars and a throwaway generator (the run's own lidars, draws
    and schedule are untouched) and one call of each safety check."""
    import sim
    from sim.safety_kernel import gap_ahead, near_returns

    scan = scene.scan([sim.Lidar(t, lidar_cfg) for t in tanks[:1]], np.random.default_rng(0))[0]
    near = near_returns(scan.ranges, scan.angles, 0.0, 0.0, 0.0, 1.0)
    gap_ahead(near, 0.0, 0.0, 0.0, 0.15, 0.15, 0.3, 1.0)


def serve_vehicles(config: RunConfig, url: str, *, speed: float = 1.0,
                   linger_s: float | None = None,
                   should_stop: Callable[[], bool] | None = None) -> VehiclesReport:
    """Simulate the robots of ``config`` behind the real link ``url`` until told to stop.

    Stops at ``config.max_sim_time_s``, or ``linger_s`` sim seconds after the station falls
    silent (its last packet of any kind, once one was heard: a station whose run ends
    within its first heartbeat period after it found the vehicles may have sent them no
    heartbeat at all), or when ``should_stop()`` is true.

    Raises
    ------
    ValueError
        Unknown world, bad URL (cannot open), no room for the robots.
    """
    from fleet.run.runner import resolve_world

    world = resolve_world(config.world)
    n = resolve_robots(config, world)
    signing = signing_config(config)
    link = _open(url, source_system=1)  # before pybullet loads: bad URLs fail quietly
    try:
        import sim

        rnd = RunRandom.from_seed(config.seed)
        lidar_cfg = sim.LidarConfig.preset(config.lidar.value)
        tank_cfg = sim.TankConfig()
        poses = start_poses(world, n, tank_cfg.footprint_radius_m, rnd.placement)
        scene = sim.Scene(world, gui=config.gui)
    except BaseException:
        link.close()
        raise
    hub = SharedLink(link)
    ended = "interrupted"
    heard = False
    try:
        tanks = [scene.add_tank(p, tank_cfg) for p in poses]
        watch_contacts(scene, config)
        lidars = [sim.Lidar(t, lidar_cfg) for t in tanks]
        bodies, vehicles = build_vehicles(config, world, tanks, lidars,
                                          [hub.end() for _ in tanks], signing)
        warm_vehicle_kernels(scene, tanks, lidar_cfg)  # before the first heartbeat
        every = max(1, round(1.0 / (COMMS_RATE_HZ * scene.dt_s)))
        pacer = Pacer(speed)
        tick = 0
        while True:
            if scene.time_s >= config.max_sim_time_s:
                ended = "time_cap"
                break
            scene.step(1)
            tick += 1
            t = scene.time_s
            due = [i for i in range(n) if lidars[i].due(t)]
            scans = dict(zip(due, scene.scan([lidars[i] for i in due], rnd.lidar))) if due else {}
            for i, body in enumerate(bodies):
                body.tick(scans.get(i))
            if tick % every:
                continue
            pacer.wait_until(t)
            hub.pump()
            for v in vehicles:
                v.update(t)
            last = [v.last_gcs_packet_s for v in vehicles if v.last_gcs_packet_s is not None]
            heard = heard or bool(last)
            if linger_s is not None and heard and t - max(last) >= linger_s:
                ended = "station_left"
                break
            if should_stop is not None and should_stop():
                ended = "stopped"
                break
        final = [tuple(float(v) for v in (s.x, s.y, s.yaw)) for s in (tk.state() for tk in tanks)]
        checks = [v.mav.check.counts() for v in vehicles if v.mav.check is not None]
        signed = {k: sum(c[k] for c in checks) for k in checks[0]} if checks else None
        return VehiclesReport(ended, float(scene.time_s), final, heard, signed, collisions(scene))
    finally:
        scene.close()
        link.close()


def run_station(config: RunConfig, url: str, output: OutputConfig | None = None, *,
                world: worlds.World | None = None,
                arena: tuple[float, float, float, float] | None = None,
                speed: float = 1.0, lost_timeout_s: float = 5.0,
                no_robots_timeout_s: float = 60.0) -> RunResult:
    """Run the station and planner of ``config`` against the vehicles behind ``url``.

    Parameters
    ----------
    world : World or None
        Ground truth for the metrics and the arena bounds; None needs ``arena``.
    arena : (xmin, ymin, xmax, ymax) or None
        The arena the planner maps when no world is given, metres.
    lost_timeout_s : float
        Heartbeat silence after which a robot is lost (it rejoins when heard again).
    no_robots_timeout_s : float
        With every robot lost, how long to wait for one to come back before the run ends
        ``no_robots`` (sim seconds).
    """
    from fleet.station import Phase, Station, StationConfig
    from fleet.tlog import TlogWriter

    output = output or OutputConfig()
    if world is None and arena is None:
        raise ValueError("the station needs --world or --arena for the map bounds")
    bounds_world = world if world is not None else worlds.World(
        "arena", tuple(float(v) for v in arena), (), ())  # type: ignore[arg-type]
    n = resolve_robots(config, bounds_world)
    check_planner_fits(config, bounds_world)
    signing = signing_config(config)
    rnd = RunRandom.from_seed(config.seed)
    import sim

    tank_cfg = sim.TankConfig()
    link = _open(url, source_system=255)
    started = _dt.datetime.now(_dt.timezone.utc)
    wall0 = time.monotonic()
    try:
        run_dir = create_run_dir(output.out_dir, output.run_id, f"station-{bounds_world.name}",
                                 config.seed)
    except ValueError:
        link.close()
        raise
    run_id = run_dir.name
    write_atomic(run_dir / "config.toml", config_to_toml(
        config.replace(robots=n), comment=f"fleet station {run_id} on {url}"))
    files = {"config": "config.toml", "summary": "summary.json", "telemetry": "telemetry.tlog"}
    state = RunState(robots=[RobotRecord(i, np.full(3, np.nan)) for i in range(n)])
    record_path = None if output.no_record else (output.record or run_dir / "recording.rrd")
    recorder, written = open_recorder(record_path, bounds_world, spawn=output.spawn,
                                      connect=output.connect,
                                      lidar_decimation=output.lidar_decimation, n_robots=n)
    if written is not None:
        files["recording"] = written.name if written.parent == run_dir else str(written)
    tlog = TlogWriter(run_dir / "telemetry.tlog", epoch_s=started.timestamp())
    station = None
    interrupted = False
    file_errors: list[OSError] = []
    try:
        lidar_cfg = sim.LidarConfig.preset(config.lidar.value)
        vis_cfg = visibility_config(config, bounds_world, lidar_cfg)
        planner = make_planner(config, bounds_world, n, body_plan(config, bounds_world),
                               rnd.planner, vis_cfg)
        warm_station_kernels(vis_cfg, lidar_cfg)  # before the station's first heartbeat
        state.planner = planner
        observed = ObservedPlanner(planner, state, recorder, config.max_steps)
        station = Station(observed, link, StationConfig(
            n_robots=n, signing=signing, lost_timeout_s=lost_timeout_s,
            no_robots_timeout_s=no_robots_timeout_s), tlog=tlog)
        pacer = Pacer(speed)
        period = 1.0 / COMMS_RATE_HZ
        k = 0
        seen = 0
        # heartbeats at their rate of wall time, whatever the loop's pace (HeartbeatKeeper)
        with HeartbeatKeeper(station, period_s=1.0 / station.config.heartbeat_rate_hz):
            while True:
                k += 1
                t = k * period
                if t >= config.max_sim_time_s:
                    state.ended = "time_cap"
                    break
                pacer.wait_until(t)
                state.sim_time_s = t
                station.update(t)
                seen = forward_station_events(station, seen, state, recorder)
                for track in station.robots.values():
                    pose = station.decoder.latest_pose(track.sysid)
                    if pose is None or track.robot >= n:
                        continue
                    rec = state.robots[track.robot]
                    if np.isnan(rec.pose).any():
                        rec.pose = np.array([pose.x, pose.y, pose.yaw])
                    else:
                        rec.move_to(pose.x, pose.y, pose.yaw)
                if station.done:
                    state.ended = ("no_robots" if len(station.lost_robots()) >= n
                                   else from_planner(getattr(observed, "done_reason", None)))
                    break
                if state.max_robot_steps >= config.max_steps:
                    observed.hold = True
                    phases = [tr.phase for tr in station.robots.values()]
                    if phases and all(p in (Phase.READY, Phase.LOST) for p in phases):
                        state.ended = "step_cap"
                        break
    except KeyboardInterrupt:
        state.ended = "interrupted"
        interrupted = True
    except Exception as exc:
        log.info("station run %s failed", run_id, exc_info=True)
        state.ended = f"failed: {one_line(exc)}"
        note_file_error(exc, file_errors)
    finally:
        with interrupts_deferred():  # a Ctrl-C now waits until the summary is written
            try:
                if station is not None:
                    state.link = link_statistics(link, station)
            finally:
                try:
                    tlog.close()
                except OSError as exc:
                    if not note_file_error(exc, file_errors):
                        raise
                finally:
                    link.close()
            for rec in state.robots:
                if np.isnan(rec.pose).any():
                    rec.pose = np.zeros(3)
            summary = build_summary(config.replace(robots=n), world, state, run_id=run_id,
                                    run_dir=str(run_dir), wall_time_s=time.monotonic() - wall0,
                                    started_utc=started.isoformat(timespec="seconds"),
                                    files=files, world_name=bounds_world.name)
            summary["link"]["url"] = url
            try:  # the recording complete before the summary, the folder's last file
                recorder.close()
            except Exception as exc:
                if not note_file_error(exc, file_errors):
                    log.exception("closing the recording failed")
            try:
                write_json(run_dir / "summary.json", summary)
            except OSError as exc:
                if not note_file_error(exc, file_errors):
                    raise
    if interrupted:
        raise KeyboardInterrupt
    if file_errors:  # a file of the run could not be written (a full disk): say which
        raise file_errors[0]
    rec_file = None if written is None else written
    return RunResult(run_id, run_dir, state.ended, summary, rec_file)
