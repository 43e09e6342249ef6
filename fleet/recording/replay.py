"""Rebuilding a run from its MAVLink telemetry log alone.

:func:`replay_tlog` reads a ``.tlog`` (from a simulated run, or from real robots speaking
the project's profile), reassembles poses and scans with the station's own
:class:`fleet.station.TelemetryDecoder`, picks the scans the station would have handed to
its planner, and runs them through the same perception (``perception.visibility``) and
mapping (``planning.ExploredMap``) code as a live run. It writes a recording and a
summary.

Which scans are vantage scans is decided by :class:`fleet.recording.vantage_rule.VantageRule`,
which replays the station's observe cycle on the logged packets.

Robot ``r`` is vehicle system id ``r + 1``. Times are the vehicles' own clocks
(``time_boot_ms`` / ``time_usec``), which are sim time in a simulated run.
"""

from __future__ import annotations

import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fleet.mavlink_profile import VEHICLE_COMPID, mavlink
from fleet.recording.recorder import NullRecorder, Recorder
from fleet.recording.tlog_read import load_tlog
from fleet.recording.vantage_rule import ECHO_MSG, TARGET_MSG, RuleConfig, VantageRule
from fleet.station import PoseSample, ScanSample, StationConfig, TelemetryDecoder

log = logging.getLogger(__name__)

_STATION_DEFAULTS = StationConfig()


@dataclass(frozen=True)
class ReplayConfig:
    """How a replay picks vantage scans and builds its map.

    Attributes
    ----------
    resolution_m : float
        Explored-map cell size, metres (the live planner's default 0.05).
    margin_m : float
        Padding around the data's extent when the arena is not given, metres.
    arrival_tolerance_m, rest_speed_mps, rest_omega_radps, stall_timeout_s : float
        The station's arrival rule (defaults: :class:`fleet.station.StationConfig`'s).
    station_sysid : int
        System id whose target commands count as the station's.
    visibility : perception.VisibilityConfig or None
        Passed to ``perception.visibility`` (None: its defaults, as the live planner).
    teammate_bodies : bool
        Drop teammates' body returns from the map by the live planner's rule
        (:mod:`planning.teammates`), fed with the same events: every move decided for a
        robot (with the waypoints the station sent: a move cut short keeps only those),
        every robot lost, every vantage scan.
    teammate_radius_m : float or None
        That rule's body radius, metres (None: the live horizon planner's buffer
        ``lambda`` for the simulated tank's footprint).
    """

    resolution_m: float = 0.05
    margin_m: float = 0.25
    arrival_tolerance_m: float = _STATION_DEFAULTS.arrival_tolerance_m
    rest_speed_mps: float = _STATION_DEFAULTS.rest_speed_mps
    rest_omega_radps: float = _STATION_DEFAULTS.rest_omega_radps
    stall_timeout_s: float = _STATION_DEFAULTS.stall_timeout_s
    station_sysid: int = _STATION_DEFAULTS.sysid
    visibility: Any = None
    teammate_bodies: bool = True
    teammate_radius_m: float | None = None

    def __post_init__(self) -> None:
        for name in ("resolution_m", "arrival_tolerance_m", "rest_speed_mps",
                     "rest_omega_radps", "stall_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ReplayConfig.{name} must be finite and > 0, got {value!r}")
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ValueError(f"ReplayConfig.margin_m must be finite and >= 0, got {self.margin_m!r}")
        r = self.teammate_radius_m
        if r is not None and not (math.isfinite(r) and r > 0):
            raise ValueError(f"ReplayConfig.teammate_radius_m must be finite and > 0 or None, got {r!r}")

    def body_radius_m(self) -> float | None:
        """The teammate body radius the replay uses (None: the rule is off)."""
        if not self.teammate_bodies:
            return None
        if self.teammate_radius_m is not None:
            return float(self.teammate_radius_m)
        import planning
        import sim

        lam = planning.HorizonConfig(bounds=(0.0, 0.0, 1.0, 1.0),
                                     footprint_radius_m=sim.TankConfig().footprint_radius_m).lam
        return float(lam)


