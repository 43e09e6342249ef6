"""The ground side: discovers vehicles, turns telemetry into scans, runs a planner, commands.

``Station(planner, link_end, config)``; call ``station.update(t_s)`` with sim time (as often
as the vehicles, or at 50 Hz or more). It speaks only MAVLink over ``link_end``, so the same
station drives simulated vehicles on a :class:`fleet.link.SimLink` or real ones over a
:class:`fleet.link.UrlLink`.

Robot index ``r`` of the planner is vehicle system id ``r + 1``.

What it does each update
------------------------
1. Reads telemetry: heartbeats (discovery, mode, armed), ``COMMAND_ACK``,
   ``POSITION_TARGET_LOCAL_NED`` (a target was accepted), ``STATUSTEXT``, and poses and scans
   through :class:`TelemetryDecoder`.
2. Sends its own heartbeat at 1 Hz as system 255.
3. Per robot: declares it lost when its heartbeat has been silent ``lost_timeout_s``
   (``planner.remove_robot``); puts it in GUIDED and arms it (``COMMAND_LONG``, retried);
   sends targets (``SET_POSITION_TARGET_LOCAL_NED``, ``MAV_FRAME_LOCAL_NED``, type mask 3580),
   one waypoint at a time when ``follow_waypoints``.
4. On each pose sample as it is decoded (not once an update), and only on samples the
   vehicle took after its answer to the current target (``time_boot_ms``): intermediate
   waypoints are passed within ``waypoint_tolerance_m``; the robot has arrived within
   ``arrival_tolerance_m`` of the final target and at rest; a robot at rest short of its
   target for ``stall_timeout_s`` of the vehicle's time, or one that reports "Stopped
   short", is treated as arrived where it stands.
5. After arrival it waits for a complete scan taken at rest where the robot came to rest,
   no earlier than the arriving pose on the vehicle's clock (asking the vehicle every
   ``scan_request_s`` to send its newest scan again, which fills in messages lost on the
   way), and marks the robot ready. When a robot comes to rest, the others' scans not yet
   handed over are set aside for ones taken after it (``wait_for_teammates``). Once no
   live robot is on its way or waiting for its scan, the accepted scans go to ``planner.observe`` in robot order
   (``observe_together``), and ``planner.next_targets(ready)`` is asked after every new
   observation and lost robot.

Times of the vehicles (poses, scans, target answers) are never compared with the
station's own clock: behind a real link the two start at different moments. So which
scan is a robot's observation, and what the planner is told in which order, depend only on
what each vehicle sent, not on how its messages were delayed or batched on the way.

A vehicle that refuses a target because it is not GUIDED or not armed (a failsafe HOLD)
is put back in GUIDED, armed, and sent the target again; any other refusal ends the move
where the robot stands (it observes from there and the planner decides again). A robot
declared lost stays lost (the planner cannot take it back).

Every command is resent after ``command_timeout_s`` without its answer, up to
``command_tries`` sends in all (the MAVLink command protocol's 1.5 s and 5 tries); targets
count as answered by the vehicle's ``POSITION_TARGET_LOCAL_NED`` echo, or refused by a
``STATUSTEXT`` starting with "Target refused". What happened is appended to
:attr:`Station.events` (:class:`StationEvent`).
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Collection
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from fleet.frames import enu_to_ned, ned_to_enu, yaw_ned_to_enu
from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import (
    STATION_COMPID,
    STATION_SYSID,
    TYPE_MASK_POSITION_XY,
    VEHICLE_COMPID,
    Every,
    RoverMode,
    mavlink,
    messages_per_scan,
    messages_to_sectors,
    time_boot_ms,
)
from fleet.signing import SigningConfig
from fleet.tlog import TlogWriter
from perception.scan import Scan

log = logging.getLogger(__name__)


# ======================================================================================
# Telemetry decoding (also used to replay a telemetry.tlog)
# ======================================================================================


@dataclass(frozen=True)
class PoseSample:
    """A vehicle pose from telemetry, ENU world frame.

    ``x, y`` m; ``yaw`` rad CCW from +x; ``vx, vy`` m/s; ``omega`` rad/s CCW; ``t_s`` the
    vehicle's sim time of the sample.
    """

    sysid: int
    t_s: float
    x: float
    y: float
    yaw: float
    vx: float
    vy: float
    omega: float

    @property
    def xy(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def pose(self) -> np.ndarray:
        """``(3,)`` ``(x, y, yaw)``."""
        return np.array([self.x, self.y, self.yaw])


@dataclass(frozen=True)
class ScanSample:
    """A reassembled scan of vehicle ``sysid`` with the pose it was taken from."""

    sysid: int
    scan: Scan


class TelemetryDecoder:
    """Poses and scans from decoded MAVLink messages, for any number of vehicles.

    Feed it every message (from a link, or from ``mavutil.mavlink_connection("x.tlog")``);
    :meth:`feed` returns the :class:`PoseSample` / :class:`ScanSample` it completes.

    Poses combine ``LOCAL_POSITION_NED`` (position, velocity) and ``ATTITUDE`` (heading,
    yaw rate) of the nearest ``time_boot_ms`` (within ``match_s``). Scans are reassembled
    from ``OBSTACLE_DISTANCE`` messages sharing a ``time_usec`` (layout in
    :mod:`fleet.mavlink_profile`); a scan is emitted once all its messages are in (from one
    sending or several: a vehicle asked with ``MAV_CMD_REQUEST_MESSAGE`` sends its last scan
    again). Up to ``max_open`` scans per vehicle may be partly received at once; a scan is
    discarded (counted in ``incomplete_scans``) when it falls out of those, or when a newer
    one completes first; messages of a scan older than the last complete one are dropped. A scan gets the pose nearest its time (within
    ``match_s``), or is discarded (``scans_without_pose``).
    """

    def __init__(self, *, history: int = 64, match_s: float = 0.25, max_open: int = 3) -> None:
        self.match_s = match_s
        self.max_open = max_open
        self._history = history
        self._positions: dict[int, deque] = {}
        self._attitudes: dict[int, deque] = {}
        self._latest: dict[int, PoseSample] = {}
        self._open: dict[int, dict[int, dict[float, Any]]] = {}
        self._last_scan_us: dict[int, int] = {}
        self.complete_scans = 0
        self.incomplete_scans = 0
        self.malformed_scans = 0
        self.scans_without_pose = 0
        self.late_scan_messages = 0

    def latest_pose(self, sysid: int) -> PoseSample | None:
        return self._latest.get(sysid)

    def pose_at(self, sysid: int, t_s: float) -> PoseSample | None:
        """The pose sample nearest sim time ``t_s`` (``None`` if none within ``match_s``)."""
        pos = self._nearest(self._positions.get(sysid), t_s)
        if pos is None:
            return None
        att = self._nearest(self._attitudes.get(sysid), pos[0])
        if att is None:
            return None
        t, n, e, vn, ve = pos
        _, yaw_ned, yawspeed = att
        x, y = (float(c) for c in ned_to_enu(np.array([n, e])))
        vx, vy = (float(c) for c in ned_to_enu(np.array([vn, ve])))
        return PoseSample(sysid, t, x, y, float(yaw_ned_to_enu(yaw_ned)), vx, vy, -yawspeed)

    def _nearest(self, samples: deque | None, t_s: float) -> tuple | None:
        if not samples:
            return None
        best = min(samples, key=lambda s: abs(s[0] - t_s))
        return best if abs(best[0] - t_s) <= self.match_s else None

    def feed(self, msg: Any) -> list[PoseSample | ScanSample]:
        kind = msg.get_type()
        sysid = msg.get_srcSystem()
        if kind == "LOCAL_POSITION_NED":
            values = (msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.vx, msg.vy)
            if not all(math.isfinite(v) for v in values):
                return []
            self._positions.setdefault(sysid, deque(maxlen=self._history)).append(values)
            return self._refresh(sysid, values[0])
        if kind == "ATTITUDE":
            values = (msg.time_boot_ms / 1000.0, msg.yaw, msg.yawspeed)
            if not all(math.isfinite(v) for v in values):
                return []
            self._attitudes.setdefault(sysid, deque(maxlen=self._history)).append(values)
            return self._refresh(sysid, values[0])
        if kind == "OBSTACLE_DISTANCE":
            return self._scan_part(sysid, msg)
        return []

    def _refresh(self, sysid: int, t_s: float) -> list[PoseSample | ScanSample]:
        pose = self.pose_at(sysid, t_s)
        if pose is None:
            return []
        latest = self._latest.get(sysid)
        if latest is None or pose.t_s >= latest.t_s:
            self._latest[sysid] = pose
            return [pose]
        return []

    def _scan_part(self, sysid: int, msg: Any) -> list[PoseSample | ScanSample]:
        t_us = int(msg.time_usec)
        if t_us <= self._last_scan_us.get(sysid, -1):
            self.late_scan_messages += 1  # a duplicate, or a part of a scan already superseded
            return []
        groups = self._open.setdefault(sysid, {})
        parts = groups.get(t_us)
        if parts is None:
            parts = groups[t_us] = {}
            while len(groups) > self.max_open:
                del groups[min(groups)]
                self.incomplete_scans += 1
        parts.setdefault(float(msg.angle_offset), msg)
        try:
            need = messages_per_scan(msg)
        except ValueError:
            self.malformed_scans += 1
            del groups[t_us]
            return []
        if len(parts) < need:
            return []
        # complete: older scans still open can only be superseded now
        for old in [k for k in groups if k <= t_us]:
            if old != t_us:
                self.incomplete_scans += 1
            del groups[old]
        self._last_scan_us[sysid] = t_us
        try:
            sectors = messages_to_sectors(list(parts.values()))
        except ValueError as exc:
            log.debug("vehicle %d: scan at %d us discarded: %s", sysid, t_us, exc)
            self.malformed_scans += 1
            return []
        pose = self.pose_at(sysid, sectors.t_s)
        if pose is None:
            self.scans_without_pose += 1
            return []
        scan = Scan(
            angles=sectors.angles, ranges=sectors.ranges, pose=pose.pose, t_s=sectors.t_s,
            max_range_m=sectors.max_range_m, min_range_m=sectors.min_range_m,
        )
        self.complete_scans += 1
        return [ScanSample(sysid, scan)]

    def open_scans(self, sysid: int) -> int:
        """How many scans of ``sysid`` are partly received."""
        return len(self._open.get(sysid, {}))

    def counts(self) -> dict[str, int]:
        return {
            "scans_complete": self.complete_scans,
            "scans_incomplete": self.incomplete_scans,
            "scans_malformed": self.malformed_scans,
            "scans_without_pose": self.scans_without_pose,
            "scan_messages_late": self.late_scan_messages,
        }


# ======================================================================================
# Station
# ======================================================================================


class EventKind(str, Enum):
    """What a :class:`StationEvent` reports."""

    DISCOVERED = "discovered"
    MODE = "mode"
    ARMED = "armed"
    COMMAND_RETRY = "command_retry"
    COMMAND_FAILED = "command_failed"
    COMMAND_REJECTED = "command_rejected"
    TARGET_SENT = "target_sent"
    TARGET_ACCEPTED = "target_accepted"
    TARGET_REFUSED = "target_refused"
    ARRIVED = "arrived"
    STALLED = "stalled"
    OBSERVED = "observed"
    DECISION = "decision"
    FAILSAFE = "failsafe"
    LOST = "lost"
    VEHICLE_TEXT = "vehicle_text"
    DONE = "done"


@dataclass(frozen=True)
class StationEvent:
    """Something the station saw or did: sim time, kind, robot index (or None), text."""

    t_s: float
    kind: EventKind
    robot: int | None
    text: str
    decision: Any = None
    level: str = "INFO"


class Phase(str, Enum):
    """Where a robot is in the observe / plan / move cycle."""

    AWAIT_SCAN = "await_scan"
    READY = "ready"
    MOVING = "moving"
    LOST = "lost"


@dataclass(frozen=True)
class StationConfig:
    """Settings of the station (times are sim seconds).

    Attributes
    ----------
    n_robots : int or None
        Robots expected (system ids 1..n). Planning starts when all have been heard, or
        ``discovery_timeout_s`` after the first was heard, with those heard (the others are
        declared lost). ``None``: whoever is heard within ``discovery_timeout_s`` of the
        first. (Timed from the first vehicle, not from the station's start, so that a
        station may be started long before its vehicles.)
    command_timeout_s, command_tries : float, int
        Resend a command after this long without answer, up to this many sends in all.
    lost_timeout_s : float
        Heartbeat silence after which a robot is lost.
    arrival_tolerance_m, waypoint_tolerance_m : float
        Distance to the final target / an intermediate waypoint that counts as reached.
    rest_speed_mps, rest_omega_radps : float
        Below both the robot is at rest.
    stall_timeout_s : float
        At rest short of the target this long: treated as arrived where it stands.
    follow_waypoints : bool
        Send the decision's waypoints one by one (else only its target).
    observe_together : bool
        Hand the accepted scans to ``planner.observe`` only once no live robot is on its
        way or waiting for its scan, all at once in robot order. Both turn modes of the
        planning package decide only then anyway (concurrent: when every robot has
        observed; sequential: when nobody is on the way), so no decision comes later; what
        this fixes is the *order* of the observations, which the planner's horizon book
        depends on: it no longer follows which robot's scan happened to arrive first.
        ``False``: each scan as soon as it is accepted, for planners that dispatch robots
        one at a time as they come in.
    wait_for_teammates : bool
        When a robot comes to rest, the scans of the others not yet handed to the planner
        are set aside: each of them waits for a scan taken no earlier than its first pose
        received after that, so that no observation shows a teammate half way through its
        move (a chassis where it will not stay) and the fleet's observations of a round
        see the same world however the link delayed each robot's commands. A choice:
        "after" is judged by receipt at the station, never by comparing two vehicles'
        clocks, which need not agree; a pose received after the arrival was sent after it
        when both robots' links have the same latency (jitter can blur it).
    scan_request_s : float
        While a robot at rest waits for a complete scan, ask it this often
        (``MAV_CMD_REQUEST_MESSAGE`` for ``OBSTACLE_DISTANCE``) to send its newest scan
        again, so that messages lost on the way are filled in.

    With the defaults (1 Hz heartbeat, the vehicles' 1.5 s failsafe), one lost station
    heartbeat puts a vehicle in HOLD; the station puts it back in GUIDED and resends its
    target, but on a lossy link a faster ``heartbeat_rate_hz`` saves those stops.
    signing : SigningConfig or None
    """

    n_robots: int | None = None
    sysid: int = STATION_SYSID
    heartbeat_rate_hz: float = 1.0
    command_timeout_s: float = 1.5
    command_tries: int = 5
    lost_timeout_s: float = 5.0
    discovery_timeout_s: float = 5.0
    arrival_tolerance_m: float = 0.15
    waypoint_tolerance_m: float = 0.3
    rest_speed_mps: float = 0.03
    rest_omega_radps: float = 0.05
    stall_timeout_s: float = 4.0
    follow_waypoints: bool = True
    observe_together: bool = True
    wait_for_teammates: bool = True
    scan_request_s: float = 1.0
    signing: SigningConfig | None = None

    def __post_init__(self) -> None:
        if self.n_robots is not None and not 1 <= self.n_robots <= 254:
            raise ValueError(f"StationConfig.n_robots must be in 1..254 or None, got {self.n_robots}")
        if not 1 <= self.sysid <= 255:
            raise ValueError(f"StationConfig.sysid must be in 1..255, got {self.sysid}")
        if self.command_tries < 1:
            raise ValueError(f"StationConfig.command_tries must be >= 1, got {self.command_tries}")
        for name in ("heartbeat_rate_hz", "command_timeout_s", "lost_timeout_s", "arrival_tolerance_m",
                     "waypoint_tolerance_m", "rest_speed_mps", "rest_omega_radps", "stall_timeout_s",
                     "scan_request_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"StationConfig.{name} must be finite and > 0, got {value!r}")
        if not self.discovery_timeout_s >= 0:
            raise ValueError(f"StationConfig.discovery_timeout_s must be >= 0, got {self.discovery_timeout_s}")


@dataclass
class _Pending:
    """A command waiting for its answer."""

    sysid: int
    key: tuple  # ("cmd", command id) or ("target", x, y)
    msg: Any
    last_sent_s: float
    tries: int = 1


@dataclass
class RobotTrack:
    """What the station knows about one robot."""

    sysid: int
    robot: int
    phase: Phase = Phase.AWAIT_SCAN
    mode: int | None = None
    armed: bool = False
    last_heartbeat_s: float = 0.0
    pose: PoseSample | None = None
    scan: Scan | None = None
    observation: Scan | None = None  # accepted, not yet handed to the planner
    arrived_s: float = -math.inf  # vehicle clock: the pose sample that showed arrival
    await_since_s: float = 0.0  # station clock: when the wait for a scan began
    decision: Any = None
    waypoints: list[np.ndarray] = field(default_factory=list)
    target_sent: bool = False
    target_accepted: bool = False
    rest_since_s: float | None = None
    observations: int = 0
    settle_until_s: dict[int, float] = field(default_factory=dict)
    scan_requested_s: float = -math.inf
    moved_s: float = -math.inf  # vehicle clock: when it took the current target
    rest_xy: np.ndarray | None = None
    fresh: bool = False  # a teammate came to rest since: wait for a pose received after that

    @property
    def goal(self) -> np.ndarray | None:
        return self.waypoints[0] if self.waypoints else None

    @property
    def guided_and_armed(self) -> bool:
        return self.armed and self.mode == RoverMode.GUIDED


def planner_end(planner: Any) -> dict[str, Any]:
    """``{"reason", "left_open", "work"}``: why ``planner`` is done, how many listed horizons
    it leaves unexplored, and the work its map still holds (``WorkLeft.as_dict`` and its
    one-line description), each None where the planner does not say."""
    judge = getattr(planner, "work_left", None)
    w = judge() if callable(judge) else None
    left = None if w is None else dict(w.as_dict(), text=w.describe())
    return {"reason": getattr(planner, "done_reason", None),
            "left_open": getattr(planner, "left_open", None), "work": left}


def describe_end(end: dict[str, Any]) -> str:
    """``end`` of :func:`planner_end` in words, e.g. ``unreachable: 1 frontier cluster(s),
    0.40 m of frontier, 1 unreachable: (1.20, 0.35) 0.40 m`` ("" when the planner does not
    say why)."""
    if end.get("reason") is None:
        return ""
    work = end.get("work") or {}
    text = work.get("text") if end["reason"] != "finished" else None
    return f"{end['reason']}: {text}" if text else str(end["reason"])


def done_text(planner: Any) -> str:
    """The text of the DONE event: ``planner done``, with :func:`describe_end` in brackets
    when the planner says why."""
    why = describe_end(planner_end(planner))
    return f"planner done ({why})" if why else "planner done"


def _mode_name(number: int) -> str:
    try:
        return RoverMode(number).name
    except ValueError:
        return str(number)


#: The resolution of a pose's time (``time_boot_ms``), seconds.
POSE_TIME_QUANTUM_S = 1e-3


class Station:
    """The ground station (see the module docstring).

    Parameters
    ----------
    planner : planning.Planner
        Any planner (``observe``, ``next_targets``, ``remove_robot``, ``done``).
    link_end : Link
        The station's end of the link.
    config : StationConfig or None
    tlog : TlogWriter or None
        Every packet sent and every well-formed packet received is written to it.
    """

    def __init__(self, planner: Any, link_end: object, config: StationConfig | None = None,
                 *, tlog: TlogWriter | None = None) -> None:
        self.planner = planner
        self.config = config or StationConfig()
        self.mav = MavEndpoint(link_end, self.config.sysid, STATION_COMPID,
                               signing=self.config.signing, tlog=tlog)
        self.decoder = TelemetryDecoder()
        self.robots: dict[int, RobotTrack] = {}
        self.events: list[StationEvent] = []
        self._pending: list[_Pending] = []
        self._t_s = 0.0
        self._start_s: float | None = None
        self._hb = Every(self.config.heartbeat_rate_hz)
        self._planning = False
        self._asked: frozenset[int] | None = None
        self._done_reported = False
        self._counts = dict.fromkeys(
            ("commands_sent", "command_retries", "command_failures", "command_rejections",
             "targets_sent", "targets_accepted", "targets_refused", "observations",
             "decisions", "arrivals", "stalls", "scan_requests", "observations_retaken"), 0)

    # ------------------------------------------------------------------ public
    @property
    def done(self) -> bool:
        """The planner is done, or every robot is lost."""
        if self._planning and self.robots and all(r.phase == Phase.LOST for r in self.robots.values()):
            return True
        return bool(self._planning and self.planner.done)

    @property
    def t_s(self) -> float:
        return self._t_s

    def live_robots(self) -> list[int]:
        return sorted(r.robot for r in self.robots.values() if r.phase != Phase.LOST)

    def lost_robots(self) -> list[int]:
        return sorted(r.robot for r in self.robots.values() if r.phase == Phase.LOST)

    def stats(self) -> dict[str, Any]:
        """Counters of commands, targets, observations, scans and the link endpoint."""
        return {
            **self._counts,
            "robots_seen": len(self.robots),
            "robots_lost": len(self.lost_robots()),
            **self.decoder.counts(),
            **self.mav.counts(),
        }

    def update(self, t_s: float) -> None:
        """One station step at sim time ``t_s``."""
        self._t_s = t = float(t_s)
        for msg in self.mav.poll(t):
            self._handle(msg)
        if self._hb.due(t):
            self._send(mavlink.MAVLink_heartbeat_message(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3))
        self._retry()
        self._check_discovery()
        for track in list(self.robots.values()):
            self._manage(track)
        self._plan()
        if not self._done_reported and self.done:
            self._done_reported = True
            self._event(EventKind.DONE, None, done_text(self.planner) if self.planner.done else "every robot is lost")

    # ------------------------------------------------------------------ internals
    def _event(self, kind: EventKind, robot: int | None, text: str, *, decision: Any = None,
               level: str = "INFO") -> None:
        self.events.append(StationEvent(self._t_s, kind, robot, text, decision, level))
        log.info("t=%.2f robot %s %s: %s", self._t_s, robot, kind.value, text)

    def _send(self, msg: Any) -> None:
        self.mav.send(msg, self._t_s)

    def _command(self, track: RobotTrack, key: tuple, msg: Any) -> None:
        if any(p.sysid == track.sysid and p.key[0] == key[0] and (key[0] == "target" or p.key == key)
               for p in self._pending):
            return
        self._pending.append(_Pending(track.sysid, key, msg, self._t_s))
        self._counts["commands_sent"] += 1
        self._send(msg)

    def _resolve(self, sysid: int, key_kind: str, match: Any) -> _Pending | None:
        for p in self._pending:
            if p.sysid == sysid and p.key[0] == key_kind and match(p):
                self._pending.remove(p)
                return p
        return None

    def _retry(self) -> None:
        cfg = self.config
        for p in list(self._pending):
            if self._t_s - p.last_sent_s < cfg.command_timeout_s - 1e-9:
                continue
            track = self.robots.get(p.sysid)
            if p.tries >= cfg.command_tries:
                self._pending.remove(p)
                self._counts["command_failures"] += 1
                self._event(EventKind.COMMAND_FAILED, track.robot if track else None,
                            f"{p.msg.get_type()} {p.key} unanswered after {p.tries} tries", level="WARN")
                if track is not None and p.key[0] == "target" and track.phase == Phase.MOVING:
                    if track.pose is not None and not self._at_rest(track.pose):
                        # No echo, but the robot is on its way (an autopilot that does not
                        # echo targets, or echoes lost): follow it by telemetry.
                        track.target_accepted = True
                        track.moved_s = track.pose.t_s
                    else:
                        track.target_sent = False
                        self._abandon_move(track, "target never acknowledged")
                continue
            p.tries += 1
            p.last_sent_s = self._t_s
            if p.msg.get_type() == "COMMAND_LONG":
                p.msg.confirmation = min(p.tries - 1, 255)  # as the command protocol asks
            self._counts["command_retries"] += 1
            self._event(EventKind.COMMAND_RETRY, track.robot if track else None,
                        f"{p.msg.get_type()} {p.key} try {p.tries}")
            self._send(p.msg)

    # ------------------------------------------------------------------ receiving
    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        sysid = msg.get_srcSystem()
        if kind == "HEARTBEAT":
            self._heartbeat(msg)
            return
        track = self.robots.get(sysid)
        if track is None or track.phase == Phase.LOST:
            return
        for sample in self.decoder.feed(msg):
            if isinstance(sample, PoseSample):
                track.pose = sample
                if track.fresh:
                    track.fresh = False
                    track.arrived_s = max(track.arrived_s, sample.t_s)
                self._progress(track, sample)
            else:
                self._scan(track, sample.scan)
        if kind == "COMMAND_ACK":
            if msg.target_system not in (0, self.config.sysid):
                return
            p = self._resolve(sysid, "cmd", lambda p: p.key[1] == msg.command)
            if p is not None and msg.result == mavlink.MAV_RESULT_ACCEPTED:
                # Believe the ack until the next heartbeats confirm it, and do not reissue
                # the command meanwhile.
                track.settle_until_s[msg.command] = self._t_s + self.config.command_timeout_s
                if msg.command == mavlink.MAV_CMD_DO_SET_MODE and track.mode != int(p.msg.param2):
                    track.mode = int(p.msg.param2)
                    self._event(EventKind.MODE, track.robot, f"{_mode_name(track.mode)} (acknowledged)")
                elif msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and track.armed != bool(p.msg.param1):
                    track.armed = bool(p.msg.param1)
                    self._event(EventKind.ARMED, track.robot, "armed (acknowledged)" if track.armed else "disarmed")
            elif p is not None:
                self._counts["command_rejections"] += 1
                self._event(EventKind.COMMAND_REJECTED, track.robot,
                            f"command {msg.command} result {msg.result}", level="WARN")
        elif kind == "POSITION_TARGET_LOCAL_NED":
            x, y = (float(c) for c in ned_to_enu(np.array([msg.x, msg.y])))
            p = self._resolve(sysid, "target",
                              lambda p: math.hypot(p.key[1] - x, p.key[2] - y) < 0.01)
            if p is not None:
                track.target_accepted = True
                track.moved_s = msg.time_boot_ms / 1000.0  # the vehicle's clock
                self._counts["targets_accepted"] += 1
                self._event(EventKind.TARGET_ACCEPTED, track.robot, f"({x:.2f}, {y:.2f})")
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else bytes(msg.text).decode("ascii", "replace")
            self._event(EventKind.VEHICLE_TEXT, track.robot, text)
            if text.startswith("Stopped short") and track.phase == Phase.MOVING and track.pose is not None:
                self._counts["stalls"] += 1
                self._event(EventKind.STALLED, track.robot, text, level="WARN")
                self._finish_move(track, track.pose.t_s)
            if text.startswith("Target refused"):
                p = self._resolve(sysid, "target", lambda p: True)
                if p is not None and track.phase == Phase.MOVING:
                    self._counts["targets_refused"] += 1
                    self._event(EventKind.TARGET_REFUSED, track.robot, text, level="WARN")
                    track.target_sent = False
                    if "GUIDED" in text or "disarmed" in text:
                        # it fell back to HOLD (failsafe) or was disarmed: the target is
                        # sent again once the vehicle is GUIDED and armed again
                        track.mode = None if "GUIDED" in text else track.mode
                        track.armed = False if "disarmed" in text else track.armed
                    else:
                        self._abandon_move(track, "target refused")

    def _heartbeat(self, msg: Any) -> None:
        sysid = msg.get_srcSystem()
        if msg.type == mavlink.MAV_TYPE_GCS or msg.get_srcComponent() != VEHICLE_COMPID:
            return
        if not 1 <= sysid <= 254:
            return
        n = self.config.n_robots
        if n is not None and sysid > n:
            return
        track = self.robots.get(sysid)
        if track is None:
            if self._planning and n is None:
                return  # late arrivals are not added to a running plan
            track = RobotTrack(sysid=sysid, robot=sysid - 1, last_heartbeat_s=self._t_s,
                               await_since_s=self._t_s)
            self.robots[sysid] = track
            self._event(EventKind.DISCOVERED, track.robot, f"system {sysid} type {msg.type}")
            # ArduPilot streams telemetry only when asked; simulated vehicles ignore this.
            self._send(mavlink.MAVLink_request_data_stream_message(
                sysid, VEHICLE_COMPID, mavlink.MAV_DATA_STREAM_ALL, 10, 1))
        if track.phase == Phase.LOST:
            return
        track.last_heartbeat_s = self._t_s
        armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        if msg.custom_mode != track.mode:
            was_guided = track.mode == RoverMode.GUIDED
            track.mode = int(msg.custom_mode)
            name = _mode_name(track.mode)
            self._event(EventKind.MODE, track.robot, name)
            if was_guided and track.phase == Phase.MOVING:
                self._event(EventKind.FAILSAFE, track.robot, f"left GUIDED for {name}", level="WARN")
                track.target_sent = False  # resend once it is GUIDED again
        if armed != track.armed:
            track.armed = armed
            self._event(EventKind.ARMED, track.robot, "armed" if armed else "disarmed")
            if not armed and track.phase == Phase.MOVING:
                track.target_sent = False

    def _scan(self, track: RobotTrack, scan: Scan) -> None:
        track.scan = scan
        # The first complete scan taken at rest, where the robot came to rest, no earlier
        # (on the vehicle's clock) than the pose that showed the arrival: which scan that is
        # depends on the vehicle's messages alone, not on how they were batched in transit.
        # (pose times come in whole milliseconds, scan times in microseconds)
        if track.phase != Phase.AWAIT_SCAN or track.fresh or scan.t_s < track.arrived_s - POSE_TIME_QUANTUM_S:
            return
        pose = self.decoder.pose_at(track.sysid, scan.t_s)
        if pose is None or not self._at_rest(pose):
            return
        if track.rest_xy is not None and float(np.hypot(*(pose.xy - track.rest_xy))) > self.config.arrival_tolerance_m:
            return
        track.observation = scan
        track.phase = Phase.READY
        self._event(EventKind.OBSERVED, track.robot, f"scan at {scan.t_s:.2f} s from ({scan.pose[0]:.2f}, {scan.pose[1]:.2f})")

    # ------------------------------------------------------------------ robots
    def _at_rest(self, pose: PoseSample) -> bool:
        return pose.speed < self.config.rest_speed_mps and abs(pose.omega) < self.config.rest_omega_radps

    def _check_discovery(self) -> None:
        if self._planning:
            return
        n = self.config.n_robots
        if self._start_s is None:
            if not self.robots:
                return
            self._start_s = self._t_s  # the first vehicle heard starts the discovery wait
        waited = self._t_s - self._start_s
        if n is not None and len(self.robots) == n:
            self._planning = True
        elif waited >= self.config.discovery_timeout_s and self.robots:
            self._planning = True
            if n is not None:
                for sysid in range(1, n + 1):
                    if sysid not in self.robots:
                        track = RobotTrack(sysid=sysid, robot=sysid - 1, phase=Phase.LOST)
                        self.robots[sysid] = track
                        self.planner.remove_robot(track.robot)
                        self._event(EventKind.LOST, track.robot, "never heard", level="WARN")

    def _manage(self, track: RobotTrack) -> None:
        if track.phase == Phase.LOST:
            return
        cfg = self.config
        if self._t_s - track.last_heartbeat_s > cfg.lost_timeout_s:
            track.phase = Phase.LOST
            self._pending = [p for p in self._pending if p.sysid != track.sysid]
            self.planner.remove_robot(track.robot)
            self._asked = None
            self._event(EventKind.LOST, track.robot,
                        f"no heartbeat for {self._t_s - track.last_heartbeat_s:.1f} s", level="WARN")
            return
        if track.mode is None:
            return
        settle = track.settle_until_s
        if track.mode != RoverMode.GUIDED:
            if self._t_s >= settle.get(mavlink.MAV_CMD_DO_SET_MODE, -math.inf):
                self._command(track, ("cmd", mavlink.MAV_CMD_DO_SET_MODE), mavlink.MAVLink_command_long_message(
                    track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_DO_SET_MODE, 0,
                    mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(RoverMode.GUIDED), 0, 0, 0, 0, 0))
        elif not track.armed and self._t_s >= settle.get(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, -math.inf):
            self._command(track, ("cmd", mavlink.MAV_CMD_COMPONENT_ARM_DISARM), mavlink.MAVLink_command_long_message(
                track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        if track.phase == Phase.MOVING:
            self._follow(track)
        elif track.phase == Phase.AWAIT_SCAN:
            self._ask_for_scan(track)

    def _ask_for_scan(self, track: RobotTrack) -> None:
        pose = track.pose
        if pose is None or not self._at_rest(pose):
            return
        since = max(track.await_since_s, track.scan_requested_s)
        if self._t_s - since < self.config.scan_request_s:
            return
        track.scan_requested_s = self._t_s
        self._counts["scan_requests"] += 1
        self._send(mavlink.MAVLink_command_long_message(
            track.sysid, VEHICLE_COMPID, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
            mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE, 0, 0, 0, 0, 0, 0))

    def _follow(self, track: RobotTrack) -> None:
        """Send the current waypoint when it has not been sent (or must be sent again)."""
        goal = track.goal
        if goal is not None and not track.target_sent and track.guided_and_armed:
            self._send_target(track, goal)

    def _progress(self, track: RobotTrack, pose: PoseSample) -> None:
        """Waypoints, arrival and stalls, judged on each pose sample as it is decoded.

        Only samples the vehicle took once it had the current target count (its answer's
        ``time_boot_ms``, on the vehicle's clock), so that a pose in flight when the target
        was sent never passes for progress, and each decision is a function of the
        vehicle's own telemetry stream, whatever its timing on the way.
        """
        goal = track.goal
        if track.phase != Phase.MOVING or goal is None or not track.target_accepted \
                or pose.t_s < track.moved_s:
            return
        cfg = self.config
        final = len(track.waypoints) == 1
        dist = float(np.hypot(*(pose.xy - goal)))
        rest = self._at_rest(pose)
        if not final and dist <= cfg.waypoint_tolerance_m:
            track.waypoints.pop(0)
            track.target_sent = False
            self._send_target(track, track.waypoints[0])
            return
        if final and dist <= cfg.arrival_tolerance_m and rest:
            self._counts["arrivals"] += 1
            self._event(EventKind.ARRIVED, track.robot, f"({pose.x:.2f}, {pose.y:.2f}), {dist:.3f} m off")
            self._finish_move(track, pose.t_s)
            return
        if rest:
            if track.rest_since_s is None:
                track.rest_since_s = pose.t_s
            elif pose.t_s - track.rest_since_s >= cfg.stall_timeout_s:
                self._counts["stalls"] += 1
                self._event(EventKind.STALLED, track.robot,
                            f"at rest {dist:.2f} m from ({goal[0]:.2f}, {goal[1]:.2f})", level="WARN")
                self._finish_move(track, pose.t_s)
        else:
            track.rest_since_s = None

    def _send_target(self, track: RobotTrack, goal: np.ndarray) -> None:
        x, y = float(goal[0]), float(goal[1])
        north, east = (float(c) for c in enu_to_ned(np.array([x, y])))
        msg = mavlink.MAVLink_set_position_target_local_ned_message(
            time_boot_ms(self._t_s), track.sysid, VEHICLE_COMPID, mavlink.MAV_FRAME_LOCAL_NED,
            TYPE_MASK_POSITION_XY, north, east, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._pending = [p for p in self._pending if not (p.sysid == track.sysid and p.key[0] == "target")]
        self._command(track, ("target", x, y), msg)
        track.target_sent = True
        track.target_accepted = False
        track.moved_s = math.inf  # until the vehicle answers with its own time
        track.rest_since_s = None
        self._counts["targets_sent"] += 1
        self._event(EventKind.TARGET_SENT, track.robot, f"({x:.2f}, {y:.2f})")

    def _finish_move(self, track: RobotTrack, arrived_s: float) -> None:
        """Wait for a scan taken no earlier than ``arrived_s`` (vehicle clock)."""
        track.phase = Phase.AWAIT_SCAN
        track.arrived_s = arrived_s
        track.await_since_s = self._t_s
        track.rest_xy = track.pose.xy if track.pose is not None else None
        track.waypoints = []
        track.target_sent = False
        track.rest_since_s = None
        self._pending = [p for p in self._pending if not (p.sysid == track.sysid and p.key[0] == "target")]
        if self.config.wait_for_teammates:
            self._teammate_came_to_rest(track)

    def _teammate_came_to_rest(self, track: RobotTrack) -> None:
        """The scans of the others that are waiting to be handed over may show ``track``
        still on its way: each of them must come from a scan taken no earlier than its
        first pose received from now on."""
        for other in self.robots.values():
            if other is track or other.phase not in (Phase.AWAIT_SCAN, Phase.READY):
                continue
            if other.phase == Phase.READY:
                if other.observation is None:
                    continue  # already with the planner: an earlier round
                other.observation = None
                other.phase = Phase.AWAIT_SCAN
                other.await_since_s = self._t_s
                self._counts["observations_retaken"] += 1
            other.fresh = True

    def _abandon_move(self, track: RobotTrack, why: str) -> None:
        pose = track.pose
        self._finish_move(track, pose.t_s if pose is not None else -math.inf)

    # ------------------------------------------------------------------ planning
    def _hand_over(self) -> None:
        """Give the planner the observations accepted so far, in robot order."""
        live = sorted((r for r in self.robots.values() if r.phase != Phase.LOST), key=lambda r: r.robot)
        if self.config.observe_together and any(r.phase in (Phase.MOVING, Phase.AWAIT_SCAN) for r in live):
            return
        for track in live:
            if track.observation is not None:
                self.planner.observe(track.robot, track.observation)
                track.observation = None
                track.observations += 1
                self._counts["observations"] += 1
                self._asked = None  # a new observation: ask the planner again

    def _plan(self) -> None:
        if not self._planning:
            return
        self._hand_over()
        if self.planner.done:
            return
        ready = frozenset(r.robot for r in self.robots.values()
                          if r.phase == Phase.READY and r.observation is None)
        if not ready or ready == self._asked:
            return
        self._asked = ready
        decisions = self.planner.next_targets(ready)
        for robot, decision in decisions.items():
            track = self.robots.get(robot + 1)
            if track is None or track.phase != Phase.READY:
                log.warning("planner gave a decision for robot %d, which is not ready", robot)
                continue
            self._counts["decisions"] += 1
            self._event(EventKind.DECISION, robot, f"{decision.kind.value}: {decision.reason}", decision=decision)
            if not decision.moves:
                continue
            track.decision = decision
            wps = np.asarray(decision.waypoints, dtype=float)
            if not self.config.follow_waypoints or wps.shape[0] == 0:
                wps = np.asarray(decision.target, dtype=float).reshape(1, 2)
            track.waypoints = [w.copy() for w in wps]
            track.phase = Phase.MOVING
            track.target_sent = False
            self._follow(track)
