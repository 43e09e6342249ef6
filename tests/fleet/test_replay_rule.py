"""The replay's vantage rule, packet by packet, on hand-made message sequences."""

from __future__ import annotations

import numpy as np

from fleet.mavlink_profile import mavlink
from fleet.recording.vantage_rule import RuleConfig, VantageRule
from fleet.station import PoseSample
from perception import Scan

CFG = RuleConfig(arrival_tolerance_m=0.15, rest_speed_mps=0.03, rest_omega_radps=0.05,
                 stall_timeout_s=4.0, station_sysid=255)


class Msg:
    def __init__(self, kind, src, **fields):
        self._kind, self._src = kind, src
        self.__dict__.update(fields)

    def get_type(self):
        return self._kind

    def get_srcSystem(self):
        return self._src


def command(x, y, frame=mavlink.MAV_FRAME_LOCAL_NED, t=0.0):
    return Msg("SET_POSITION_TARGET_LOCAL_NED", 255, target_system=1, coordinate_frame=frame,
               x=y, y=x, time_boot_ms=int(t * 1000))  # NED fields from ENU (x, y)


def answer(x, y, t=0.0):
    return Msg("POSITION_TARGET_LOCAL_NED", 1, coordinate_frame=mavlink.MAV_FRAME_LOCAL_NED,
               x=y, y=x, time_boot_ms=int(t * 1000))


def pose(t, x, y, v=0.0):
    return PoseSample(1, t, x, y, 0.0, v, 0.0, 0.0)


def scan(t, x, y):
    return Scan(np.array([0.0]), np.array([1.0]), np.array([x, y, 0.0]), t_s=t)


class Feed:
    """Drives a rule like decode_telemetry does, one station update (stamp) at a time."""

    def __init__(self, by_answer=()):
        self.rule = VantageRule(CFG, set(by_answer))
        self.index = 0
        self.last_pose = None
        self.vantages = []

    def msg(self, stamp, m):
        self.rule.message(m, stamp, self.index)
        self.index += 1

    def pose(self, stamp, p):
        self.last_pose = p
        self.rule.pose(0, p, stamp, self.index)
        self.index += 1

    def scan(self, stamp, s):
        if self.rule.scan(0, s, self.last_pose, stamp, self.index):
            self.vantages.append(round(s.t_s, 3))
        self.index += 1


def test_start_then_arrival_scan_received_in_a_later_update():
    f = Feed()
    f.pose(0.1, pose(0.1, 0.0, 0.0))
    f.scan(0.1, scan(0.1, 0.0, 0.0))  # the start: first scan at rest
    f.scan(0.6, scan(0.6, 0.0, 0.0))  # still the start: not a new vantage
    f.msg(1.0, command(1.0, 0.0))
    f.pose(1.5, pose(1.5, 0.5, 0.0, v=0.5))
    f.scan(1.5, scan(1.5, 0.5, 0.0))  # moving
    f.pose(3.0, pose(3.0, 1.0, 0.0))  # arrives (at rest, on target) ...
    f.scan(3.0, scan(3.0, 1.0, 0.0))  # ... this scan came in the same update: not it
    f.scan(3.5, scan(3.5, 1.0, 0.0))  # the next one is
    f.scan(4.0, scan(4.0, 1.0, 0.0))
    assert f.vantages == [0.1, 3.5]
    assert [t[1:] for t in f.rule.targets[0]] == [(1.0, 0.0)]


def test_resent_target_is_not_a_new_one_and_a_short_stop_is_no_vantage():
    f = Feed()
    f.pose(0.1, pose(0.1, 0.0, 0.0))
    f.scan(0.2, scan(0.2, 0.0, 0.0))
    f.msg(1.0, command(2.0, 0.0))
    f.pose(1.5, pose(1.5, 1.0, 0.0))  # stops half way ...
    f.scan(2.0, scan(2.0, 1.0, 0.0))
    f.msg(2.5, command(2.0, 0.0))  # ... the station resends the same target
    f.pose(3.0, pose(3.0, 1.0, 0.0))
    f.scan(3.5, scan(3.5, 1.0, 0.0))  # 2 s at rest: not stalled yet
    f.pose(4.0, pose(4.0, 1.5, 0.0, v=0.5))
    f.pose(5.0, pose(5.0, 2.0, 0.0))
    f.scan(5.5, scan(5.5, 2.0, 0.0))
    assert f.vantages == [0.2, 5.5]
    assert len(f.rule.targets[0]) == 1


def test_stall_and_stopped_short_end_a_move_where_the_robot_stands():
    f = Feed()
    f.pose(0.1, pose(0.1, 0.0, 0.0))
    f.scan(0.2, scan(0.2, 0.0, 0.0))
    f.msg(1.0, command(3.0, 0.0))
    f.pose(2.0, pose(2.0, 1.0, 0.0))  # at rest 2 m short
    f.scan(3.0, scan(3.0, 1.0, 0.0))
    f.pose(6.0, pose(6.0, 1.0, 0.0))  # 4 s at rest: stalled
    f.scan(6.5, scan(6.5, 1.0, 0.0))
    f.msg(7.0, command(3.0, 1.0))
    f.pose(7.5, pose(7.5, 1.2, 0.2, v=0.3))
    f.pose(8.0, pose(8.0, 1.4, 0.4))
    f.msg(8.0, Msg("STATUSTEXT", 1, text="Stopped short: blocked"))
    f.scan(8.0, scan(8.0, 1.4, 0.4))  # after the text in the same update: counts
    assert f.vantages == [0.2, 6.5, 8.0]


def test_robot_commanded_in_body_frame_follows_its_vehicle_answers():
    f = Feed(by_answer={0})
    f.pose(0.1, pose(0.1, 0.0, 0.0))
    f.scan(0.2, scan(0.2, 0.0, 0.0))
    f.msg(1.0, command(1.0, 0.0, frame=mavlink.MAV_FRAME_BODY_NED))  # an offset, ignored
    f.msg(1.1, answer(1.0, 1.0, t=1.1))  # what the vehicle took it to mean
    f.pose(2.0, pose(2.0, 1.0, 0.0))  # not there: (1, 1) is the target
    f.scan(2.5, scan(2.5, 1.0, 0.0))
    f.pose(3.0, pose(3.0, 1.0, 1.0))
    f.scan(3.5, scan(3.5, 1.0, 1.0))
    assert f.vantages == [0.2, 3.5]
    assert [t[1:] for t in f.rule.targets[0]] == [(1.0, 1.0)]
