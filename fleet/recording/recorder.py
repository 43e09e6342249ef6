"""The run recorder: every stage of a run logged to a rerun recording.

A :class:`Recorder` writes one ``.rrd`` file (and optionally streams to a live viewer) on
two timelines: ``sim_time`` (a duration, the physics clock) and ``step`` (a sequence: the
fleet's vantage steps, counted by the recorder over all robots in the order their
visibility is logged, from 1; each robot's own step index goes into the text log). There
is no wall-clock timeline and no start-time property, so that equal runs give equal
recordings. Entity paths are listed in :mod:`fleet.recording.entities`; the ``about``
page in the recording explains the timelines, frames and colours to its viewer.

Size control (the defaults keep a 2-robot physics run of ``fig7`` far below 50 MB):
poses are logged at most ``pose_rate_hz``, LIDAR hits of ordinary scans at most
``scan_rate_hz`` and every ``lidar_decimation``-th beam; scans taken at a vantage point,
visibility and the map are logged at every vantage step; geometry that never changes is
static. The last pose given for each robot is always logged, at the latest on ``close()``.

The recorder is a context manager; on an exception (including ``KeyboardInterrupt``) it
logs an ``ERROR`` event and closes, so the file is complete and readable.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from fleet.files import file_error
import rerun as rr

from fleet.recording import colors
from fleet.recording import entities as ent
from fleet.recording import mapgrid
from fleet.recording.about import about_markdown
from fleet.recording.blueprint import default_blueprint
from fleet.recording.null import NullRecorder  # noqa: F401  (re-exported: fleet.recording)
from fleet.recording.perception_log import log_perception
from fleet.recording.scene import log_world
from fleet.recording.viewer import INSTALL_HINT, find_viewer

log = logging.getLogger(__name__)

APPLICATION_ID = "horizon-fleet"
#: Height of LIDAR hit markers above the ground, metres.
LIDAR_Z_M = 0.10
#: Drawing heights of planar overlays, metres (so they do not z-fight the map).
PATH_Z_M = 0.03
#: A trail point is kept when the robot moved at least this far, metres (at first; the
#: spacing doubles whenever the trail would exceed ``TRAIL_MAX_POINTS``).
TRAIL_SPACING_M = 0.02
TRAIL_MAX_POINTS = 400
#: Slack of the rate limits, seconds (sim times are sums of float ticks).
_EPS_S = 1e-9
#: Longest wait for sinks on close, seconds (a live viewer that is gone cannot block).
FLUSH_TIMEOUT_S = 5.0

_LEVELS = {
    "TRACE": rr.TextLogLevel.TRACE,
    "DEBUG": rr.TextLogLevel.DEBUG,
    "INFO": rr.TextLogLevel.INFO,
    "WARN": rr.TextLogLevel.WARN,
    "WARNING": rr.TextLogLevel.WARN,
    "ERROR": rr.TextLogLevel.ERROR,
    "CRITICAL": rr.TextLogLevel.CRITICAL,
}
_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


class RecorderError(ValueError):
    """A recording option that cannot work (bad URL, no viewer, closed recorder)."""


@dataclass
class _RobotTrack:
    """What the recorder remembers of one robot between calls."""

    last_pose_t: float = -math.inf
    last_scan_t: float = -math.inf
    last_trail_t: float = -math.inf
    pending: tuple[float, float, float, float] | None = None  # (t, x, y, yaw) not yet logged
    path_length_m: float = 0.0
    length_logged: float = -1.0
    latest: tuple[float, float, float, float] | None = None
    trail: list[tuple[float, float]] = field(default_factory=list)
    trail_logged: int = 0
    trail_spacing: float = TRAIL_SPACING_M
    has_body: bool = False


def _pose_of(state: Any) -> tuple[float, float, float]:
    """``(x, y, yaw)`` from a state with ``x``/``y``/``yaw`` or a ``(3,)`` sequence."""
    if all(hasattr(state, a) for a in ("x", "y", "yaw")):
        pose = (float(state.x), float(state.y), float(state.yaw))
    else:
        arr = np.asarray(state, dtype=float).reshape(-1)
        if arr.shape != (3,):
            raise ValueError(f"robot state must have x, y, yaw; got {state!r}")
        pose = (float(arr[0]), float(arr[1]), float(arr[2]))
    if not all(math.isfinite(v) for v in pose):
        raise ValueError(f"robot pose must be finite, got {pose}")
    return pose


def _footprint_box(footprint: Any) -> tuple[float, float, float]:
    """``(length, width, height)`` metres from a tank config, a pair, or a radius."""
    if footprint is None:
        return (0.3, 0.2, 0.1)
    if hasattr(footprint, "length_m") and hasattr(footprint, "width_m"):
        height = float(getattr(footprint, "height_m", 0.1))
        return (float(footprint.length_m), float(footprint.width_m), height)
    if isinstance(footprint, (int, float)):
        d = 2.0 * float(footprint)
        return (d, d, 0.1)
    arr = np.asarray(footprint, dtype=float).reshape(-1)
    if arr.size in (2, 3):
        return (float(arr[0]), float(arr[1]), float(arr[2]) if arr.size == 3 else 0.1)
    raise ValueError(f"footprint must be a tank config, (length, width) or a radius: {footprint!r}")


def _yaw_quaternion(yaw: float) -> list[float]:
    """``(x, y, z, w)`` of a rotation by ``yaw`` about +z."""
    return [0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)]


def _check_time(t_s: float) -> float:
    t = float(t_s)
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"sim time must be finite and >= 0, got {t_s!r}")
    return t


class Recorder:
    """Log a run to a rerun recording.

    Parameters
    ----------
    path : path or None
        The ``.rrd`` file to write (parent folders are created). None: stream only, which
        needs ``spawn`` or ``connect``.
    world : worlds.World
        Logged once as static geometry; its domain aims the top-down view.
    spawn : bool
        Also stream to a freshly spawned viewer (the ``rerun`` executable).
    connect : str or None
        Also stream to a running viewer at this URL (``rerun+http://host:port/proxy``).
    lidar_decimation : int
        Log every ``lidar_decimation``-th beam of a logged scan (>= 1).
    robot_ids : sequence of int or None
        Robots that get their own ``rho(theta)`` tab in the default layout; None: one per
        start pose of the world.
    scan_rate_hz, pose_rate_hz : float
        Most scans / poses per second of sim time logged per robot (vantage scans always
        are); ``0`` logs every one.
    trail_period_s : float
        Sim seconds between updates of a robot's driven-path line.
    recording_id : str or None
        Recording id; None: the name of the file's folder (the run id), else ``"run"``.
    log_wall_clock : bool
        Also stamp rows with rerun's wall-clock ``log_time`` timeline (off by default, so
        that equal runs give equal recordings).
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | None,
        *,
        world: Any,
        spawn: bool = False,
        connect: str | None = None,
        lidar_decimation: int = 1,
        robot_ids: Sequence[int] | None = None,
        scan_rate_hz: float = 2.0,
        pose_rate_hz: float = 10.0,
        trail_period_s: float = 2.0,
        recording_id: str | None = None,
        log_wall_clock: bool = False,
    ) -> None:
        if isinstance(lidar_decimation, bool) or int(lidar_decimation) != lidar_decimation \
                or lidar_decimation < 1:
            raise RecorderError(f"lidar_decimation must be an integer >= 1, got {lidar_decimation!r}")
        for name, value in (("scan_rate_hz", scan_rate_hz), ("pose_rate_hz", pose_rate_hz),
                            ("trail_period_s", trail_period_s)):
            if not (float(value) >= 0 and math.isfinite(float(value))):
                raise RecorderError(f"{name} must be finite and >= 0, got {value!r}")
        if connect is not None and not str(connect).startswith(_URL_SCHEMES):
            raise RecorderError(
                f"connect URL must start with one of {', '.join(_URL_SCHEMES)} and end in "
                f"/proxy, got {connect!r}"
            )
        if path is None and not spawn and connect is None:
            raise RecorderError("nothing to record to: give a path, spawn=True or connect=URL")
        self.path = None if path is None else Path(path)
        self.world = world
        self.lidar_decimation = int(lidar_decimation)
        self._scan_period = 0.0 if scan_rate_hz == 0 else 1.0 / float(scan_rate_hz)
        self._pose_period = 0.0 if pose_rate_hz == 0 else 1.0 / float(pose_rate_hz)
        self._trail_period = float(trail_period_s)
        self._tracks: dict[int, _RobotTrack] = {}
        self._map: Any = None
        self._closed = False
        self._vantages = 0
        self.rows_logged = 0

        if robot_ids is None:
            robot_ids = range(len(getattr(world, "starts", ())))
        robot_ids = list(robot_ids)
        blueprint = default_blueprint(list(robot_ids), tuple(getattr(world, "domain", ())) or None)
        if recording_id is None:
            recording_id = self.path.parent.name if self.path is not None else "run"
            recording_id = recording_id or "run"
        self._rec = rr.RecordingStream(
            APPLICATION_ID, recording_id=recording_id, send_properties=False,
        )
        self._rec.set_log_time_enabled(bool(log_wall_clock))
        self._rec.set_log_tick_enabled(False)
        sinks: list[Any] = []
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.path)))
        if spawn:
            viewer = find_viewer()
            if viewer is None:
                raise RecorderError(f"cannot spawn a viewer: {INSTALL_HINT}")
            rr.spawn(connect=False, executable_path=str(viewer), recording=self._rec)
            sinks.append(rr.GrpcSink("rerun+http://127.0.0.1:9876/proxy"))
        if connect is not None:
            sinks.append(rr.GrpcSink(str(connect)))
        self._rec.set_sinks(*sinks, default_blueprint=blueprint)
        self._rec.send_recording_name(str(recording_id))
        log_world(self._rec, world)
        self._rec.log(ent.ABOUT, rr.TextDocument(
            about_markdown(str(getattr(world, "name", "?")), robot_ids),
            media_type=rr.MediaType.MARKDOWN), static=True)
        log.debug("recording to %s (spawn=%s, connect=%s)", self.path, spawn, connect)

    # ------------------------------------------------------------------ plumbing

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is not None and not self._closed:
            t = max((tr.latest[0] for tr in self._tracks.values() if tr.latest), default=0.0)
            try:
                self.log_event(t, f"run aborted: {exc_type.__name__}: {exc}", level="ERROR")
            except Exception:  # the file matters more than the last message
                log.exception("could not log the abort event")
        self.close()

    @property
    def closed(self) -> bool:
        return self._closed

    def _check_open(self) -> None:
        if self._closed:
            raise RecorderError(f"the recording {self.path} is closed")

    def _at(self, t_s: float | None, step: int | None = None) -> None:
        self._rec.reset_time()
        if t_s is not None:
            self._rec.set_time(ent.SIM_TIME, duration=_check_time(t_s))
        if step is not None:
            self._rec.set_time(ent.STEP, sequence=int(step))

    def _at_metric(self, t_s: float) -> None:
        """Time of a metric or an event: sim time and the fleet's latest vantage step, so
        that plots and the log also follow the ``step`` timeline."""
        self._at(t_s, self._vantages if self._vantages > 0 else None)

    def _log(self, path: str, *archetypes: Any, static: bool = False) -> None:
        self._rec.log(path, *archetypes, static=static)
        self.rows_logged += 1

    def _track(self, robot: int) -> _RobotTrack:
        ent.robot_root(robot)  # validates the id
        if int(robot) not in self._tracks:
            # rho(theta) plots: rerun's 2-D views draw y down; this flip draws rho up.
            self._rec.log(ent.perception_rho_root(robot), rr.Transform3D(scale=[1.0, -1.0, 1.0]),
                          static=True)
            self.rows_logged += 1
        return self._tracks.setdefault(int(robot), _RobotTrack())

    # ------------------------------------------------------------------ robots

    def log_robot(self, robot: int, t_s: float, state: Any, footprint: Any = None) -> None:
        """Log a robot's pose (rate-limited) and extend its trail.

        Parameters
        ----------
        robot : int
        t_s : float, seconds of sim time
        state : object with ``x``, ``y`` (m) and ``yaw`` (rad), or ``(3,)`` array
        footprint : tank config (``length_m``, ``width_m``), ``(length, width)`` m, or a
            radius m; drawn as the body box the first time the robot is seen.
        """
        self._check_open()
        t = _check_time(t_s)
        x, y, yaw = _pose_of(state)
        track = self._track(robot)
        if not track.has_body:
            length, width, height = _footprint_box(footprint)
            self._log(
                ent.robot_body(robot),
                rr.Boxes3D(half_sizes=[[0.5 * length, 0.5 * width, 0.5 * height]],
                           centers=[[0.0, 0.0, 0.5 * height]],
                           colors=[colors.robot_color(robot)], labels=[f"robot {robot}"]),
                static=True,
            )
            track.has_body = True
        if track.latest is not None:
            track.path_length_m += math.hypot(x - track.latest[1], y - track.latest[2])
        track.latest = (t, x, y, yaw)
        if not track.trail or math.hypot(x - track.trail[-1][0], y - track.trail[-1][1]) \
                >= track.trail_spacing:
            track.trail.append((x, y))
            if len(track.trail) > TRAIL_MAX_POINTS:
                # Keep the line's size bounded: every other point, twice the spacing.
                track.trail = track.trail[:-1:2] + track.trail[-1:]
                track.trail_spacing *= 2.0
                track.trail_logged = 0
        if t - track.last_pose_t >= self._pose_period - _EPS_S:
            self._log_pose(robot, track, t, x, y, yaw)
        else:
            track.pending = (t, x, y, yaw)
        if t - track.last_trail_t >= self._trail_period - _EPS_S:
            self._log_trail(robot, track, t)

    def _log_pose(self, robot: int, track: _RobotTrack, t: float, x: float, y: float,
                  yaw: float) -> None:
        self._at(t)
        self._log(ent.robot_base(robot),
                  rr.Transform3D(translation=[x, y, 0.0], quaternion=_yaw_quaternion(yaw)))
        track.last_pose_t = t
        track.pending = None

    def _log_trail(self, robot: int, track: _RobotTrack, t: float | None,
                   step: int | None = None) -> None:
        if len(track.trail) < 2:
            return
        if step is None and len(track.trail) == track.trail_logged:
            return
        xy = list(track.trail)
        if track.latest is not None and tuple(track.latest[1:3]) != xy[-1]:
            xy.append(tuple(track.latest[1:3]))  # the line always ends where the robot is
        pts = np.column_stack((np.asarray(xy), np.full(len(xy), PATH_Z_M)))
        self._at(t, step)
        self._log(ent.robot_trail(robot),
                  rr.LineStrips3D([pts], colors=[colors.robot_color(robot)], radii=0.006))
        track.trail_logged = len(track.trail)
        if t is not None:
            track.last_trail_t = t
        self._log_length(robot, track, t if t is not None else track.latest[0])

    def _log_length(self, robot: int, track: _RobotTrack, t: float) -> None:
        """``metrics/path_length/<id>`` at sim time ``t`` and the fleet's latest step."""
        if track.length_logged != track.path_length_m:
            self._at_metric(t)
            self._log(ent.metric("path_length", robot), rr.Scalars(track.path_length_m))
            track.length_logged = track.path_length_m

    def log_scan(self, robot: int, t_s: float, scan: Any, vis: Any = None) -> None:
        """Log a scan's hits, coloured by range.

        Scans that come with a visibility (taken at a vantage point) are always logged;
        others at most ``scan_rate_hz`` per robot. Every ``lidar_decimation``-th beam.
        """
        self._check_open()
        t = _check_time(t_s)
        track = self._track(robot)
        if vis is None and t - track.last_scan_t < self._scan_period - _EPS_S:
            return
        track.last_scan_t = t
        ranges = np.asarray(scan.ranges, dtype=float)
        keep = np.zeros(ranges.shape, dtype=bool)
        keep[:: self.lidar_decimation] = True
        keep &= np.isfinite(ranges)
        angles = np.asarray(scan.world_angles(), dtype=float)[keep]
        r = ranges[keep]
        x0, y0 = float(scan.pose[0]), float(scan.pose[1])
        pts = np.column_stack(
            (x0 + r * np.cos(angles), y0 + r * np.sin(angles), np.full(r.size, LIDAR_Z_M))
        ).astype(np.float32)
        self._at(t)
        self._log(ent.robot_lidar_raw(robot),
                  rr.Points3D(pts, colors=colors.range_colors(r, float(scan.max_range_m)),
                              radii=0.01))

    # ------------------------------------------------------------------ perception, plans

    def log_visibility(self, robot: int, step: int, t_s: float, vis: Any, *,
                       explored: Sequence[bool] | None = None) -> None:
        """Log one vantage step's perception: polygon, rho curves, horizons, denoised hits.

        Each call is one vantage step of the fleet: the ``step`` timeline advances by one.

        Parameters
        ----------
        step : int
            The robot's own vantage step index (it goes into the text log).
        explored : (k,) bool or None
            Per horizon of ``vis``, whether the planner counts it explored. None: a horizon
            is explored when the last logged map has seen the point just behind its
            occluding point (``is_seen``); without a map, all count unexplored.
        """
        self._check_open()
        t = _check_time(t_s)
        track = self._track(robot)
        self._vantages += 1
        fleet_step = self._vantages
        self._at(None, fleet_step)
        if track.latest is not None:
            _, x, y, yaw = track.latest
            self._log(ent.robot_base(robot),
                      rr.Transform3D(translation=[x, y, 0.0], quaternion=_yaw_quaternion(yaw)))
        self._log_trail(robot, track, t, fleet_step)
        self._at(t, fleet_step)
        flags = None if explored is None else np.asarray(explored, dtype=bool)
        rows, flags = log_perception(self._rec, robot, vis, flags, self._map)
        self.rows_logged += rows
        self._log(ent.metric("open_horizons", robot), rr.Scalars(float(np.count_nonzero(~flags))))
        self._log(ent.EVENTS, rr.TextLog(
            f"step {fleet_step}: robot {robot}, its step {int(step)}: observed "
            f"{len(flags)} horizon(s), {int(np.count_nonzero(~flags))} open",
            level=rr.TextLogLevel.DEBUG))

    @property
    def fleet_step(self) -> int:
        """The fleet's vantage steps logged so far (the latest value of ``step``)."""
        return self._vantages

    def log_decision(self, robot: int, step: int, t_s: float, decision: Any) -> None:
        """Log a planner decision: commanded target, planned path, chosen edge, reason.

        ``step`` is the robot's own step index; the row goes on the fleet's latest
        ``step``. Only the chosen edge is labelled (its kind and curvature)."""
        self._check_open()
        t = _check_time(t_s)
        track = self._track(robot)
        color = colors.robot_color(robot)
        kind = getattr(decision.kind, "value", decision.kind)
        target = np.asarray(decision.target, dtype=float).reshape(2)
        waypoints = np.asarray(decision.waypoints, dtype=float).reshape(-1, 2)
        start = [] if track.latest is None else [track.latest[1:3]]
        path_xy = np.vstack([np.asarray(start, dtype=float).reshape(-1, 2), waypoints])
        self._at(t, self._vantages)
        self._log(ent.robot_target(robot),
                  rr.Points3D([[target[0], target[1], PATH_Z_M]], colors=[color], radii=0.04))
        self._log(ent.robot_path(robot),
                  rr.LineStrips3D([np.column_stack((path_xy, np.full(len(path_xy), PATH_Z_M)))],
                                  colors=[color], radii=0.01))
        edge = getattr(decision, "edge", None)
        if edge is not None and track.latest is not None:
            near = np.asarray(edge.near, dtype=float).reshape(2)
            x, y = track.latest[1:3]
            self._log(ent.perception_edge(robot),
                      rr.Arrows3D(origins=[[x, y, PATH_Z_M]],
                                  vectors=[[near[0] - x, near[1] - y, 0.0]],
                                  colors=[color], radii=0.012,
                                  labels=[f"{kind} k={float(edge.curvature):+.2f}/m"]))
        else:
            self._log(ent.perception_edge(robot), rr.Clear(recursive=False))
        where = f"({target[0]:.2f}, {target[1]:.2f})"
        edge_txt = ""
        if edge is not None:
            edge_txt = (f" edge theta={float(edge.theta):+.3f} rad"
                        f" kappa={float(edge.curvature):+.3g}/m")
        self._log(ent.EVENTS, rr.TextLog(
            f"step {self._vantages}: robot {robot}, its step {int(step)}: {kind} -> "
            f"{where}{edge_txt}: {decision.reason}",
            level=rr.TextLogLevel.INFO))

    def log_target(self, robot: int, t_s: float, xy: Any) -> None:
        """Log a commanded target ``(x, y)`` metres without a decision (e.g. from telemetry)."""
        self._check_open()
        target = np.asarray(xy, dtype=float).reshape(2)
        self._track(robot)
        self._at(_check_time(t_s))
        self._log(ent.robot_target(robot),
                  rr.Points3D([[target[0], target[1], PATH_Z_M]],
                              colors=[colors.robot_color(robot)], radii=0.04))

    def log_map(self, step: int | None, t_s: float, explored_map: Any) -> None:
        """Log the explored map as a grid (free / occupied / unknown; see ``mapgrid``).

        ``step``: the fleet's vantage step the map follows; None: the latest logged.
        """
        self._check_open()
        t = _check_time(t_s)
        step = self._vantages if step is None else int(step)
        codes = mapgrid.encode(explored_map)
        xmin, ymin, _, _ = mapgrid.map_bounds(explored_map)
        res = mapgrid.map_resolution(explored_map)
        height, width = codes.shape
        self._at(t, step)
        self._log(ent.MAP_GRID, rr.GridMap(
            data=mapgrid.to_image(codes).tobytes(),
            format=rr.components.ImageFormat(width=width, height=height, color_model="L",
                                             channel_datatype="U8"),
            cell_size=res, translation=[xmin, ymin, 0.0],
            colormap=rr.components.Colormap.RvizMap, opacity=0.6,
        ))
        self._map = explored_map

    # ------------------------------------------------------------------ metrics, events

    def log_metrics(self, t_s: float, **scalars: float | Mapping[int, float] | None) -> None:
        """Log scalars as time series: ``name=value`` to ``metrics/<name>``, and
        ``name={robot: value}`` to ``metrics/<name>/<robot>``; None and NaN are skipped."""
        self._check_open()
        t = _check_time(t_s)
        self._at_metric(t)
        for name, value in sorted(scalars.items()):
            if isinstance(value, Mapping):
                for robot, v in sorted(value.items()):
                    self._scalar(ent.metric(name, int(robot)), v)
            else:
                self._scalar(ent.metric(name), value)

    def _scalar(self, path: str, value: Any) -> None:
        if value is None:
            return
        v = float(value)
        if math.isnan(v):
            return
        self._log(path, rr.Scalars(v))

    def log_link(self, robot: int, t_s: float, *, loss: float | None = None,
                 latency_s: float | None = None) -> None:
        """Log a robot's link quality: ``loss`` fraction of packets lost, one-way
        ``latency_s`` seconds (logged in milliseconds)."""
        self._check_open()
        self._at_metric(_check_time(t_s))
        self._scalar(ent.link_loss(robot), loss)
        if latency_s is not None:
            self._scalar(ent.link_latency(robot), 1000.0 * float(latency_s))

    def log_event(self, t_s: float, text: str, level: str = "INFO", *,
                  step: int | None = None) -> None:
        """Add a line to the text log (retries, failsafes, lost robots, backtracks...)."""
        self._check_open()
        key = str(level).upper()
        if key not in _LEVELS:
            raise ValueError(f"log level must be one of {sorted(_LEVELS)}, got {level!r}")
        if step is None:
            self._at_metric(_check_time(t_s))
        else:
            self._at(_check_time(t_s), step)
        self._log(ent.EVENTS, rr.TextLog(str(text), level=_LEVELS[key]))

    def log_station_event(self, event: Any) -> None:
        """Log a :class:`fleet.station.StationEvent`: a decision as :meth:`log_decision`,
        anything else (retries, failsafes, lost robots...) as a text-log line."""
        kind = getattr(event.kind, "value", event.kind)
        robot = event.robot
        decision = getattr(event, "decision", None)
        if decision is not None and robot is not None:
            self.log_decision(robot, int(getattr(decision, "step", 0)), event.t_s, decision)
            return
        who = "station" if robot is None else f"robot {robot}"
        self.log_event(event.t_s, f"{who}: {kind}: {event.text}",
                       level=getattr(event, "level", "INFO"))

    # ------------------------------------------------------------------ the end

    def close(self) -> None:
        """Log every robot's last pose and trail, then finish the file (idempotent)."""
        if self._closed:
            return
        try:
            for robot, track in sorted(self._tracks.items()):
                if track.pending is not None:
                    self._log_pose(robot, track, *track.pending)
                if track.latest is not None:
                    self._log_trail(robot, track, track.latest[0])
                    self._log_length(robot, track, track.latest[0])
        finally:
            self._closed = True
            try:
                self._rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            except RuntimeError as exc:  # an unreachable viewer must not hold the run
                if self.path is not None and "file" in str(exc).lower():  # the file sink died
                    self._rec.disconnect()
                    raise file_error(self.path, detail=str(exc)) from None
                log.warning("recording: a live viewer did not take the data: %s", exc)
            self._rec.disconnect()
            log.debug("recording closed: %s (%d rows)", self.path, self.rows_logged)
