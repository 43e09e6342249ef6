"""Signed packets captured in one session are refused by ``fleet vehicles`` started after it
(a second process over loopback UDP), and counted; the real station is not locked out."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import time

import numpy as np

from fleet.link import LinkConfig, SimLink, UrlLink
from fleet.link.endpoint import MavEndpoint
from fleet.mavlink_profile import RoverMode, mavlink
from fleet.signing import SigningConfig, write_key
from fleet.vehicle import Vehicle
from tests.fleet.conftest_mav import DT_S, FakeBody, command_long, heartbeat, position_target

KEY = bytes(range(7, 39))


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _capture_a_session() -> list[bytes]:
    """A station arms a vehicle, sets GUIDED and sends it a target; the signed frames it
    sent, which that vehicle accepted."""
    cfg = SigningConfig(KEY)
    link = SimLink(LinkConfig.ideal(), np.random.default_rng(0))
    body = FakeBody()
    vehicle = Vehicle(1, body, link.vehicle_end(1), _vehicle_config(cfg))
    gcs = MavEndpoint(link.station_end(), 255, 190, signing=cfg)
    frames = [gcs.send(heartbeat(), 0.0),
              gcs.send(command_long(1, mavlink.MAV_CMD_DO_SET_MODE, 1, RoverMode.GUIDED), 0.0),
              gcs.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), 0.0),
              gcs.send(position_target(1, 0.5, 0.3), 0.0)]
    t = 0.0
    for _ in range(20):
        t = round(t + DT_S, 9)
        link.advance(t)
        body.step(t)
        vehicle.update(t)
    assert vehicle.armed and vehicle.mode == RoverMode.GUIDED and body.moves
    return frames


def _vehicle_config(cfg: SigningConfig):
    from fleet.vehicle import VehicleConfig

    return VehicleConfig(arena=(-5, -5, 5, 5), signing=cfg)


def _poll(ep: MavEndpoint, seconds: float) -> list:
    out: list = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        out.extend(ep.poll(0.0))
        time.sleep(0.01)
    return out


def test_packets_captured_before_a_restart_are_refused_and_counted(tmp_path):
    captured = _capture_a_session()
    key = write_key(tmp_path / "fleet.key", KEY)
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    port = _free_udp_port()
    vehicles = subprocess.Popen(
        [exe, "vehicles", "--world", "fig1", "--robots", "1", "--motion", "teleport",
         "--serve", f"udpin:127.0.0.1:{port}", "--signing-key", str(key),
         "--linger", "0.5", "--max-sim-time", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with UrlLink(f"udpout:127.0.0.1:{port}") as link:
            attacker = MavEndpoint(link, 255, 190, signing=SigningConfig(KEY))
            # the attacker replays the capture until the vehicles answer (they start up)
            heard: list = []
            deadline = time.monotonic() + 60
            while not heard and time.monotonic() < deadline:
                for frame in captured:
                    link.send(frame)
                heard = [m for m in _poll(attacker, 0.3) if m.get_type() == "HEARTBEAT"]
            assert heard, "fleet vehicles never answered"
            seen: list = []
            for _ in range(4):  # and a few times more, once they are up for sure
                for frame in captured:
                    link.send(frame)
                seen += _poll(attacker, 0.4)
            beats = [m for m in seen if m.get_type() == "HEARTBEAT"]
            assert beats and all(m.custom_mode == RoverMode.HOLD for m in beats)
            assert not any(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED for m in beats)
            assert not [m for m in seen if m.get_type() in ("COMMAND_ACK", "POSITION_TARGET_LOCAL_NED")]
            # the real station, signing from the clock, is heard at once
            station = MavEndpoint(link, 255, 190, signing=SigningConfig(KEY))
            acks: list = []
            for _ in range(20):
                station.send(heartbeat(), 0.0)
                station.send(command_long(1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1), 0.0)
                acks = [m for m in _poll(station, 0.2) if m.get_type() == "COMMAND_ACK"]
                if acks:
                    break
            assert acks and acks[0].result == mavlink.MAV_RESULT_ACCEPTED
        out, err = vehicles.communicate(timeout=60)  # it lingers 0.5 s after our last heartbeat
    finally:
        if vehicles.poll() is None:
            vehicles.kill()
            vehicles.wait(timeout=10)
    assert vehicles.returncode == 0, err
    m = re.search(r"signing: (\d+) packets accepted, (\d+) unsigned, (\d+) badly signed and (\d+) replayed", out)
    assert m is not None, out
    accepted, unsigned, bad, replayed = (int(g) for g in m.groups())
    assert replayed >= 5 * 4 and unsigned == 0 and bad == 0 and accepted >= 2
