"""The replay's vantage rule, packet by packet, on hand-made message sequences."""

from __future__ import annotations

import numpy as np

from fleet.mavlink_profile import VEHICLE_COMPID, mavlink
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

    def get_srcComponent(self):
        return VEHICLE_COMPID


def command(robot, x, y, t, frame=mavlink.MAV_FRAME_LOCAL_NED):
    return Msg("SET_POSITION_TARGET_LOCAL_NED", 255, target_system=robot + 1, coordinate_frame=frame,
               x=y, y=x, time_boot_ms=int(round(t * 1000)))  # NED fields from ENU (x, y)


def answer(robot, x, y, t):
    return Msg("POSITION_TARGET_LOCAL_NED", robot + 1, coordinate_frame=mavlink.MAV_FRAME_LOCAL_NED,
               x=y, y=x, time_boot_ms=int(round(t * 1000)))


def heartbeat(robot):
    return Msg("HEARTBEAT", robot + 1, type=mavlink.MAV_TYPE_GROUND_ROVER)


def pose(robot, t, x, y, v=0.0):
    return PoseSample(robot + 1, t, x, y, 0.0, v, 0.0, 0.0)


def scan(t, x, y):
    return Scan(np.array([0.0]), np.array([1.0]), np.array([x, y, 0.0]), t_s=t)


class Feed:
    """Drives a rule as decode_telemetry does: packets in log order, with their stamps."""

    def __init__(self, robots=(0,), by_answer=()):
        self.rule = VantageRule(CFG, robots, by_answer)
        self.last = {}

    def station(self, stamp, m):
        self.rule.begin(stamp)
        self.rule.station_packet(m, stamp)

    def vehicle(self, stamp, robot, m, samples=(), sent_after=()):
        self.rule.begin(stamp)
        self.rule.vehicle_packet(robot, m, list(samples), sent_after=[np.array(xy, float) for xy in sent_after])

    def pose(self, stamp, robot, p, sent_after=()):
        self.last[robot] = p
        self.vehicle(stamp, robot, Msg("LOCAL_POSITION_NED", robot + 1), [("pose", p, None)], sent_after)

    def scan(self, stamp, robot, s):
        self.vehicle(stamp, robot, Msg("OBSTACLE_DISTANCE", robot + 1), [("scan", s, self.last.get(robot))])

    def end(self):
        self.rule.finish()
        return [(r, round(s.t_s, 3)) for r, s in self.rule.vantages]


def start(f, robots=(0,), at=None):
    at = at or {0: (0.0, 0.0), 1: (2.0, 0.0)}
    for r in robots:
        f.vehicle(0.1, r, heartbeat(r))
        f.pose(0.1, r, pose(r, 0.1, *at[r]))
        f.scan(0.1, r, scan(0.1, *at[r]))


def test_the_vantage_is_the_first_scan_at_rest_taken_after_the_arriving_pose():
    f = Feed()
    start(f)
    f.station(1.0, command(0, 1.0, 0.0, 1.0))
    f.pose(1.1, 0, pose(0, 1.05, 1.0, 0.0))  # in flight when the target went: ignored ...
    f.vehicle(1.1, 0, answer(0, 1.0, 0.0, 1.08))  # ... the vehicle took the target at 1.08
    f.pose(1.5, 0, pose(0, 1.5, 0.5, 0.0, v=0.5))
    f.pose(3.0, 0, pose(0, 2.9, 1.0, 0.0))  # arrives (at rest, on target)
    f.scan(3.0, 0, scan(2.8, 1.0, 0.0))  # taken before the arriving pose: not it
    f.scan(3.0, 0, scan(3.0, 1.0, 0.0))  # the first one at or after it
    f.scan(3.5, 0, scan(3.5, 1.0, 0.0))
    assert f.end() == [(0, 0.1), (0, 3.0)]
    assert [t[1:] for t in f.rule.targets[0]] == [(1.0, 0.0)]


def test_a_retry_changes_nothing_and_a_short_rest_is_no_vantage():
    f = Feed()
    start(f)
    f.station(1.0, command(0, 2.0, 0.0, 1.0))
    f.station(2.5, command(0, 2.0, 0.0, 1.0))  # the same packet again: a retry
    f.vehicle(2.6, 0, answer(0, 2.0, 0.0, 2.55))
    f.pose(3.0, 0, pose(0, 3.0, 1.0, 0.0))  # at rest half way ...
    f.scan(3.5, 0, scan(3.5, 1.0, 0.0))
    f.vehicle(4.0, 0, heartbeat(0))
    f.pose(6.0, 0, pose(0, 6.0, 1.0, 0.0))  # ... 3 s: not stalled yet
    f.pose(6.5, 0, pose(0, 6.5, 1.5, 0.0, v=0.5))
    f.pose(7.5, 0, pose(0, 7.5, 2.0, 0.0))
    f.scan(7.6, 0, scan(7.6, 2.0, 0.0))
    assert f.end() == [(0, 0.1), (0, 7.6)]
    assert len(f.rule.targets[0]) == 1 and len(f.rule.moves) == 1


