"""A scripted two-robot telemetry log, written as the station would (no tests in here).

Robot 0 rests at A, drives to B (arrives), drives toward C and stalls 0.5 m short of it
for 5 s. Robot 1 rests at D, drives toward E, stops 1 s half way (not a vantage: neither
near its target nor stalled long enough), and arrives at E. Poses go out at 10 Hz, scans
(360 beams, exact ranges in whole centimetres) at 5 Hz; the station's targets are in the
log as it sent them.
"""

from __future__ import annotations

import math

import numpy as np

from fleet.mavlink_profile import (
    STATION_COMPID,
    STATION_SYSID,
    TYPE_MASK_POSITION_XY,
    VEHICLE_COMPID,
    mavlink,
    new_mav,
    scan_to_messages,
    time_boot_ms,
)
from fleet.recording.scene import polygon_rings
from fleet.tlog import TlogWriter
from perception import Scan
from tests.fleet.test_recording_support import small_world

DT_S = 0.1
SCAN_EVERY = 2
MAX_RANGE_M = 3.0
N_BEAMS = 360
SPEED_MPS = 0.25


def _segments(world) -> np.ndarray:
    segs = []
    xmin, ymin, xmax, ymax = world.domain
    box = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax], [xmin, ymin]])
    rings = [box] + [r for o in world.obstacles for r in polygon_rings(o.geometry)]
    for ring in rings:
        segs.append(np.hstack((ring[:-1], ring[1:])))
    return np.vstack(segs)


def cast(world, origin: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Exact ranges from ``origin`` along world ``angles`` to the world's outlines."""
    seg = _segments(world)
    d = np.column_stack((np.cos(angles), np.sin(angles)))[:, None, :]
    a, b = seg[None, :, :2], seg[None, :, 2:]
    e = b - a
    w = a - origin
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / den
        u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
    ok = (np.abs(den) > 1e-12) & (t > 1e-9) & (u >= 0) & (u <= 1)
    return np.where(ok, t, np.inf).min(axis=1)


class _Log:
    def __init__(self, path, world):
        self.w = TlogWriter(path)
        self.world = world
        self.station = new_mav(STATION_SYSID, STATION_COMPID)
        self.mavs = {}
        self.tick = {}
        self.expected: list[tuple[int, Scan]] = []

    def _mav(self, sysid):
        return self.mavs.setdefault(sysid, new_mav(sysid, VEHICLE_COMPID))

    def target(self, t, robot, xy):
        msg = mavlink.MAVLink_set_position_target_local_ned_message(
            time_boot_ms(t), robot + 1, VEHICLE_COMPID, mavlink.MAV_FRAME_LOCAL_NED,
            TYPE_MASK_POSITION_XY, xy[1], xy[0], 0, 0, 0, 0, 0, 0, 0, 0, 0)
        self.w.write(t, msg.pack(self.station))
        # the vehicle's answer, received in the same update
        echo = mavlink.MAVLink_position_target_local_ned_message(
            time_boot_ms(t), mavlink.MAV_FRAME_LOCAL_NED, TYPE_MASK_POSITION_XY, xy[1], xy[0],
            0, 0, 0, 0, 0, 0, 0, 0, 0)
        self.w.write(t, echo.pack(self._mav(robot + 1)))

    def heartbeat(self, t, robot):
        msg = mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_GROUND_ROVER, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED | mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15,
            mavlink.MAV_STATE_ACTIVE, 3)
        self.w.write(t, msg.pack(self._mav(robot + 1)))

    def telemetry(self, t, robot, x, y, yaw, vx, vy):
        mav = self._mav(robot + 1)
        ms = time_boot_ms(t)
        self.w.write(t, mavlink.MAVLink_local_position_ned_message(ms, y, x, 0, vy, vx, 0).pack(mav))
        self.w.write(t, mavlink.MAVLink_attitude_message(
            ms, 0, 0, math.pi / 2 - yaw, 0, 0, 0).pack(mav))
        k = self.tick.get(robot, 0)
        self.tick[robot] = k + 1
        if k % SCAN_EVERY:
            return None
        angles = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
        # The pose as the station decodes it (float32 on the wire).
        px, py = float(np.float32(x)), float(np.float32(y))
        r = cast(self.world, np.array([px, py]), angles + yaw)
        r = np.where(r <= MAX_RANGE_M, np.round(r, 2), np.inf)
        pose = np.array([px, py, float(np.float32(math.pi / 2 - yaw))])
        pose[2] = math.pi / 2 - pose[2]
        scan = Scan(angles, r, pose, t_s=t, max_range_m=MAX_RANGE_M, min_range_m=0.05)
        for msg in scan_to_messages(scan):
            self.w.write(t, msg.pack(mav))
        return scan