def perception_settings_of_run(run_dir: str | os.PathLike[str]) -> Any:
    """The ``perception.VisibilityConfig`` a live run's station used, or None.

    A run folder's ``config.toml`` names the world and the sensor preset; the station's
    perception settings follow from them (:func:`fleet.run.planners.visibility_config`),
    so a replay of that run's telemetry perceives every scan exactly as the run did. None
    when the folder has no ``config.toml`` (a tlog from elsewhere: perception's defaults).
    """
    toml = Path(run_dir) / "config.toml"
    if not toml.is_file():
        return None
    import sim
    from fleet.config import load_config
    from fleet.run.planners import visibility_config
    from fleet.run.runner import resolve_world

    config = load_config(toml)
    return visibility_config(config, resolve_world(config.world),
                             sim.LidarConfig.preset(config.lidar.value))


@dataclass
class Telemetry:
    """What a tlog holds, decoded, in file order.

    ``poses[r]``: PoseSample list; ``vantages``: ``(robot, scan)`` in the order the station
    would have observed them, ``handed_s`` the station time at which it did;
    ``targets[r]``: ``(t, x, y)`` targets sent; ``moves``: ``(t, robot, waypoints)`` per
    move the station decided (the waypoints it sent for it); ``lost``: ``(t, robot)`` per
    robot it declared lost; ``scans[r]``: count; ``dropped_bytes``: the length of a last
    record cut short (see :func:`fleet.recording.tlog_read.load_tlog`).
    """

    poses: dict[int, list[PoseSample]] = field(default_factory=dict)
    vantages: list[tuple[int, Any]] = field(default_factory=list)
    handed_s: list[float] = field(default_factory=list)
    moves: list[tuple[float, int, list[np.ndarray]]] = field(default_factory=list)
    lost: list[tuple[float, int]] = field(default_factory=list)
    targets: dict[int, list[tuple[float, float, float]]] = field(default_factory=dict)
    scans: dict[int, int] = field(default_factory=dict)
    records: int = 0
    dropped_bytes: int = 0
    decoder_counts: dict[str, int] = field(default_factory=dict)

    def extent(self) -> tuple[float, float, float, float] | None:
        """``(xmin, ymin, xmax, ymax)`` of every pose and vantage hit, metres."""
        pts = [np.array([[p.x, p.y] for p in ps]) for ps in self.poses.values() if ps]
        pts += [scan.points() for _, scan in self.vantages]
        pts = [p for p in pts if p.size]
        if not pts:
            return None
        allp = np.vstack(pts)
        return (float(allp[:, 0].min()), float(allp[:, 1].min()),
                float(allp[:, 0].max()), float(allp[:, 1].max()))


