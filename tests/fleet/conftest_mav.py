"""Test doubles and loops shared by the MAVLink tests (imported, not a pytest conftest)."""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence

import numpy as np

from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import mavlink, new_mav
from fleet.station import Station, StationConfig
from fleet.vehicle import Vehicle, VehicleConfig
from perception.scan import Scan
from planning import Decision, DecisionKind

DT_S = 0.02


class KinState:
    def __init__(self, x: float, y: float, yaw: float, v: float, omega: float, t_s: float) -> None:
        self.x, self.y, self.yaw, self.v, self.omega, self.t_s = x, y, yaw, v, omega, t_s


class FakeBody:
    """A kinematic point robot: turns at once, drives straight at its speed, stops on arrival.

    ``step(t_s)`` integrates to sim time ``t_s``; a scan (72 beams, a wall at 2 m all round,
    or ``ranges_fn(angles)``) is produced every ``scan_period_s``. ``moves`` logs every
    accepted ``go_to``.
    """

    def __init__(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0, *, n_beams: int = 72,
                 scan_period_s: float = 0.1, max_range_m: float = 8.0, ranges_fn=None) -> None:
        self.x, self.y, self.yaw = x, y, yaw
        self.v = 0.0
        self.t_s = 0.0
        self.target: np.ndarray | None = None
        self.speed = 0.0
        self.moves: list[tuple[float, np.ndarray]] = []
        self.holds = 0
        self.n_beams = n_beams
        self.scan_period_s = scan_period_s
        self.max_range_m = max_range_m
        self.ranges_fn = ranges_fn or (lambda a: np.full(a.shape, 2.0))
        self._scans: list[Scan] = []
        self._next_scan_s = 0.0

    def state(self) -> KinState:
        return KinState(self.x, self.y, self.yaw, self.v, 0.0, self.t_s)

    def go_to(self, target_xy, speed_mps: float) -> None:
        self.target = np.asarray(target_xy, dtype=float).copy()
        self.speed = speed_mps
        self.moves.append((self.t_s, self.target.copy()))

    def hold(self) -> None:
        self.target = None
        self.v = 0.0
        self.holds += 1

    def take_scans(self) -> list[Scan]:
        out, self._scans = self._scans, []
        return out

    def step(self, t_s: float) -> None:
        dt = t_s - self.t_s
        self.t_s = t_s
        if self.target is not None and dt > 0:
            d = self.target - (self.x, self.y)
            dist = float(np.hypot(*d))
            if dist > 1e-9:
                self.yaw = math.atan2(d[1], d[0])
            step = self.speed * dt
            if step >= dist:
                self.x, self.y = float(self.target[0]), float(self.target[1])
                self.target = None
                self.v = 0.0
            else:
                self.x += d[0] / dist * step
                self.y += d[1] / dist * step
                self.v = self.speed
        if t_s + 1e-9 >= self._next_scan_s:
            self._next_scan_s = t_s + self.scan_period_s
            a = -np.pi + np.arange(self.n_beams) * 2 * np.pi / self.n_beams
            self._scans.append(Scan(a, self.ranges_fn(a), np.array([self.x, self.y, self.yaw]),
                                    t_s=t_s, max_range_m=self.max_range_m))


class ScriptedPlanner:
    """A planner that sends each robot through a fixed list of targets, then DONE."""

    def __init__(self, script: dict[int, Sequence[Sequence[float]]], *, concurrent: bool = False) -> None:
        self.script = {r: [np.asarray(p, dtype=float) for p in pts] for r, pts in script.items()}
        self.observed: list[tuple[int, Scan]] = []
        self.removed: list[int] = []
        self.restored: list[int] = []
        self.asked: list[frozenset[int]] = []
        self.concurrent = concurrent
        self._steps = {r: 0 for r in script}

    def observe(self, robot: int, scan: Scan):
        self.observed.append((robot, scan))
        self._steps[robot] = self._steps.get(robot, 0) + 1
        return None

    def next_targets(self, ready: Collection[int]) -> dict[int, Decision]:
        self.asked.append(frozenset(ready))
        live = set(self.script) - set(self.removed)
        if self.concurrent and not live <= set(ready):
            return {}
        out = {}
        for r in sorted(ready):
            pts = self.script.get(r)
            if not pts:
                continue
            p = pts.pop(0)
            out[r] = Decision(r, p, p.reshape(1, 2), DecisionKind.APPROACH, "scripted", step=self._steps[r])
        return out

    def remove_robot(self, robot: int) -> None:
        self.removed.append(robot)

    def restore_robot(self, robot: int) -> None:
        self.restored.append(robot)
        self.removed.remove(robot)

    @property
    def done(self) -> bool:
        return all(not pts for r, pts in self.script.items() if r not in self.removed)

    @property
    def explored_map(self):
        return None

    @property
    def steps(self) -> dict[int, int]:
        return dict(self._steps)


