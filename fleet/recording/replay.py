"""Rebuilding a run from its MAVLink telemetry log alone.

:func:`replay_tlog` reads a ``.tlog`` (from a simulated run, or from real robots speaking
the project's profile), reassembles poses and scans with the station's own
:class:`fleet.station.TelemetryDecoder`, picks the scans the station would have handed to
its planner, and runs them through the same perception (``perception.visibility``) and
mapping (``planning.ExploredMap``) code as a live run. It writes a recording and a
summary.

Which scans are vantage scans (a choice, mirroring :class:`fleet.station.Station`, whose
tlog records each packet with the station time it was received): after the start and
after each new target one observation is due. The robot has arrived when a received pose
is at rest (speed and yaw rate below ``rest_speed_mps`` / ``rest_omega_radps``) within
``arrival_tolerance_m`` of the target, or has been at rest short of it for
``stall_timeout_s``; the observation is the first at-rest scan taken no earlier than that
pose and received after it (the station handles a packet before it checks arrival). A
robot's target is the ``POSITION_TARGET_LOCAL_NED`` its vehicle answers an accepted target
with (so targets sent in body or offset frames, or refused, count as the vehicle took
them); for a vehicle that never answers so, the station's absolute
``SET_POSITION_TARGET_LOCAL_NED`` commands. Resends of the same target do not count. This
holds for teleporting robots too (at rest at once, at the target). Before any target (and
in a log without a station) the observation is the first scan at rest after moving.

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

from fleet.mavlink_profile import mavlink
from fleet.recording.recorder import NullRecorder, Recorder
from fleet.recording.tlog_read import read_tlog
from fleet.station import PoseSample, ScanSample, StationConfig, TelemetryDecoder

log = logging.getLogger(__name__)

_STATION_DEFAULTS = StationConfig()
_TARGET_MSG = "SET_POSITION_TARGET_LOCAL_NED"
_ECHO_MSG = "POSITION_TARGET_LOCAL_NED"
_LOCAL_NED = mavlink.MAV_FRAME_LOCAL_NED
#: Targets closer than this to the last one are resends of it, metres.
_SAME_TARGET_M = 1e-3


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
    """

    resolution_m: float = 0.05
    margin_m: float = 0.25
    arrival_tolerance_m: float = _STATION_DEFAULTS.arrival_tolerance_m
    rest_speed_mps: float = _STATION_DEFAULTS.rest_speed_mps
    rest_omega_radps: float = _STATION_DEFAULTS.rest_omega_radps
    stall_timeout_s: float = _STATION_DEFAULTS.stall_timeout_s
    station_sysid: int = _STATION_DEFAULTS.sysid
    visibility: Any = None

    def __post_init__(self) -> None:
        for name in ("resolution_m", "arrival_tolerance_m", "rest_speed_mps",
                     "rest_omega_radps", "stall_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"ReplayConfig.{name} must be finite and > 0, got {value!r}")
        if not (math.isfinite(self.margin_m) and self.margin_m >= 0):
            raise ValueError(f"ReplayConfig.margin_m must be finite and >= 0, got {self.margin_m!r}")


@dataclass
class _Watch:
    """Per robot, as the station keeps it: whether an observation is due, when the robot
    arrived (``(received, pose time)`` seconds) and since when it has been at rest
    (received time)."""

    awaiting: bool = True  # at the start, and after every new target
    arrived: tuple[float, float] | None = None
    rest_since: float | None = None


def _at_rest(pose: PoseSample, cfg: ReplayConfig) -> bool:
    return pose.speed < cfg.rest_speed_mps and abs(pose.omega) < cfg.rest_omega_radps


def _check_arrival(w: _Watch, pose: PoseSample, received_s: float, target: np.ndarray,
                   cfg: ReplayConfig) -> None:
    """The station's arrival test on a newly received pose: at rest within the tolerance
    of the target, or at rest anywhere for ``stall_timeout_s``."""
    if not _at_rest(pose, cfg):
        w.rest_since = None
        return
    if math.hypot(pose.x - target[0], pose.y - target[1]) <= cfg.arrival_tolerance_m:
        w.arrived = (received_s, pose.t_s)
    elif w.rest_since is None:
        w.rest_since = received_s
    elif received_s - w.rest_since >= cfg.stall_timeout_s:
        w.arrived = (received_s, pose.t_s)


@dataclass
class Telemetry:
    """What a tlog holds, decoded, in file order.

    ``poses[r]``: PoseSample list; ``vantages``: ``(robot, scan)`` in the order the station
    would have observed them; ``targets[r]``: ``(x, y)`` targets sent; ``scans[r]``: count.
    """

    poses: dict[int, list[PoseSample]] = field(default_factory=dict)
    vantages: list[tuple[int, Any]] = field(default_factory=list)
    targets: dict[int, list[tuple[float, float, float]]] = field(default_factory=dict)
    scans: dict[int, int] = field(default_factory=dict)
    records: int = 0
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


def _target_of(msg: Any, station_sysid: int, echoing: set[int]
               ) -> tuple[int, float, np.ndarray] | None:
    """``(robot, t_s, xy)`` when ``msg`` sets a robot's target, else None.

    A vehicle's ``POSITION_TARGET_LOCAL_NED`` is the target it accepted, whatever frame it
    was sent in; robots that never send one are followed by the station's absolute
    (``MAV_FRAME_LOCAL_NED``) commands.
    """
    kind = msg.get_type()
    if kind == _ECHO_MSG and msg.get_srcSystem() != station_sysid:
        robot = int(msg.get_srcSystem()) - 1
    elif kind == _TARGET_MSG and msg.get_srcSystem() == station_sysid:
        robot = int(msg.target_system) - 1
        if robot in echoing or msg.coordinate_frame != _LOCAL_NED:
            return None
    else:
        return None
    if robot < 0:
        return None
    xy = np.array([float(msg.y), float(msg.x)])  # NED -> ENU
    if not np.all(np.isfinite(xy)):
        return None
    return robot, msg.time_boot_ms / 1000.0, xy


def decode_telemetry(path: str | os.PathLike[str], config: ReplayConfig | None = None) -> Telemetry:
    """Decode a tlog and pick its vantage scans (see the module docstring)."""
    cfg = config or ReplayConfig()
    decoder = TelemetryDecoder()
    out = Telemetry()
    records = list(read_tlog(path))
    echoing = {int(r.msg.get_srcSystem()) - 1 for r in records
               if r.msg.get_type() == _ECHO_MSG and r.msg.get_srcSystem() != cfg.station_sysid}
    last_target: dict[int, np.ndarray] = {}
    watch: dict[int, _Watch] = {}
    for rec in records:
        out.records += 1
        msg = rec.msg
        target = _target_of(msg, cfg.station_sysid, echoing)
        if target is not None:
            robot, t_s, xy = target
            previous = last_target.get(robot)
            if previous is None or np.hypot(*(xy - previous)) > _SAME_TARGET_M:
                last_target[robot] = xy
                out.targets.setdefault(robot, []).append((t_s, *xy))
                w = watch.setdefault(robot, _Watch())
                w.awaiting = True
                w.arrived = None
                w.rest_since = None
            continue
        for sample in decoder.feed(msg):
            robot = sample.sysid - 1
            w = watch.setdefault(robot, _Watch())
            target = last_target.get(robot)
            if isinstance(sample, PoseSample):
                out.poses.setdefault(robot, []).append(sample)
                if w.awaiting and target is not None and w.arrived is None:
                    _check_arrival(w, sample, rec.t_s, target, cfg)
                continue
            assert isinstance(sample, ScanSample)
            scan = sample.scan
            out.scans[robot] = out.scans.get(robot, 0) + 1
            pose = decoder.pose_at(sample.sysid, scan.t_s)
            at_rest = pose is not None and _at_rest(pose, cfg)
            if target is None:
                # No target yet (the start, or no station in the log): the first scan at
                # rest after moving.
                if not at_rest:
                    w.awaiting = True
                elif w.awaiting:
                    w.awaiting = False
                    out.vantages.append((robot, scan))
                continue
            if (w.awaiting and w.arrived is not None and at_rest and rec.t_s > w.arrived[0]
                    and scan.t_s >= w.arrived[1] - 1e-9):
                w.awaiting = False
                out.vantages.append((robot, scan))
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
    """
    from perception import visibility
    from planning import ExploredMap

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

    out = None if out_dir is None else Path(out_dir)
    rrd = out / "recording.rrd" if (out is not None and record) else None
    recorder: Any = (Recorder(rrd, world=scene_world, robot_ids=robots, recording_id=path.stem)
                     if rrd is not None else NullRecorder())
    steps = {r: 0 for r in robots}
    with recorder:
        _log_poses_and_vantages(recorder, telemetry, explored, steps, cfg, visibility)
        recorder.log_event(_last_time(telemetry), f"replay of {path.name}: "
                           f"{len(telemetry.vantages)} vantage scans of {len(robots)} robot(s)")
    vantages = {
        r: np.array([scan.pose for rr_, scan in telemetry.vantages if rr_ == r]).reshape(-1, 3)
        for r in robots
    }
    summary = {
        "tlog": path.name,
        "records": telemetry.records,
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


def _log_poses_and_vantages(recorder: Any, telemetry: Telemetry, explored: Any,
                            steps: dict[int, int], cfg: ReplayConfig, visibility: Any) -> None:
    """Feed the recorder poses and vantages merged in time order, updating the map."""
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
    for robot, scan in telemetry.vantages:
        events.append((scan.t_s, 2, seq, (robot, scan)))
        seq += 1
    events.sort(key=lambda e: (e[0], e[1], e[2]))
    for t, kind, _, (robot, payload) in events:
        t = max(t, 0.0)
        if kind == 0:
            recorder.log_robot(robot, t, payload)
        elif kind == 1:
            recorder.log_target(robot, t, payload)
        else:
            vis = visibility(payload, cfg.visibility) if cfg.visibility is not None else visibility(payload)
            explored.add(vis)
            steps[robot] += 1  # vantage points so far, the start included (as live runs count)
            recorder.log_scan(robot, t, payload, vis)
            recorder.log_visibility(robot, steps[robot], t, vis)
            recorder.log_map(sum(steps.values()), t, explored)