def decode_telemetry(path: str | os.PathLike[str], config: ReplayConfig | None = None) -> Telemetry:
    """Decode a tlog and pick its vantage scans (see the module docstring)."""
    cfg = config or ReplayConfig()
    decoder = TelemetryDecoder()
    out = Telemetry()
    contents = load_tlog(path)
    records = contents.records
    out.dropped_bytes = contents.dropped_bytes
    answering = {int(r.msg.get_srcSystem()) - 1 for r in records
                 if r.msg.get_type() == ECHO_MSG and r.msg.get_srcSystem() != cfg.station_sysid}
    commanded = {int(r.msg.target_system) - 1 for r in records
                 if r.msg.get_type() == TARGET_MSG and r.msg.get_srcSystem() == cfg.station_sysid
                 and r.msg.coordinate_frame == mavlink.MAV_FRAME_LOCAL_NED}
    # The robots: every system that sent a vehicle heartbeat (the station plans once each
    # of them is heard of; another ground station or a companion computer is no robot).
    robots = {int(r.msg.get_srcSystem()) - 1 for r in records
              if r.msg.get_type() == "HEARTBEAT" and r.msg.get_srcSystem() != cfg.station_sysid
              and 1 <= r.msg.get_srcSystem() <= 254 and r.msg.get_srcComponent() == VEHICLE_COMPID
              and r.msg.type != mavlink.MAV_TYPE_GCS}
    rule = VantageRule(RuleConfig(cfg.arrival_tolerance_m, cfg.rest_speed_mps, cfg.rest_omega_radps,
                                  cfg.stall_timeout_s, cfg.station_sysid,
                                  command_timeout_s=_STATION_DEFAULTS.command_timeout_s,
                                  command_tries=_STATION_DEFAULTS.command_tries,
                                  lost_timeout_s=_STATION_DEFAULTS.lost_timeout_s),
                       robots, answering - commanded)
    # The station's clock, from the log's stamps: seconds since its first record, from the
    # integer microseconds (the stamps start at the run's wall-clock start, which in floating
    # seconds would blur the station's own timeouts).
    us0 = records[0].us if records else 0
    sent_in_update: dict[tuple[float, int], list[np.ndarray]] = {}
    planned: dict[float, set[int]] = {}  # stamp -> the robots sent a target in that update
    for rec in records:
        m = rec.msg
        if m.get_srcSystem() == cfg.station_sysid and m.get_type() == TARGET_MSG:
            stamp = (rec.us - us0) / 1e6
            sent_in_update.setdefault((stamp, int(m.target_system)), []).append(
                np.array([float(m.y), float(m.x)]))
            planned.setdefault(stamp, set()).add(int(m.target_system) - 1)
    for rec in records:
        out.records += 1
        msg = rec.msg
        src = msg.get_srcSystem()
        stamp = (rec.us - us0) / 1e6
        rule.begin(stamp)
        if src == cfg.station_sysid:
            rule.station_packet(msg, stamp)
            continue
        samples: list[tuple[str, Any, Any]] = []
        for sample in decoder.feed(msg):
            robot = sample.sysid - 1
            if isinstance(sample, PoseSample):
                out.poses.setdefault(robot, []).append(sample)
                samples.append(("pose", sample, None))
                continue
            assert isinstance(sample, ScanSample)
            out.scans[robot] = out.scans.get(robot, 0) + 1
            samples.append(("scan", sample.scan, decoder.pose_at(sample.sysid, sample.scan.t_s)))
        # The station logs what it received in an update before what it sent in it.
        redirect = sent_in_update.get((stamp, src), ())
        rule.vehicle_packet(src - 1, msg, samples, sent_after=redirect,
                            planned=planned.get(stamp, ()))
    rule.finish()
    out.vantages = rule.vantages
    out.handed_s = rule.handed_s
    out.moves = rule.moves
    out.lost = rule.lost
    out.targets = rule.targets
    out.decoder_counts = decoder.counts()
    return out


@dataclass
class ReplayResult:
    """What a replay rebuilt.

    ``explored_map``: the ``planning.ExploredMap``; ``bounds``: the arena used;
    ``vantages[r]``: ``(v, 3)`` vantage poses ``(x, y, yaw)``; ``recording``: the ``.rrd``
    written (None when not recording); ``summary``: what ``replay.json`` holds.
    """

    explored_map: Any
    bounds: tuple[float, float, float, float]
    vantages: dict[int, np.ndarray]
    recording: Path | None
    summary: dict[str, Any]


def _bounds_from_data(telemetry: Telemetry, cfg: ReplayConfig, path: Path) -> tuple[float, ...]:
    extent = telemetry.extent()
    if extent is None:
        raise ValueError(f"{path}: no poses or scans in the telemetry log; give the arena with a world")
    res, m = cfg.resolution_m, cfg.margin_m
    xmin, ymin, xmax, ymax = extent
    snap = [math.floor((xmin - m) / res), math.floor((ymin - m) / res),
            math.ceil((xmax + m) / res), math.ceil((ymax + m) / res)]
    return tuple(round(k * res, 9) for k in snap)


