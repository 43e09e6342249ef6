"""MAVProxy, a standard ground station, connects to a simulated vehicle and drives it.

MAVProxy is an optional tool (``pip install MAVProxy``); without it this module is skipped and
the pymavlink client test (``test_third_party_gcs.py``) covers the same path. MAVProxy runs
headless (console commands on its stdin, only the link/mode/arm/cmdlong/param modules), on
loopback, and is killed at the end; every wait is bounded.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fleet.mavlink_profile import RoverMode
from tests.fleet.test_third_party_gcs import VehicleServer, _free_udp_port


def _mavproxy() -> str | None:
    local = Path(sys.executable).with_name("mavproxy.py")
    return str(local) if local.exists() else shutil.which("mavproxy.py")


MAVPROXY = _mavproxy()
pytestmark = pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed")


class Console:
    """MAVProxy's console over pipes, read without blocking."""

    def __init__(self, port: int, cwd: Path) -> None:
        cmd = [sys.executable, MAVPROXY, f"--master=udpin:127.0.0.1:{port}", "--no-state",
               "--default-modules=link,mode,arm,cmdlong,param,fence"]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, cwd=cwd,
                                     env={**os.environ, "MAVLINK20": "1"})
        os.set_blocking(self.proc.stdout.fileno(), False)
        self.out = b""

    def _read(self) -> None:
        try:
            chunk = os.read(self.proc.stdout.fileno(), 65536)
        except BlockingIOError:
            return
        self.out += chunk

    def wait_for(self, text: str, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self._read()
            if text.encode() in self.out:
                return True
            time.sleep(0.02)
        return False

    def send(self, line: str) -> None:
        self.proc.stdin.write((line + "\n").encode())
        self.proc.stdin.flush()

    def close(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=5)


def test_mavproxy_sets_guided_arms_and_sends_a_body_frame_position(tmp_path):
    port = _free_udp_port()
    console = Console(port, tmp_path)
    server = VehicleServer(port)
    server.start()
    try:
        assert console.wait_for("online system 1", 15.0), console.out.decode()[-500:]
        assert console.wait_for("Mode HOLD", 5.0)
        # MAVProxy fetches the parameter list on connect and sets only what it knows
        assert console.wait_for("Received 8 parameters", 10.0), console.out.decode()[-500:]
        console.send("param set WP_SPEED 2")
        console.send("mode GUIDED")
        assert console.wait_for("DO_SET_MODE: ACCEPTED", 5.0), console.out.decode()[-500:]
        console.send("arm throttle")
        assert console.wait_for("COMPONENT_ARM_DISARM: ACCEPTED", 5.0), console.out.decode()[-500:]
        # MAVProxy's "position" is MAV_FRAME_BODY_NED, mask 3576: 2 m forward, 1 m right.
        # The tank faces east, so that is ENU (2, -1).
        console.send("position 2 1 0")
        end = time.monotonic() + 10.0
        while time.monotonic() < end and not (
                abs(server.body.x - 2.0) < 0.02 and abs(server.body.y + 1.0) < 0.02):
            time.sleep(0.05)
        assert (server.body.x, server.body.y) == pytest.approx((2.0, -1.0), abs=0.02)
        v = server.vehicle
        assert v is not None and v.mode == RoverMode.GUIDED and v.armed
        assert v.params["WP_SPEED"] == 2.0
        assert v.stats.failsafes == 0  # MAVProxy's 1 Hz heartbeat keeps the link alive
        assert len(server.body.moves) == 1
        # its fence module reads SYS_STATUS: no fence here, and none breached
        console._read()
        assert b"fence breach" not in console.out, console.out.decode()[-500:]
    finally:
        server.stop.set()
        server.join(timeout=5.0)
        console.close()
    assert server.error is None
