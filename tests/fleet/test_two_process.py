"""``fleet vehicles`` and ``fleet station`` as two processes on loopback UDP explore a world
and reach the same vantage points as ``fleet run`` over a perfect simulated link.

The two processes pace themselves to the wall clock and start at different moments, so
their sim clocks are offset and every message arrives with its own jitter: the station
must judge arrivals and scans on the vehicles' clocks, and hand the fleet's scans to the
planner in robot order, for the two runs to agree."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from fleet.config import OutputConfig, RunConfig
from fleet.run import run


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _distinct(path: list[list[float]], tol: float = 0.01) -> np.ndarray:
    """Vantage points with consecutive repeats (a re-observation in place) merged."""
    out: list[np.ndarray] = []
    for p in np.asarray(path, dtype=float)[:, :2]:
        if not out or np.hypot(*(p - out[-1])) > tol:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize(("world", "robots"), [("fig1", 1), ("fig7", 2)])
def test_two_processes_reach_the_same_vantage_points_as_fleet_run(tmp_path, world, robots):
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    assert exe is not None
    port = _free_udp_port()
    # the station listens first, as a ground station does; the vehicles come up after it
    station = subprocess.Popen(
        [exe, "station", "--connect", f"udpin:127.0.0.1:{port}", "--world", world,
         "--robots", str(robots), "--out", str(tmp_path), "--run-id", "station", "--no-record",
         "--max-sim-time", "90"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.5)
    vehicles = subprocess.Popen(
        [exe, "vehicles", "--world", world, "--robots", str(robots), "--motion", "teleport",
         "--serve", f"udpout:127.0.0.1:{port}", "--linger", "2", "--max-sim-time", "90"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        s_out, s_err = station.communicate(timeout=120)
        v_out, v_err = vehicles.communicate(timeout=120)  # --linger is sim time: slow on a busy machine
    finally:
        for proc in (station, vehicles):
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
    assert station.returncode == 0, s_err
    assert vehicles.returncode == 0, v_err
    assert "station_left" in v_out
    remote = json.loads((tmp_path / "station" / "summary.json").read_text())
    assert remote["ended"] == "finished"
    assert (tmp_path / "station" / "telemetry.tlog").stat().st_size > 1000

    local = run(RunConfig(world=world, robots=robots, motion="teleport", scene="bullet"),
                OutputConfig(out_dir=tmp_path, run_id="local", no_record=True)).summary
    assert local["ended"] == "finished"
    assert remote["steps"]["per_robot"] == local["steps"]["per_robot"]
    for robot in range(robots):
        a = _distinct(local["vantage_points"][robot])
        b = _distinct(remote["vantage_points"][robot])
        assert a.shape == b.shape and a.shape[0] >= 2, robot
        assert np.abs(a - b).max() < 1e-3, robot
    assert sum(local["steps"]["per_robot"]) >= 3 * robots  # a real exploration, not a step
    assert remote["coverage"]["boundary"] == pytest.approx(local["coverage"]["boundary"], abs=0.01)