class _ArenaStandIn:
    """What the recorder needs of a world when only the arena is known."""

    def __init__(self, bounds: tuple[float, ...]) -> None:
        self.domain = tuple(bounds)
        self.obstacles = ()
        self.starts = ()
        self.target = None


def replay_tlog(
    tlog: str | os.PathLike[str],
    *,
    out_dir: str | os.PathLike[str] | None = None,
    world: Any = None,
    config: ReplayConfig | None = None,
    record: bool = True,
    compare_with: str | os.PathLike[str] | None = None,
    run_state: str | None = None,
) -> ReplayResult:
    """Rebuild poses, scans, visibility, map and horizons from a telemetry log.

    Parameters
    ----------
    tlog : path
        The ``.tlog`` file.
    out_dir : path or None
        Where ``recording.rrd`` and ``replay.json`` go (created); None: nothing is written.
    world : worlds.World or None
        Gives the arena (the map's bounds) and the static geometry of the recording; None:
        the arena is the extent of the data plus ``config.margin_m``.
    config : ReplayConfig or None
    record : bool
        Write ``recording.rrd`` (needs ``out_dir``).
    compare_with : path or None
        The live run's ``recording.rrd``: the summary then gives the IoU of the replayed
        free space with the last map logged live (``live_free_iou``) and the live steps.
    run_state : str or None
        How the run that wrote the log ended, as far as its folder says (``"crashed"`` for
        a folder without a summary); written to the summary as ``run``.
    """
    from perception import visibility
    from planning import ExploredMap, TeammateBodies

    cfg = config or ReplayConfig()
    path = Path(tlog)
    telemetry = decode_telemetry(path, cfg)
    robots = sorted(set(telemetry.poses) | {r for r, _ in telemetry.vantages})
    if world is not None:
        bounds = tuple(float(v) for v in world.domain)
        scene_world = world
    else:
        bounds = _bounds_from_data(telemetry, cfg, path)
        scene_world = _ArenaStandIn(bounds)
    explored = ExploredMap(bounds, cfg.resolution_m)
    n_ids = max(set(robots) | set(telemetry.targets), default=0) + 1
    bodies = TeammateBodies(explored, n_ids, cfg.body_radius_m())

    out = None if out_dir is None else Path(out_dir)
    rrd = out / "recording.rrd" if (out is not None and record) else None
    recorder: Any = (Recorder(rrd, world=scene_world, robot_ids=robots, recording_id=path.stem)
                     if rrd is not None else NullRecorder())
    steps = {r: 0 for r in robots}
    with recorder:
        _log_poses_and_vantages(recorder, telemetry, bodies, steps, cfg, visibility)
        recorder.log_event(_last_time(telemetry), f"replay of {path.name}: "
                           f"{len(telemetry.vantages)} vantage scans of {len(robots)} robot(s)")
    vantages = {
        r: np.array([scan.pose for rr_, scan in telemetry.vantages if rr_ == r]).reshape(-1, 3)
        for r in robots
    }
    summary = {
        "tlog": path.name,
        "records": telemetry.records,
        "dropped_bytes": telemetry.dropped_bytes,
        "run": run_state,
        "robots": robots,
        "bounds": list(bounds),
        "resolution_m": cfg.resolution_m,
        "steps": {str(r): n for r, n in steps.items()},
        "total_steps": sum(steps.values()),
        "poses": {str(r): len(telemetry.poses.get(r, [])) for r in robots},
        "scans": {str(r): telemetry.scans.get(r, 0) for r in robots},
        "targets": {str(r): len(telemetry.targets.get(r, [])) for r in robots},
        "explored_fraction": float(explored.explored_fraction()),
        "decoder": telemetry.decoder_counts,
        "recording": rrd.name if rrd is not None else None,
    }
    if compare_with is not None:
        summary.update(_compare(explored, Path(compare_with)))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "replay.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    log.info("replayed %s: %d vantages", path, summary["total_steps"])
    return ReplayResult(explored, bounds, vantages, rrd, summary)


