"""Real links from pymavlink connection strings carry bytes both ways (loopback only)."""

from __future__ import annotations

import socket
import time

import pytest

from fleet.link import Link, UrlLink
from fleet.mavlink_profile import mavlink, new_mav


def _free_port(kind: int) -> int:
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _recv_until(link: UrlLink, n: int, timeout_s: float = 3.0) -> bytes:
    out = b""
    end = time.monotonic() + timeout_s
    while len(out) < n and time.monotonic() < end:
        out += link.recv()
        time.sleep(0.005)
    return out


def _frame(i: int) -> bytes:
    return bytes(mavlink.MAVLink_heartbeat_message(10, 3, 0, i, 0, 3).pack(new_mav(1, 1)))


def test_udp_in_and_out_exchange_mavlink_frames():
    port = _free_port(socket.SOCK_DGRAM)
    with UrlLink(f"udpin:127.0.0.1:{port}") as server, UrlLink(f"udpout:127.0.0.1:{port}") as client:
        assert isinstance(server, Link) and isinstance(client, Link)
        assert server.recv() == b""  # never blocks
        frames = [_frame(i) for i in range(5)]
        for f in frames:
            client.send(f)
        got = _recv_until(server, sum(map(len, frames)))
        assert got == b"".join(frames)
        server.send(frames[0])  # udpin answers whoever wrote to it
        assert _recv_until(client, len(frames[0])) == frames[0]
        assert client.bytes_sent == len(got) and server.bytes_received == len(got)


def test_tcp_client_and_server_exchange_bytes():
    port = _free_port(socket.SOCK_STREAM)
    with UrlLink(f"tcpin:127.0.0.1:{port}") as server:
        with UrlLink(f"tcp:127.0.0.1:{port}") as client:
            end = time.monotonic() + 3.0
            payload = _frame(7)
            got = b""
            while time.monotonic() < end and len(got) < len(payload):
                client.send(payload)
                got += server.recv()
                time.sleep(0.02)
            assert got[: len(payload)] == payload


def test_bad_connection_string_is_a_clear_error():
    with pytest.raises(ValueError, match="connection string"):
        UrlLink("")
    with pytest.raises(ValueError, match="cannot open"):
        UrlLink("/nonexistent/serial/device")


def test_a_vehicle_behind_udp_answers_right_after_a_datagram_that_claims_255_bytes():
    """The attack of issue 20 over a real socket: a 20-byte datagram whose length byte says
    255, then valid requests; each is answered within 0.2 s of the vehicle's time (it was
    deaf for about 250 bytes, 7 requests, when one parser spanned datagrams)."""
    from fleet.vehicle import Vehicle
    from tests.fleet.conftest_mav import FakeBody, command_long

    port = _free_port(socket.SOCK_DGRAM)
    enc = new_mav(255, 190)
    with UrlLink(f"udpin:127.0.0.1:{port}") as link, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        vehicle = Vehicle(1, FakeBody(), link)
        gcs.settimeout(0.0)
        liar = bytes([0xFD, 255, 0, 0, 0, 255, 190, 0, 0, 0]) + bytes(10)
        t = 0.0
        waits = []
        for i in range(7):
            gcs.sendto(liar, ("127.0.0.1", port))
            ask = command_long(1, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_HOME_POSITION)
            gcs.sendto(bytes(ask.pack(enc)), ("127.0.0.1", port))
            asked_at = t
            answered = None
            deadline = time.monotonic() + 3.0
            while answered is None and time.monotonic() < deadline:
                time.sleep(0.005)
                t = round(t + 0.02, 9)
                vehicle.update(t)
                parser = new_mav(255, 190)
                while True:
                    try:
                        data = gcs.recv(65535)
                    except BlockingIOError:
                        break
                    for m in parser.parse_buffer(data) or []:
                        if m.get_type() == "COMMAND_ACK" and m.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
                            answered = t
            assert answered is not None, f"request {i} never answered"
            waits.append(answered - asked_at)
        assert max(waits) <= 0.2 + 1e-9, waits
        assert vehicle.mav.bad_frames >= 7
