"""The station: discovery, arming, planning cycle, retries, lost robots, failsafe recovery."""

from __future__ import annotations

import numpy as np
import pytest

from fleet.link import ChannelConfig, LinkConfig
from fleet.mavlink_profile import RoverMode, mavlink
from fleet.station import EventKind, Phase, StationConfig
from fleet.vehicle import VehicleConfig
from tests.fleet.conftest_mav import FakeBody, Rig, ScriptedPlanner, decode_all

#: Vehicles with the 1.5 s GCS failsafe (FS_GCS_TIMEOUT) that a single lost heartbeat trips.
SHORT_FAILSAFE = VehicleConfig(arena=(-10, -10, 10, 10), failsafe_timeout_s=1.5)


def _kinds(station, kind):
    return [e for e in station.events if e.kind == kind]


def test_drives_a_scripted_planner_to_every_target_and_observes_at_rest():
    script = {0: [(1.0, 0.0), (1.0, 1.5)], 1: [(-1.0, 2.0)]}
    planner = ScriptedPlanner({k: list(v) for k, v in script.items()})
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner)
    assert rig.run_until(lambda: planner.done and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 30.0)
    s = rig.station
    assert [(b.x, b.y) for b in rig.bodies] == [pytest.approx((1.0, 1.5)), pytest.approx((-1.0, 2.0))]
    # every observation is a scan taken at rest at the vantage point it was sent to
    by_robot = {0: [(0, 0), *script[0]], 1: [(0, 2), *script[1]]}
    for robot in (0, 1):
        poses = [sc.pose[:2] for r, sc in planner.observed if r == robot]
        assert len(poses) == len(by_robot[robot])
        assert np.allclose(poses, by_robot[robot], atol=0.15)
    assert all(rig.vehicles[i].armed and rig.vehicles[i].mode == RoverMode.GUIDED for i in (0, 1))
    assert len(_kinds(s, EventKind.ARRIVED)) == 3
    assert s.stats()["command_retries"] == 0 and s.stats()["robots_lost"] == 0
    # the station heartbeat is 1 Hz from system 255
    assert rig.vehicles[0].last_gcs_heartbeat_s is not None


def test_commands_are_retried_every_1_5_s_up_to_5_tries_on_a_dead_uplink():
    # telemetry flows, but nothing reaches the vehicle: each command is sent 5 times, then fails
    link = LinkConfig(uplink=ChannelConfig(loss=1.0))
    planner = ScriptedPlanner({0: [(1.0, 0.0)]})
    rig = Rig([FakeBody()], planner, link_config=link,
              station_config=StationConfig(n_robots=1, lost_timeout_s=60.0))
    frames: list[bytes] = []
    end = rig.station.mav.link
    original = end.send
    end.send = lambda data: (frames.append(bytes(data)), original(data))[1]
    rig.run_until(lambda: False, 9.0)
    s = rig.station
    retries = _kinds(s, EventKind.COMMAND_RETRY)
    mode_retries = [e for e in retries if "176" in e.text]  # MAV_CMD_DO_SET_MODE
    assert len(mode_retries) == 4
    gaps = np.diff([e.t_s for e in mode_retries])
    assert np.allclose(gaps, 1.5, atol=0.021)
    failed = _kinds(s, EventKind.COMMAND_FAILED)
    assert failed and "after 5 tries" in failed[0].text
    assert failed[0].t_s - mode_retries[-1].t_s == pytest.approx(1.5, abs=0.021)
    assert rig.bodies[0].moves == []
    # what went on the air: the same command five times, confirmation 0, 1, 2, 3, 4
    sent = [m for m in decode_all(b"".join(frames)) if m.get_type() == "COMMAND_LONG"
            and m.command == mavlink.MAV_CMD_DO_SET_MODE]
    assert [m.confirmation for m in sent[:5]] == [0, 1, 2, 3, 4]


