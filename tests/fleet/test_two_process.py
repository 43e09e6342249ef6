"""``fleet vehicles`` and ``fleet station`` as two processes on loopback UDP explore a world
and reach the same vantage points as ``fleet run`` over a perfect simulated link."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys

import numpy as np
import pytest

from fleet.config import OutputConfig, RunConfig
from fleet.run import run

WORLD = "fig1"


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


def test_two_processes_reach_the_same_vantage_points_as_fleet_run(tmp_path):
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    assert exe is not None
    port = _free_udp_port()
    vehicles = subprocess.Popen(
        [exe, "vehicles", "--world", WORLD, "--robots", "1", "--motion", "teleport",
         "--serve", f"udpout:127.0.0.1:{port}", "--linger", "2", "--max-sim-time", "90"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        station = subprocess.run(
            [exe, "station", "--connect", f"udpin:127.0.0.1:{port}", "--world", WORLD,
             "--robots", "1", "--out", str(tmp_path), "--run-id", "station", "--no-record",
             "--max-sim-time", "90"],
            capture_output=True, text=True, timeout=120)
        v_out, v_err = vehicles.communicate(timeout=30)
    finally:
        if vehicles.poll() is None:
            vehicles.kill()
            vehicles.wait(timeout=10)
    assert station.returncode == 0, station.stderr
    assert vehicles.returncode == 0, v_err
    assert "station_left" in v_out
    remote = json.loads((tmp_path / "station" / "summary.json").read_text())
    assert remote["ended"] == "completed"
    assert (tmp_path / "station" / "telemetry.tlog").stat().st_size > 1000

    local = run(RunConfig(world=WORLD, robots=1, motion="teleport"),
                OutputConfig(out_dir=tmp_path, run_id="local", no_record=True)).summary
    assert local["ended"] == "completed"
    a = _distinct(local["vantage_points"][0])
    b = _distinct(remote["vantage_points"][0])
    assert a.shape == b.shape and a.shape[0] >= 2
    assert np.abs(a - b).max() < 1e-3
    assert remote["coverage"]["boundary"] == pytest.approx(local["coverage"]["boundary"], abs=0.01)
