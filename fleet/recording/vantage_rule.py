"""Which telemetry scans a station handed to its planner: the rule, packet by packet.

The tlog of a :class:`fleet.station.Station` holds every packet it sent and received, in
order, stamped with the station time of sending / receipt; the packets of one station
update share a stamp, received ones first. :class:`VantageRule` follows the station's
observe cycle on those packets (a choice: mirror the station as it decides, rather than
guess from the robots' motion alone), step for step as :mod:`fleet.station` describes it:

1. A robot waits for its first observation from the start; it moves when the station
   sends it a target after its last observation was handed over. A target is an absolute
   (``MAV_FRAME_LOCAL_NED``) ``SET_POSITION_TARGET_LOCAL_NED`` from the station; a resend
   of the same packet (same ``time_boot_ms``) is a retry and changes nothing, any other
   send restarts the wait for the vehicle's answer. A robot the station never commanded
   in the absolute frame (a log of another ground station, commanding in body or offset
   frames) follows what its vehicle accepted: each new ``POSITION_TARGET_LOCAL_NED``
   answer is a target taken at once.
2. Only poses the vehicle took at or after its answer to the current target (its
   ``time_boot_ms``) count. The robot has arrived on such a pose when it is at rest
   within ``arrival_tolerance_m`` of the target - unless the station sends the robot
   another target in the same update and no ready teammate one (it passed an
   intermediate waypoint); it stops where it stands after ``stall_timeout_s`` at rest on the vehicle's
   clock, on a ``Stopped short`` text, on a ``Target refused`` (unless for being out of
   GUIDED or disarmed), or when a target went unanswered ``command_tries`` times while
   the robot was at rest.
3. When a robot stops, the other robots' scans not yet handed over are set aside: each
   then needs a scan taken no earlier than its next received pose.
4. The observation is the first scan at rest (by the pose at its time), within
   ``arrival_tolerance_m`` of where the robot stopped, taken no earlier than the pose that
   showed the stop.
5. At the end of each update in which no live robot is moving or waiting for its scan,
   the accepted scans are handed over in robot order. A robot is live from its first
   heartbeat until ``lost_timeout_s`` without one.

What the tlog cannot show, and is approximated: the station's updates in which nothing
was sent or received (a loss or a retry running out is seen at the next packet's
stamp); decisions that could not be sent at once (a vehicle in HOLD); the waypoints of a
move that ended before they were sent; and a robot that arrived, had its scan in the same
update and was sent its next move at once while no teammate that was ready got a target
in that update (a lone robot, or a planner that moved it alone), which looks like one
passing a waypoint (taken for that).

Times: packet stamps (station clock) for heartbeats and retries, the vehicles' own clocks
(``time_boot_ms`` / ``time_usec``) for poses, scans and answers; in a simulated run both
are sim time.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from fleet.mavlink_profile import VEHICLE_COMPID, mavlink
from fleet.station.track import POSE_TIME_QUANTUM_S

TARGET_MSG = "SET_POSITION_TARGET_LOCAL_NED"
ECHO_MSG = "POSITION_TARGET_LOCAL_NED"
#: An answer matches the pending target within this, metres (the station's rule).
ANSWER_MATCH_M = 0.01


@dataclass(frozen=True)
class RuleConfig:
    """The station's thresholds (defaults: :class:`fleet.station.StationConfig`'s)."""

    arrival_tolerance_m: float
    rest_speed_mps: float
    rest_omega_radps: float
    stall_timeout_s: float
    station_sysid: int
    command_timeout_s: float = 1.5
    command_tries: int = 5
    lost_timeout_s: float = 5.0


class _Phase(str, Enum):
    MOVING = "moving"
    AWAIT_SCAN = "await_scan"
    READY = "ready"
    LOST = "lost"


@dataclass
class _Robot:
    phase: _Phase = _Phase.AWAIT_SCAN
    heard_s: float | None = None  # station stamp of the last heartbeat; None: not yet heard
    pose: Any = None
    observation: Any = None  # accepted, not yet handed over
    arrived_s: float = -math.inf  # vehicle clock
    rest_xy: np.ndarray | None = None
    fresh: bool = False
    target: np.ndarray | None = None
    accepted: bool = False
    moved_s: float = math.inf  # vehicle clock of the answer
    rest_since_s: float | None = None
    pending: dict[str, Any] = field(default_factory=dict)  # the unanswered target send


def _text(msg: Any) -> str:
    text = msg.text
    return text if isinstance(text, str) else bytes(text).decode("ascii", "replace")


def _xy(msg: Any) -> np.ndarray:
    return np.array([float(msg.y), float(msg.x)])  # NED -> ENU


class VantageRule:
    """Feed it the tlog's packets in order (:meth:`station_packet`, :meth:`vehicle_packet`);
    :attr:`vantages` lists ``(robot, scan)`` in the order they were handed over.

    ``robots``: every robot of the log (the station plans once all are heard of);
    ``by_answer``: robots whose targets are their vehicles' answers (robots the station
    never commanded in the absolute frame).
    """

    def __init__(self, cfg: RuleConfig, robots: Collection[int], by_answer: Collection[int] = ()) -> None:
        self.cfg = cfg
        self.by_answer = set(by_answer)
        self._robots = {r: _Robot() for r in sorted(set(robots))}
        self._stamp: float | None = None
        self.vantages: list[tuple[int, Any]] = []
        #: station stamp at which each of :attr:`vantages` was handed over
        self.handed_s: list[float] = []
        #: ``(stamp, robot, waypoints)`` of each move the station decided, in order: the
        #: first target it sent for the move and each further waypoint
        self.moves: list[tuple[float, int, list[np.ndarray]]] = []
        #: ``(stamp, robot)`` of each robot the station declared lost
        self.lost: list[tuple[float, int]] = []
        self._move_of: dict[int, list[np.ndarray]] = {}
        self.targets: dict[int, list[tuple[float, float, float]]] = {}

    def _at_rest(self, pose: Any) -> bool:
        return pose.speed < self.cfg.rest_speed_mps and abs(pose.omega) < self.cfg.rest_omega_radps

    # ---------------------------------------------------------------- updates
    def begin(self, stamp: float) -> None:
        """A packet stamped ``stamp`` follows: a new stamp ends the previous update."""
        if self._stamp is not None and stamp != self._stamp:
            self._end_update()
        self._stamp = stamp
        cfg = self.cfg
        for i, r in self._robots.items():
            if r.phase == _Phase.LOST or r.heard_s is None:
                continue
            if stamp - r.heard_s > cfg.lost_timeout_s:
                r.phase = _Phase.LOST
                self.lost.append((stamp, i))
                continue
            p = r.pending
            if p and p["tries"] >= cfg.command_tries and stamp - p["sent_s"] >= cfg.command_timeout_s - 1e-9:
                r.pending = {}
                if r.phase == _Phase.MOVING:
                    if r.pose is not None and not self._at_rest(r.pose):
                        r.accepted, r.moved_s = True, r.pose.t_s
                    else:
                        self._stop(r, r.pose.t_s if r.pose is not None else -math.inf)

    def finish(self) -> None:
        """The end of the log: the last update ends."""
        if self._stamp is not None:
            self._end_update()

    def _end_update(self) -> None:
        live = [(i, r) for i, r in self._robots.items() if r.phase != _Phase.LOST and i not in self.by_answer]
        if any(r.heard_s is None for _, r in live):
            return  # the station plans once every robot is heard of
        if any(r.phase in (_Phase.MOVING, _Phase.AWAIT_SCAN) for _, r in live):
            return
        for i, r in live:
            if r.observation is not None:
                self._hand(i, r.observation)
                r.observation = None

    def _hand(self, robot: int, scan: Any) -> None:
        self.vantages.append((robot, scan))
        self.handed_s.append(self._stamp if self._stamp is not None else scan.t_s)

    # ---------------------------------------------------------------- packets
    def station_packet(self, msg: Any, stamp: float) -> None:
        """A packet the station sent."""
        if msg.get_type() != TARGET_MSG or msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
            return
        robot = int(msg.target_system) - 1
        r = self._robots.get(robot)
        if r is None or robot in self.by_answer or r.phase == _Phase.LOST:
            return
        p = r.pending
        if p and p["time_boot_ms"] == msg.time_boot_ms and np.array_equal(p["xy"], _xy(msg)):
            p["tries"] += 1  # a retry of the same packet
            p["sent_s"] = stamp
            return
        if r.phase == _Phase.READY:
            self._end_update()  # the station hands over before it plans
            if r.observation is not None:
                # A log no station of ours wrote (it moved the robot before the others
                # settled): its planner had the observation.
                self._hand(robot, r.observation)
                r.observation = None
        xy = _xy(msg)
        if r.phase == _Phase.READY:
            r.phase = _Phase.MOVING
            self._new_move(robot, stamp, xy)
        elif r.phase == _Phase.MOVING:
            move = self._move_of.setdefault(robot, [])
            if not move or np.hypot(*(xy - move[-1])) > ANSWER_MATCH_M:
                move.append(xy)  # the next waypoint (not a resend of the same one)
        self._send(robot, r, xy, msg.time_boot_ms, stamp)

    def _new_move(self, robot: int, stamp: float, xy: np.ndarray) -> None:
        waypoints = [xy]
        self._move_of[robot] = waypoints
        self.moves.append((stamp, robot, waypoints))

    def _send(self, robot: int, r: _Robot, xy: np.ndarray, time_boot_ms: int, stamp: float) -> None:
        r.target = xy
        r.accepted = False
        r.moved_s = math.inf
        r.rest_since_s = None
        r.pending = {"xy": xy, "time_boot_ms": time_boot_ms, "tries": 1, "sent_s": stamp}
        sent = self.targets.setdefault(robot, [])
        if not sent or math.hypot(sent[-1][1] - xy[0], sent[-1][2] - xy[1]) > ANSWER_MATCH_M:
            sent.append((time_boot_ms / 1000.0, float(xy[0]), float(xy[1])))  # resends: once

    def vehicle_packet(self, robot: int, msg: Any, samples: list[tuple[str, Any, Any]],
                       *, sent_after: Collection[np.ndarray] = (),
                       planned: Collection[int] = ()) -> None:
        """A packet received from ``robot``'s vehicle and what the decoder made of it:
        ``("pose", PoseSample, None)`` or ``("scan", Scan, pose at the scan's time)``.
        ``sent_after``: the targets (ENU ``(2,)``) the station sent this robot in the same
        update (it logs them after everything it received in the update); ``planned``: the
        robots it sent a target in that update."""
        r = self._robots.get(robot)
        if r is None:
            return
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type != mavlink.MAV_TYPE_GCS and msg.get_srcComponent() == VEHICLE_COMPID and r.phase != _Phase.LOST:
                r.heard_s = self._stamp
            return
        if r.heard_s is None or r.phase == _Phase.LOST:
            return
        for what, value, pose_at in samples:
            if what == "pose":
                r.pose = value
                if r.fresh:
                    r.fresh = False
                    r.arrived_s = max(r.arrived_s, value.t_s)
                self._progress(robot, r, value, sent_after, planned)
            else:
                self._scan(robot, r, value, pose_at)
        if kind == ECHO_MSG:
            xy = _xy(msg)
            if robot in self.by_answer:
                if r.target is None or np.hypot(*(xy - r.target)) > ANSWER_MATCH_M:
                    self._new_move(robot, self._stamp or 0.0, xy)
                    self._send(robot, r, xy, msg.time_boot_ms, self._stamp or 0.0)
                    r.phase = _Phase.MOVING
                    r.pending = {}
                    r.accepted, r.moved_s = True, msg.time_boot_ms / 1000.0
                return
            if r.pending and np.hypot(*(xy - r.pending["xy"])) < ANSWER_MATCH_M:
                r.pending = {}
                r.accepted, r.moved_s = True, msg.time_boot_ms / 1000.0
        elif kind == "STATUSTEXT":
            text = _text(msg)
            if text.startswith("Stopped short") and r.phase == _Phase.MOVING and r.pose is not None:
                self._stop(r, r.pose.t_s)
            if text.startswith("Target refused") and r.pending:
                r.pending = {}
                if r.phase == _Phase.MOVING and not ("GUIDED" in text or "disarmed" in text):
                    self._stop(r, r.pose.t_s if r.pose is not None else -math.inf)

    def _progress(self, robot: int, r: _Robot, pose: Any, sent_after: Collection[np.ndarray],
                  planned: Collection[int]) -> None:
        if r.phase != _Phase.MOVING or r.target is None or not r.accepted or pose.t_s < r.moved_s:
            return
        rest = self._at_rest(pose)
        if rest and math.hypot(pose.x - r.target[0], pose.y - r.target[1]) <= self.cfg.arrival_tolerance_m:
            # Another target in this update: it passed an intermediate waypoint, unless a
            # teammate that was ready was sent a target too (the station plans only when
            # nobody is on the way: this update planned, so the robot arrived, had its scan
            # and was given its next move at once, as a vehicle that sends the first scan
            # at a reached target makes common).
            waypoint = any(np.hypot(*(xy - r.target)) > ANSWER_MATCH_M for xy in sent_after)
            planning = any(j != robot and j in self._robots and self._robots[j].phase == _Phase.READY
                           for j in planned)
            if not waypoint or planning:
                self._stop(r, pose.t_s)
            return
        if rest:
            if r.rest_since_s is None:
                r.rest_since_s = pose.t_s
            elif pose.t_s - r.rest_since_s >= self.cfg.stall_timeout_s:
                self._stop(r, pose.t_s)
        else:
            r.rest_since_s = None

    def _stop(self, r: _Robot, arrived_s: float) -> None:
        """The station's end of a move: wait for a scan, and set the others' aside."""
        r.phase = _Phase.AWAIT_SCAN
        r.arrived_s = arrived_s
        r.rest_xy = r.pose.xy if r.pose is not None else None
        r.pending = {}
        r.rest_since_s = None
        for other in self._robots.values():
            if other is r or other.phase not in (_Phase.AWAIT_SCAN, _Phase.READY):
                continue
            if other.phase == _Phase.READY:
                if other.observation is None:
                    continue  # already handed over
                other.observation = None
                other.phase = _Phase.AWAIT_SCAN
            other.fresh = True

    def _scan(self, robot: int, r: _Robot, scan: Any, pose: Any) -> None:
        # as the station: pose times in whole milliseconds, scan times in microseconds
        if r.phase != _Phase.AWAIT_SCAN or r.fresh or scan.t_s < r.arrived_s - POSE_TIME_QUANTUM_S:
            return
        if pose is None or not self._at_rest(pose):
            return
        if r.rest_xy is not None and float(np.hypot(*(pose.xy - r.rest_xy))) > self.cfg.arrival_tolerance_m:
            return
        r.phase = _Phase.READY
        if robot in self.by_answer:
            self._hand(robot, scan)  # no station of ours waits for the others
        else:
            r.observation = scan