def _compare(explored: Any, live_rrd: Path) -> dict[str, Any]:
    """How the replay agrees with a live recording: free-space IoU and steps."""
    from fleet.recording import mapgrid
    from fleet.recording.readback import Recording

    live = Recording(live_rrd)
    maps = live.maps()
    out: dict[str, Any] = {"live_steps": live.vantage_steps(), "live_free_iou": None}
    if maps:
        grid = maps[-1][2]
        codes = mapgrid.encode(explored)
        if codes.shape == grid.codes.shape:
            out["live_free_iou"] = mapgrid.iou(codes == mapgrid.FREE, grid.free_mask)
    return out


def _last_time(telemetry: Telemetry) -> float:
    times = [ps[-1].t_s for ps in telemetry.poses.values() if ps]
    times += [scan.t_s for _, scan in telemetry.vantages]
    return max(times, default=0.0)


def _log_poses_and_vantages(recorder: Any, telemetry: Telemetry, bodies: Any,
                            steps: dict[int, int], cfg: ReplayConfig, visibility: Any) -> None:
    """Feed the recorder poses and vantages merged in time order, updating the map
    (``bodies``: the ``planning.TeammateBodies`` over it) with the same events as the live
    planner, in its order: each move decided (the waypoints sent for it), each robot
    lost, each vantage scan."""
    explored = bodies.emap
    events: list[tuple[float, int, int, Any]] = []  # (t, kind order, seq, payload)
    seq = 0
    for robot, poses in telemetry.poses.items():
        for p in poses:
            events.append((p.t_s, 0, seq, (robot, p)))
            seq += 1
    for robot, targets in telemetry.targets.items():
        for t, x, y in targets:
            events.append((t, 1, seq, (robot, np.array([x, y]))))
            seq += 1
    # Vantages in the order the station handed them over, at that time (the robots'
    # scans of one round go to the planner together, in robot order).
    for (robot, scan), handed in zip(telemetry.vantages, telemetry.handed_s):
        events.append((handed, 2, seq, (robot, scan)))
        seq += 1
    events.sort(key=lambda e: (e[0], e[1], e[2]))
    # What the live planner heard between observations: each move decided (with the
    # waypoints the station sent for it; one cut short keeps only those), each robot lost.
    news = sorted([(t, 0, robot, np.array(wps)) for t, robot, wps in telemetry.moves]
                  + [(t, 1, robot, None) for t, robot in telemetry.lost], key=lambda e: (e[0], e[1]))
    told = 0
    for t, kind, _, (robot, payload) in events:
        if kind == 2:
            # Before this observation the planner had heard what happened before the station
            # handed it over (a move begun at that very update was planned from it).
            while told < len(news) and news[told][0] < t:
                _, what, r_news, wps = news[told]
                if what == 0:
                    bodies.commanded(r_news, wps)
                else:
                    bodies.lost(r_news)
                told += 1
            t = payload.t_s  # logged at the scan's own time, as live
        t = max(t, 0.0)
        if kind == 0:
            recorder.log_robot(robot, t, payload)
        elif kind == 1:
            recorder.log_target(robot, t, payload)
        else:
            vis = visibility(payload, cfg.visibility) if cfg.visibility is not None else visibility(payload)
            bodies.observed(robot, vis)
            steps[robot] += 1  # vantage points so far, the start included (as live runs count)
            recorder.log_scan(robot, t, payload, vis)
            recorder.log_visibility(robot, steps[robot], t, vis)
            recorder.log_map(sum(steps.values()), t, explored)
            recorder.log_metrics(t, steps={robot: steps[robot]},
                                 explored_fraction=float(explored.explored_fraction()))

