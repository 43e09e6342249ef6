"""A robot that goes quiet is lost, and found again: it rejoins in GUIDED where it stands and
gets work; the station gives up ('no robots') only after the timeout the user set."""

from __future__ import annotations

import pytest

from fleet.link import ChannelConfig
from fleet.mavlink_profile import RoverMode
from fleet.station import EventKind, Phase, StationConfig
from fleet.vehicle import VehicleConfig
from tests.fleet.conftest_mav import FakeBody, Rig, ScriptedPlanner


def _kinds(station, kind):
    return [e for e in station.events if e.kind == kind]


def _radio(rig: Rig, sysid: int, up: bool) -> None:
    """Cut (or restore) both directions of one robot's radio."""
    for ch in (rig.link._up[sysid], rig.link._down[sysid]):
        ch.config = ChannelConfig() if up else ChannelConfig(loss=1.0)


def test_a_lost_robot_heard_again_rejoins_in_guided_at_its_pose_and_gets_work():
    planner = ScriptedPlanner({0: [(1.0, 0.0), (1.5, 0.0)], 1: [(-2.0, 2.0), (-2.5, 2.0)]})
    rig = Rig([FakeBody(0, 0), FakeBody(0, 2)], planner,
              vehicle_config=VehicleConfig(arena=(-10, -10, 10, 10), failsafe_timeout_s=1.5),
              station_config=StationConfig(n_robots=2, lost_timeout_s=2.0))
    assert rig.run_until(lambda: len(rig.bodies[1].moves) == 1, 10.0)
    _radio(rig, 2, up=False)  # robot 1 out of radio range mid-move
    assert rig.run_until(lambda: rig.station.robots[2].phase == Phase.LOST, 5.0)
    assert planner.removed == [1]
    rig.run_until(lambda: False, 2.0)
    assert rig.vehicles[1].mode == RoverMode.HOLD  # its failsafe stopped it on the way
    stopped_at = (rig.bodies[1].x, rig.bodies[1].y)
    assert stopped_at[0] > -1.9
    _radio(rig, 2, up=True)
    assert rig.run_until(lambda: _kinds(rig.station, EventKind.REJOINED), 2.0)
    assert planner.restored == [1] and planner.removed == []
    # back in GUIDED and armed, observed where it stopped, then given its next target
    assert rig.run_until(lambda: len(rig.bodies[1].moves) == 2, 15.0)
    assert rig.vehicles[1].mode == RoverMode.GUIDED and rig.vehicles[1].armed
    observed_1 = [scan for robot, scan in planner.observed if robot == 1]
    assert observed_1[-1].pose[:2] == pytest.approx(stopped_at, abs=0.02)
    assert rig.bodies[1].moves[-1][1] == pytest.approx((-2.5, 2.0))
    assert rig.run_until(lambda: planner.done and all(
        t.phase == Phase.READY for t in rig.station.robots.values()), 20.0)
    assert rig.station.stats()["rejoins"] == 1 and rig.station.lost_robots() == []


def test_every_robot_lost_ends_the_station_only_after_the_timeout():
    planner = ScriptedPlanner({0: [(1.0, 0.0)] * 2})
    cfg = StationConfig(n_robots=1, lost_timeout_s=1.0, no_robots_timeout_s=4.0)
    rig = Rig([FakeBody()], planner, station_config=cfg)
    assert rig.run_until(lambda: rig.bodies[0].moves, 5.0)
    rig.alive[0] = False
    assert rig.run_until(lambda: rig.station.lost_robots() == [0], 3.0)
    lost_at = rig.t_s
    rig.run_until(lambda: rig.station.done, 3.5)
    assert not rig.station.done  # 3.5 s of the 4 s timeout: still waiting for it
    rig.alive[0] = True
    assert rig.run_until(lambda: rig.station.live_robots() == [0], 1.0)
    assert rig.run_until(lambda: planner.done and rig.station.robots[1].phase == Phase.READY, 15.0)
    assert not _kinds(rig.station, EventKind.DONE) or rig.station.planner.done
    # silent again, for good this time
    rig.alive[0] = False
    assert rig.run_until(lambda: rig.station.lost_robots() == [0], 3.0)
    again = rig.t_s
    assert rig.run_until(lambda: rig.station.done, 6.0)
    assert rig.t_s - again == pytest.approx(4.0, abs=0.05)
    assert rig.t_s - lost_at > 4.0


def test_the_heartbeat_keeper_fills_in_while_the_loop_is_held_up():
    """A station loop held up (a long step, a loaded machine) sent no heartbeat for
    seconds; the keeper sends one whenever a period of wall time passes without one."""
    import threading
    import time

    from fleet.run.shared_link import HeartbeatKeeper

    class Station:
        def __init__(self) -> None:
            self.heartbeats_sent = 0
            self.lock = threading.Lock()

        def send_heartbeat(self) -> None:
            with self.lock:
                self.heartbeats_sent += 1

    st = Station()
    with HeartbeatKeeper(st, period_s=0.2) as keeper:
        for _ in range(10):  # a loop that beats on its own: the keeper stays quiet
            st.send_heartbeat()
            time.sleep(0.05)
        assert keeper.sent == 0
        time.sleep(1.0)  # held up for five periods
    assert 2 <= keeper.sent <= 6