def test_retries_get_commands_through_a_lossy_link():
    link = LinkConfig.symmetric(latency_s=0.05, jitter_s=0.02, loss=0.3)
    planner = ScriptedPlanner({0: [(1.0, 0.0), (1.0, 1.0)], 1: [(-1.0, 0.0)]})
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner, link_config=link, seed=4,
              station_config=StationConfig(n_robots=2, lost_timeout_s=8.0))
    assert rig.run_until(lambda: planner.done and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 60.0)
    st = rig.station.stats()
    assert st["command_retries"] > 0
    tries = [int(e.text.rsplit(" ", 1)[1]) for e in _kinds(rig.station, EventKind.COMMAND_RETRY)]
    assert max(tries) <= 5
    # a command that failed 5 times is issued afresh while the vehicle still needs it
    assert st["command_failures"] <= 2
    assert (rig.bodies[0].x, rig.bodies[0].y) == pytest.approx((1.0, 1.0))
    assert (rig.bodies[1].x, rig.bodies[1].y) == pytest.approx((-1.0, 0.0))


def test_a_robot_whose_heartbeat_stops_is_declared_lost_and_removed_from_the_planner():
    planner = ScriptedPlanner({0: [(1.0, 0.0)] * 3, 1: [(-1.0, 0.0)] * 3})
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner,
              station_config=StationConfig(n_robots=2, lost_timeout_s=3.0))
    rig.run_until(lambda: False, 2.0)
    rig.alive[1] = False  # robot 1 goes silent
    t_dead = rig.t_s
    last_hb = rig.station.robots[2].last_heartbeat_s
    assert rig.run_until(lambda: rig.station.robots[2].phase == Phase.LOST, 6.0)
    lost = _kinds(rig.station, EventKind.LOST)
    assert [e.robot for e in lost] == [1]
    assert 3.0 < lost[0].t_s - last_hb <= 3.0 + 0.03
    assert lost[0].t_s - t_dead <= 4.0
    assert planner.removed == [1]
    assert rig.station.live_robots() == [0]


def test_missing_robot_is_lost_after_discovery_timeout():
    planner = ScriptedPlanner({0: [(1.0, 0.0)], 1: [(2.0, 0.0)]})
    rig = Rig([FakeBody()], planner, station_config=StationConfig(n_robots=2, discovery_timeout_s=2.0))
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 10.0)
    assert planner.removed == [1]
    # the wait is timed from the first vehicle heard, not from the station's start
    heard = _kinds(rig.station, EventKind.DISCOVERED)[0].t_s
    assert _kinds(rig.station, EventKind.LOST)[0].t_s - heard == pytest.approx(2.0, abs=0.03)
    assert (rig.bodies[0].x, rig.bodies[0].y) == pytest.approx((1.0, 0.0))


def test_a_station_started_long_before_its_vehicles_waits_for_all_of_them():
    # up 8 s before the first vehicle, and the second comes 1 s after the first: the
    # discovery wait starts with the first vehicle heard, so neither is declared lost
    planner = ScriptedPlanner({0: [(1.0, 0.0)], 1: [(2.0, 2.0)]})
    rig = Rig([FakeBody(), FakeBody(0, 2)], planner, station_config=StationConfig(n_robots=2))
    rig.alive = [False, False]
    rig.run_until(lambda: False, 8.0)
    assert rig.station.robots == {}
    rig.alive[0] = True
    rig.run_until(lambda: False, 1.0)
    rig.alive[1] = True
    assert rig.run_until(lambda: planner.done and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 10.0)
    assert planner.removed == [] and rig.station.lost_robots() == []
    assert [(b.x, b.y) for b in rig.bodies] == [pytest.approx((1.0, 0.0)), pytest.approx((2.0, 2.0))]