def write_scripted_tlog(path) -> dict:
    """Write the log; return the vantage poses the station would have observed."""
    world = small_world()
    log = _Log(path, world)
    plans = {
        0: [("rest", (-1.5, -1.5), 1.0), ("drive", (-1.5, 0.0), None),
            ("rest", None, 1.0), ("target", (0.0, 1.6), None), ("drive", (-0.5, 1.6), None),
            ("rest", None, 5.0)],
        1: [("rest", (1.5, -1.5), 1.0), ("target", (1.5, 1.5), None), ("drive", (1.5, 0.0), None),
            ("rest", None, 1.0), ("drive", (1.5, 1.5), None), ("rest", None, 1.0)],
    }
    states = {}
    timelines = {}
    for robot, plan in plans.items():
        steps = []
        pos = None
        for kind, xy, dur in plan:
            if kind == "rest":
                if xy is not None:
                    pos = np.array(xy, float)
                n = int(round(dur / DT_S))
                steps += [("pose", pos.copy(), 0.0, np.zeros(2))] * n
            elif kind == "target":
                steps.append(("target", np.array(xy, float), None, None))
            else:
                goal = np.array(xy, float)
                if not steps or steps[-1][0] != "target":
                    steps.append(("target", goal, None, None))
                delta = goal - pos
                dist = float(np.hypot(*delta))
                yaw = math.atan2(delta[1], delta[0])
                v = SPEED_MPS * delta / dist
                n = int(math.ceil(dist / (SPEED_MPS * DT_S)))
                for k in range(1, n + 1):
                    p = pos + delta * min(1.0, k / n)
                    steps.append(("pose", p, yaw, v if k < n else v))
                pos = goal
        timelines[robot] = steps
        states[robot] = 0.0
    # Vehicles keep reporting, at rest, until the last one is done (as a station's log
    # goes on until its run ends).
    longest = max(len(steps) for steps in timelines.values()) + 10
    for steps in timelines.values():
        last = next(s for s in reversed(steps) if s[0] == "pose")
        steps += [("pose", last[1].copy(), 0.0, np.zeros(2))] * (longest - len(steps))
    # Interleave the robots tick by tick; a target is logged at the tick it precedes.
    t = 0.0
    idx = {r: 0 for r in plans}
    yaw_now = {0: 0.0, 1: math.pi / 2}
    expected = {0: [], 1: []}
    rest_since = {}
    taken = {}
    last_target = {}
    while any(idx[r] < len(timelines[r]) for r in plans):
        t = round(t + DT_S, 9)
        for r in plans:
            if round(t / DT_S) % 10 == 1:
                log.heartbeat(t, r)  # 1 Hz, first at the first tick
            while idx[r] < len(timelines[r]) and timelines[r][idx[r]][0] == "target":
                goal = timelines[r][idx[r]][1]
                log.target(t, r, goal)
                last_target[r] = goal
                idx[r] += 1
            if idx[r] >= len(timelines[r]):
                continue
            _, p, yaw, v = timelines[r][idx[r]]
            idx[r] += 1
            if yaw is not None and np.any(v):
                yaw_now[r] = yaw
            scan = log.telemetry(t, r, p[0], p[1], yaw_now[r], v[0], v[1])
            moving = bool(np.any(v))
            if moving:
                rest_since.pop(r, None)
                taken[r] = False
                continue
            rest_since.setdefault(r, t)
            if scan is None or taken.get(r):
                continue
            goal = last_target.get(r)
            near = goal is None or math.hypot(*(p - goal)) <= 0.15
            if near or t - rest_since[r] >= 4.0:
                expected[r].append(scan)
                taken[r] = True
    log.w.close()
    return {"world": world, "vantages": expected}