class Rig:
    """Vehicles with fake bodies, a SimLink and a station, stepped together at ``DT_S``."""

    def __init__(self, bodies: Sequence[FakeBody], planner, *, link_config: LinkConfig | None = None,
                 seed: int = 0, vehicle_config: VehicleConfig | None = None,
                 station_config: StationConfig | None = None, station: bool = True) -> None:
        self.link = SimLink(link_config or LinkConfig.ideal(), np.random.default_rng(seed))
        self.bodies = list(bodies)
        vc = vehicle_config or VehicleConfig(arena=(-10, -10, 10, 10))
        self.vehicles = [Vehicle(i + 1, b, self.link.vehicle_end(i + 1), vc) for i, b in enumerate(self.bodies)]
        self.station = (Station(planner, self.link.station_end(),
                                station_config or StationConfig(n_robots=len(self.bodies)))
                        if station else None)
        self.t_s = 0.0
        self.station_alive = True
        self.alive = [True] * len(self.bodies)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.t_s = round(self.t_s + DT_S, 9)
            self.link.advance(self.t_s)
            for b, v, alive in zip(self.bodies, self.vehicles, self.alive):
                if alive:
                    b.step(self.t_s)
                    v.update(self.t_s)
            if self.station is not None and self.station_alive:
                self.station.update(self.t_s)

    def run_until(self, cond, max_s: float) -> bool:
        end = self.t_s + max_s
        while self.t_s < end:
            self.step()
            if cond():
                return True
        return False


class Gcs:
    """A bare ground station on a link end for poking a vehicle message by message."""

    def __init__(self, link_end, sysid: int = 255, compid: int = 190, signing=None) -> None:
        from fleet.link.endpoint import MavEndpoint

        self.ep = MavEndpoint(link_end, sysid, compid, signing=signing)
        self.received: list = []

    def send(self, msg, t_s: float) -> bytes:
        return self.ep.send(msg, t_s)

    def poll(self, t_s: float) -> list:
        msgs = self.ep.poll(t_s)
        self.received.extend(msgs)
        return msgs

    def of_type(self, kind: str) -> list:
        return [m for m in self.received if m.get_type() == kind]


def heartbeat() -> mavlink.MAVLink_message:
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)


def command_long(target: int, command: int, *params: float, compid: int = 1) -> mavlink.MAVLink_message:
    p = list(params) + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(target, compid, command, 0, *p)


def position_target(target: int, x_ned: float, y_ned: float, *, frame: int = mavlink.MAV_FRAME_LOCAL_NED,
                    mask: int = 3580, compid: int = 1, **extra: float) -> mavlink.MAVLink_message:
    f = dict(vx=0.0, vy=0.0, vz=0.0, afx=0.0, afy=0.0, afz=0.0, yaw=0.0, yaw_rate=0.0)
    f.update(extra)
    return mavlink.MAVLink_set_position_target_local_ned_message(
        0, target, compid, frame, mask, x_ned, y_ned, 0.0, f["vx"], f["vy"], f["vz"],
        f["afx"], f["afy"], f["afz"], f["yaw"], f["yaw_rate"])


def decode_all(data: bytes) -> list:
    mav = new_mav(254, 1)
    return [m for m in (mav.parse_buffer(data) or []) if m.get_type() != "BAD_DATA"]