def test_vehicle_failsafe_then_station_resumes_the_move():
    planner = ScriptedPlanner({0: [(3.0, 0.0)]})
    rig = Rig([FakeBody()], planner, vehicle_config=SHORT_FAILSAFE)
    assert rig.run_until(lambda: rig.bodies[0].x > 0.5, 10.0)
    rig.station_alive = False
    assert rig.run_until(lambda: rig.vehicles[0].mode == RoverMode.HOLD, 3.0)
    x_hold = rig.bodies[0].x
    rig.run_until(lambda: False, 1.0)
    assert rig.bodies[0].x == x_hold  # stopped
    rig.station_alive = True
    assert rig.run_until(lambda: rig.station.robots[1].phase == Phase.READY and planner.done, 20.0)
    assert rig.bodies[0].x == pytest.approx(3.0)
    assert _kinds(rig.station, EventKind.FAILSAFE)
    assert rig.vehicles[0].stats.failsafes == 1


def test_refused_target_is_reported_and_the_robot_observes_again():
    planner = ScriptedPlanner({0: [(50.0, 0.0), (1.0, 0.0)]})  # the first one is outside the arena
    rig = Rig([FakeBody()], planner)
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 20.0)
    refused = _kinds(rig.station, EventKind.TARGET_REFUSED)
    assert len(refused) == 1 and "outside arena" in refused[0].text
    assert rig.station.stats()["command_retries"] == 0  # a refusal is an answer
    assert rig.bodies[0].x == pytest.approx(1.0)
    assert len(planner.observed) == 3


def test_station_config_validation():
    with pytest.raises(ValueError, match="command_tries"):
        StationConfig(command_tries=0)
    with pytest.raises(ValueError, match="n_robots"):
        StationConfig(n_robots=0)


def test_an_autopilot_that_never_echoes_targets_is_followed_by_telemetry():
    # ArduPilot does not answer SET_POSITION_TARGET_LOCAL_NED with POSITION_TARGET_LOCAL_NED
    planner = ScriptedPlanner({0: [(6.0, 0.0)]})
    rig = Rig([FakeBody()], planner, vehicle_config=VehicleConfig(arena=(-10, -10, 10, 10), speed_mps=0.5))
    for v in rig.vehicles:
        v._send_target_echo = lambda: None  # type: ignore[method-assign]
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 30.0)
    s = rig.station
    assert rig.bodies[0].x == pytest.approx(6.0)
    assert len(rig.bodies[0].moves) == 1  # sent 5 times; the vehicle took it once
    assert len(_kinds(s, EventKind.COMMAND_FAILED)) == 1
    assert len(_kinds(s, EventKind.ARRIVED)) == 1
    assert len(planner.observed) == 2


def test_scans_lost_on_a_lossy_downlink_are_asked_for_again_and_completed():
    # 720-beam scans are 10 messages: with 30 % loss a single sending is complete only 3 % of
    # the time; asking again fills in the missing messages
    link = LinkConfig(downlink=ChannelConfig(loss=0.3, latency_s=0.02))
    planner = ScriptedPlanner({0: [(1.0, 0.0)]})
    body = FakeBody(n_beams=720, scan_period_s=0.5)
    cfg = VehicleConfig(arena=(-5, -5, 5, 5), scan_rate_hz=0.1)  # regular scans every 10 s only
    rig = Rig([body], planner, link_config=link, seed=3, vehicle_config=cfg,
              station_config=StationConfig(n_robots=1, heartbeat_rate_hz=4.0, lost_timeout_s=10.0))
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 40.0)
    st = rig.station.stats()
    assert st["scan_requests"] >= 2
    assert len(planner.observed) == 2 and all(sc.n_beams == 720 for _, sc in planner.observed)
    # each observation came within 6 s of coming to rest: from the same scan sent again
    # (a fresh scan each time would be complete with probability 0.7**10 = 3 % a sending)
    rest = [_kinds(rig.station, EventKind.DISCOVERED)[0].t_s, _kinds(rig.station, EventKind.ARRIVED)[0].t_s]
    seen = [e.t_s for e in _kinds(rig.station, EventKind.OBSERVED)]
    assert all(0 < b - a < 6.0 for a, b in zip(rest, seen))
    assert rig.t_s < 20.0