def test_stall_and_stopped_short_end_a_move_where_the_robot_stands():
    f = Feed()
    start(f)
    f.station(1.0, command(0, 3.0, 0.0, 1.0))
    f.vehicle(1.1, 0, answer(0, 3.0, 0.0, 1.05))
    f.pose(2.0, 0, pose(0, 2.0, 1.0, 0.0))  # at rest 2 m short
    f.scan(3.0, 0, scan(3.0, 1.0, 0.0))
    f.vehicle(4.0, 0, heartbeat(0))
    f.pose(6.0, 0, pose(0, 6.0, 1.0, 0.0))  # 4 s at rest on the vehicle's clock: stalled
    f.scan(6.5, 0, scan(6.5, 1.0, 0.0))
    f.vehicle(6.6, 0, heartbeat(0))
    f.station(7.0, command(0, 3.0, 1.0, 7.0))
    f.vehicle(7.1, 0, answer(0, 3.0, 1.0, 7.05))
    f.pose(7.5, 0, pose(0, 7.5, 1.2, 0.2, v=0.3))
    f.pose(8.0, 0, pose(0, 8.0, 1.4, 0.4))
    f.vehicle(8.0, 0, Msg("STATUSTEXT", 1, text="Stopped short: blocked"))
    f.scan(8.1, 0, scan(8.1, 1.4, 0.4))
    assert f.end() == [(0, 0.1), (0, 6.5), (0, 8.1)]


def test_an_intermediate_waypoint_passed_at_rest_is_no_stop():
    f = Feed()
    start(f)
    f.station(1.0, command(0, 1.0, 0.0, 1.0))
    f.vehicle(1.1, 0, answer(0, 1.0, 0.0, 1.05))
    # a teleporting robot rests at the waypoint; the station sends the next in that update
    f.pose(1.5, 0, pose(0, 1.5, 1.0, 0.0), sent_after=[(1.0, 1.0)])
    f.station(1.5, command(0, 1.0, 1.0, 1.5))
    f.scan(1.6, 0, scan(1.6, 1.0, 0.0))  # at the waypoint: not a vantage
    f.vehicle(1.7, 0, answer(0, 1.0, 1.0, 1.65))
    f.pose(2.0, 0, pose(0, 2.0, 1.0, 1.0))
    f.scan(2.1, 0, scan(2.1, 1.0, 1.0))
    assert f.end() == [(0, 0.1), (0, 2.1)]
    assert [np.round(w, 3).tolist() for w in f.rule.moves[0][2]] == [[1.0, 0.0], [1.0, 1.0]]


def test_a_round_is_handed_over_in_robot_order_once_both_are_at_rest():
    f = Feed(robots=(0, 1))
    start(f, robots=(0, 1))
    f.station(1.0, command(0, 1.0, 0.0, 1.0))
    f.station(1.0, command(1, 2.0, 1.0, 1.0))
    f.vehicle(1.1, 0, answer(0, 1.0, 0.0, 1.05))
    f.vehicle(1.1, 1, answer(1, 2.0, 1.0, 1.05))
    f.pose(2.0, 1, pose(1, 2.0, 2.0, 0.5, v=0.4))
    f.pose(2.0, 0, pose(0, 2.0, 1.0, 0.0))  # robot 0 arrives first ...
    f.scan(2.1, 0, scan(2.1, 1.0, 0.0))  # ... its scan may show robot 1 on its way
    f.pose(3.0, 1, pose(1, 3.0, 2.0, 1.0))  # robot 1 arrives: robot 0's scan is set aside
    f.pose(3.1, 0, pose(0, 3.1, 1.0, 0.0))
    f.scan(3.05, 0, scan(3.05, 1.0, 0.0))  # taken before robot 0's next pose: not it either
    f.scan(3.2, 1, scan(3.2, 2.0, 1.0))
    f.scan(3.3, 0, scan(3.3, 1.0, 0.0))
    assert f.end() == [(0, 0.1), (1, 0.1), (0, 3.3), (1, 3.2)]
    assert f.rule.handed_s[-2:] == [3.3, 3.3]  # together, robot 0 first


def test_robot_commanded_in_body_frame_follows_its_vehicle_answers():
    f = Feed(by_answer={0})
    start(f)
    f.station(1.0, command(0, 1.0, 0.0, 1.0, frame=mavlink.MAV_FRAME_BODY_NED))  # an offset
    f.vehicle(1.1, 0, answer(0, 1.0, 1.0, 1.1))  # what the vehicle took it to mean
    f.pose(2.0, 0, pose(0, 2.0, 1.0, 0.0))  # not there: (1, 1) is the target
    f.scan(2.5, 0, scan(2.5, 1.0, 0.0))
    f.pose(3.0, 0, pose(0, 3.0, 1.0, 1.0))
    f.scan(3.5, 0, scan(3.5, 1.0, 1.0))
    assert f.end() == [(0, 0.1), (0, 3.5)]
    assert [t[1:] for t in f.rule.targets[0]] == [(1.0, 1.0)]


def test_a_silent_robot_is_lost_and_the_other_goes_on_alone():
    f = Feed(robots=(0, 1))
    start(f, robots=(0, 1))
    f.station(1.0, command(0, 1.0, 0.0, 1.0))
    f.vehicle(1.1, 0, answer(0, 1.0, 0.0, 1.05))
    f.station(1.0, command(1, 2.0, 1.0, 1.0))  # robot 1 never answers again
    f.vehicle(4.0, 0, heartbeat(0))
    f.pose(5.0, 0, pose(0, 5.0, 1.0, 0.0))
    f.scan(5.1, 0, scan(5.1, 1.0, 0.0))  # robot 1 still counts as on its way: held back
    f.vehicle(5.2, 0, heartbeat(0))  # 5.1 s since robot 1's heartbeat: lost
    assert f.end() == [(0, 0.1), (1, 0.1), (0, 5.1)]
    assert f.rule.handed_s[-1] == 5.2
    assert f.rule.lost == [(5.2, 1)]  # what the replay tells the map's teammate rule
