"""The station's telemetry.tlog reads back with pymavlink and with mavlogdump."""

from __future__ import annotations

import struct
import subprocess
import sys

import numpy as np
import pytest

from fleet.link import LinkConfig, SimLink
from fleet.mavlink_profile import mavutil
from fleet.station import ScanSample, Station, StationConfig, TelemetryDecoder
from fleet.tlog import TlogWriter
from fleet.vehicle import Vehicle, VehicleConfig
from tests.fleet.conftest_mav import DT_S, FakeBody, ScriptedPlanner


@pytest.fixture(scope="module")
def tlog_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("tlog") / "telemetry.tlog"
    link = SimLink(LinkConfig.symmetric(latency_s=0.02, corrupt=0.02), np.random.default_rng(2))
    body = FakeBody()
    vehicle = Vehicle(1, body, link.vehicle_end(1), VehicleConfig(arena=(-5, -5, 5, 5)))
    planner = ScriptedPlanner({0: [(1.0, 0.0)]})
    with TlogWriter(path) as tlog:
        station = Station(planner, link.station_end(), StationConfig(n_robots=1), tlog=tlog)
        t = 0.0
        for _ in range(250):  # 5 s
            t = round(t + DT_S, 9)
            link.advance(t)
            body.step(t)
            vehicle.update(t)
            station.update(t)
        packets = tlog.packets
    return path, station, packets


def test_tlog_records_are_big_endian_microseconds_then_one_packet(tlog_run):
    path, station, packets = tlog_run
    data = path.read_bytes()
    stamps = []
    off = 0
    while off < len(data):
        (us,) = struct.unpack(">Q", data[off:off + 8])
        stamps.append(us)
        assert data[off + 8] == 0xFD  # a MAVLink 2 frame follows every stamp
        length = data[off + 9]
        signed = data[off + 10] & 1
        off += 8 + 10 + length + 2 + (13 if signed else 0)
    assert off == len(data)
    assert len(stamps) == packets
    assert stamps == sorted(stamps)
    assert stamps[0] >= 20_000 and stamps[-1] <= 5_000_000  # sim time, microseconds


def test_tlog_reads_back_with_mavutil(tlog_run):
    path, station, packets = tlog_run
    conn = mavutil.mavlink_connection(str(path))
    msgs = []
    for _ in range(packets + 10):
        m = conn.recv_match()
        if m is None:
            break
        msgs.append(m)
    conn.close()
    kinds = [m.get_type() for m in msgs]
    assert "BAD_DATA" not in kinds
    assert len(msgs) == packets
    sent = station.mav.packets_sent
    assert kinds.count("HEARTBEAT") >= 10  # vehicle (5 s at 1 Hz) and station heartbeats
    assert sum(1 for m in msgs if m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 255) == 5
    assert sum(1 for m in msgs if m.get_srcSystem() == 255) == sent
    assert {"LOCAL_POSITION_NED", "ATTITUDE", "OBSTACLE_DISTANCE", "COMMAND_ACK",
            "COMMAND_LONG", "SET_POSITION_TARGET_LOCAL_NED"} <= set(kinds)
    # timestamps are sim time
    t = [m._timestamp for m in msgs]
    assert 0.0 < t[0] < 0.1 and t[-1] <= 5.0 + 1e-6
    # the decoder replays the scans the station saw
    dec = TelemetryDecoder()
    scans = [s for m in msgs for s in dec.feed(m) if isinstance(s, ScanSample)]
    assert len(scans) == station.decoder.complete_scans
    assert len(scans) >= 8


def test_tlog_reads_back_with_mavlogdump(tlog_run):
    path, _, packets = tlog_run
    out = subprocess.run(
        [sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "HEARTBEAT", str(path)],
        capture_output=True, text=True, timeout=60, env={"MAVLINK20": "1", "PATH": ""},
    )
    assert out.returncode == 0, out.stderr
    lines = [ln for ln in out.stdout.splitlines() if "HEARTBEAT" in ln]
    conn = mavutil.mavlink_connection(str(path))
    reference = []
    for _ in range(packets):
        m = conn.recv_match(type="HEARTBEAT")
        if m is None:
            break
        reference.append(m)
    conn.close()
    assert len(lines) == len(reference) >= 10
    assert sum("type : 10," in ln for ln in lines) == sum(m.type == 10 for m in reference) >= 5
    assert sum("type : 6," in ln for ln in lines) == 5  # the station's own, 1 Hz for 5 s
    out = subprocess.run(
        [sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "OBSTACLE_DISTANCE", str(path)],
        capture_output=True, text=True, timeout=60, env={"MAVLINK20": "1", "PATH": ""},
    )
    assert out.returncode == 0 and out.stdout.count("OBSTACLE_DISTANCE") >= 8


def test_closed_writer_refuses_and_bad_epoch(tmp_path):
    w = TlogWriter(tmp_path / "a.tlog")
    w.close()
    with pytest.raises(ValueError, match="closed"):
        w.write(0.0, b"\xfd")
    with pytest.raises(ValueError, match="epoch_s"):
        TlogWriter(tmp_path / "b.tlog", epoch_s=-1.0)


def test_a_runs_tlog_starts_at_its_start_time_and_homes_at_the_geodetic_origin(tmp_path):
    """Tools show the day a run was made and a real place: stamps are the run's start
    (UTC) plus sim time, HOME_POSITION the world's origin (or the flag's) plus the start
    pose; runs that differ only there log the same other packets, stamps a constant apart."""
    import datetime as dt
    import math

    import worlds
    from fleet.config import OutputConfig, RunConfig
    from fleet.recording.tlog_read import read_tlog
    from fleet.run import run

    def go(run_id, **kw):
        res = run(RunConfig(world="fig6", max_steps=2, **kw), OutputConfig(out_dir=tmp_path, run_id=run_id, no_record=True))
        return res.summary, list(read_tlog(res.run_dir / "telemetry.tlog"))

    summary, recs = go("a")
    assert summary["collisions"]["measured"] is False  # teleport: robots are placed
    started = dt.datetime.fromisoformat(summary["started_utc"]).timestamp()
    assert started - 1.0 <= recs[0].t_s <= started + 30.0
    assert recs[-1].t_s - recs[0].t_s == pytest.approx(summary["sim_time_s"], abs=0.1)
    home = next(r.msg for r in recs if r.msg.get_type() == "HOME_POSITION")
    lat0, lon0, alt0 = worlds.DEFAULT_ORIGIN
    start = worlds.load_world("fig6").starts[0]
    assert home.latitude / 1e7 == pytest.approx(lat0 + math.degrees(start.y / 6378137.0), abs=1e-6)
    assert home.longitude / 1e7 == pytest.approx(
        lon0 + math.degrees(start.x / (6378137.0 * math.cos(math.radians(lat0)))), abs=1e-6)
    assert home.altitude == round(alt0 * 1000)
    # the same run with another origin: the same packets but the home, stamps a constant apart
    _, moved = go("b", origin=(-33.8568, 151.2153, 5.0))
    home = next(r.msg for r in moved if r.msg.get_type() == "HOME_POSITION")
    assert home.latitude / 1e7 == pytest.approx(-33.8568 + math.degrees(start.y / 6378137.0), abs=1e-6)
    assert home.altitude == 5000

    def packets(rs):
        return [bytes(r.msg.get_msgbuf()) for r in rs if r.msg.get_type() != "HOME_POSITION"]

    assert packets(moved) == packets(recs) and len(moved) == len(recs)
    assert len({b.us - a.us for a, b in zip(recs, moved)}) == 1