def test_whoever_answers_is_planned_with_when_no_robot_count_is_given():
    planner = ScriptedPlanner({0: [(1.0, 0.0)], 1: [(-1.0, 2.0)]})
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner,
              station_config=StationConfig(n_robots=None, discovery_timeout_s=1.0))
    assert rig.run_until(lambda: planner.done and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 20.0)
    assert planner.removed == []
    assert _kinds(rig.station, EventKind.DECISION)[0].t_s >= 1.0  # waited for discovery
    assert [(b.x, b.y) for b in rig.bodies] == [pytest.approx((1.0, 0.0)), pytest.approx((-1.0, 2.0))]


def test_a_bad_link_slows_the_fleet_down_but_it_gets_everywhere():
    # 20 % loss, 200 ms latency with jitter, 1 % corruption, both ways: failsafes trip on
    # lost station heartbeats and are recovered, commands are retried, scans are re-sent
    link = LinkConfig.symmetric(latency_s=0.2, jitter_s=0.05, loss=0.2, corrupt=0.01)
    script = {0: [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], 1: [(-1.0, 2.0), (-1.0, 3.0)]}
    planner = ScriptedPlanner({k: list(v) for k, v in script.items()})
    rig = Rig([FakeBody(0, 0, n_beams=360), FakeBody(0, 2, n_beams=360)], planner, link_config=link, seed=8,
              vehicle_config=SHORT_FAILSAFE)
    assert rig.run_until(lambda: planner.done and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 120.0)
    assert [(b.x, b.y) for b in rig.bodies] == [pytest.approx((0.0, 1.0)), pytest.approx((-1.0, 3.0))]
    for robot in (0, 1):
        poses = [sc.pose[:2] for r, sc in planner.observed if r == robot]
        start = [(0.0, 0.0)] if robot == 0 else [(0.0, 2.0)]
        assert np.allclose(poses, start + script[robot], atol=0.15)
    st = rig.station.stats()
    assert st["robots_lost"] == 0 and st["command_retries"] > 0
    assert st["bad_frames"] > 0  # corrupted frames reached the station and were refused
    assert sum(v.stats.failsafes for v in rig.vehicles) > 0  # and were recovered from


def test_a_round_is_observed_in_robot_order_from_scans_taken_once_both_are_at_rest():
    # robot 1 has 0.5 m to go, robot 0 has 3 m: robot 1 is at rest long before robot 0, yet
    # its observation is a scan taken after robot 0 came to rest (no teammate half way in
    # it), and the planner gets robot 0's scan first, as in every round
    planner = ScriptedPlanner({0: [(3.0, 0.0)], 1: [(0.5, 2.0)]}, concurrent=True)
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner)
    assert rig.run_until(lambda: planner.done and len(planner.observed) == 4 and all(
        rig.station.robots[s].phase == Phase.READY for s in (1, 2)), 30.0)
    assert [r for r, _ in planner.observed] == [0, 1, 0, 1]
    arrived = {e.robot: e.t_s for e in _kinds(rig.station, EventKind.ARRIVED)}
    assert arrived[0] - arrived[1] > 4.0  # 2.5 m more at 0.5 m/s
    (_, scan0), (_, scan1) = planner.observed[2:]
    assert scan0.pose[:2] == pytest.approx((3.0, 0.0), abs=0.15)
    assert scan1.pose[:2] == pytest.approx((0.5, 2.0), abs=0.15)
    # robot 0's arrival was seen at the station one link delay after it happened: robot 1's
    # scan was taken later than that, not in the 4 s it stood waiting
    assert scan1.t_s >= arrived[0] - 0.1
    assert rig.station.stats()["observations_retaken"] >= 1
