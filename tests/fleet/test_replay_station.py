"""Replay against a live MAVLink run: vehicles, a lossy SimLink, the station and the real
horizon planner; the station's telemetry.tlog alone must rebuild the planner's map."""

from __future__ import annotations

import numpy as np
import pytest

from fleet.link import LinkConfig, SimLink
from fleet.recording import Recording, mapgrid
from fleet.recording.replay import replay_tlog
from fleet.station import Station, StationConfig
from fleet.tlog import TlogWriter
from fleet.vehicle import Vehicle, VehicleConfig
from planning import HorizonConfig, HorizonPlanner
from tests.fleet.conftest_mav import DT_S, FakeBody
from tests.fleet.test_recording_support import small_world
from tests.fleet.test_replay_support import cast

MAX_SIM_S = 150.0


def _body(world, x, y, yaw):
    body = FakeBody(x, y, yaw, n_beams=360, scan_period_s=0.25, max_range_m=3.0)

    def ranges(angles):
        r = cast(world, np.array([body.x, body.y]), angles + body.yaw)
        return np.where(r <= 3.0, r, np.inf)

    body.ranges_fn = ranges
    return body


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    world = small_world()
    folder = tmp_path_factory.mktemp("live")
    tlog_path = folder / "telemetry.tlog"
    link = SimLink(LinkConfig.symmetric(latency_s=0.03, loss=0.02), np.random.default_rng(3))
    bodies = [_body(world, p.x, p.y, p.yaw) for p in world.starts]
    vcfg = VehicleConfig(arena=world.domain, speed_mps=1.0, scan_rate_hz=4.0)
    vehicles = [Vehicle(i + 1, b, link.vehicle_end(i + 1), vcfg) for i, b in enumerate(bodies)]
    planner = HorizonPlanner(len(bodies), HorizonConfig(bounds=world.domain, step_cap=6),
                             np.random.default_rng(0))
    with TlogWriter(tlog_path) as tlog:
        station = Station(planner, link.station_end(), StationConfig(n_robots=len(bodies)), tlog=tlog)
        t = 0.0
        while t < MAX_SIM_S and not station.done:
            t = round(t + DT_S, 9)
            link.advance(t)
            for b, v in zip(bodies, vehicles):
                b.step(t)
                v.update(t)
            station.update(t)
    return world, tlog_path, planner, station, folder


def test_live_run_explored_something(live):
    _, _, planner, station, _ = live
    assert station.stats()["observations"] >= 4
    assert planner.explored_map.explored_fraction() > 0.3


def test_replay_of_the_tlog_reproduces_the_live_map(live):
    world, tlog_path, planner, station, folder = live
    result = replay_tlog(tlog_path, out_dir=folder / "replay", world=world)
    want = planner.explored_map
    assert mapgrid.iou(result.explored_map.free_mask, want.free_mask) >= 0.99
    assert mapgrid.iou(~result.explored_map.unknown_mask, ~want.unknown_mask) >= 0.99
    steps = result.summary["steps"]
    assert sum(steps.values()) == station.stats()["observations"]
    recording = Recording(folder / "replay" / "recording.rrd")
    assert recording.vantage_steps() == steps
    _, _, grid = recording.maps()[-1]
    assert mapgrid.iou(grid.free_mask, want.free_mask) >= 0.99
