"""Frames cut per datagram and resynchronised on a stream: one bad frame costs only itself."""

from __future__ import annotations

import numpy as np
import pytest

from fleet.link.framing import BAD, NEED, OK, UNKNOWN, FrameCutter, frame_length
from fleet.mavlink_profile import mavlink, new_mav

ENC = new_mav(255, 190)


def _frame(i: int) -> bytes:
    msg = mavlink.MAVLink_command_long_message(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, i, 0, 0, 0, 0, 0, 0)
    return bytes(msg.pack(ENC))


def _liar(length: int = 255, msgid: int = mavlink.MAVLINK_MSG_ID_HEARTBEAT, size: int = 20) -> bytes:
    """A 20-byte datagram whose MAVLink 2 header claims a ``length``-byte payload."""
    head = bytes([0xFD, length, 0, 0, 7, 255, 190, msgid & 0xFF, (msgid >> 8) & 0xFF, msgid >> 16])
    return head + bytes(size - len(head))


def _params(msgs) -> list[float]:
    return [m.param1 for m in msgs]


def test_frame_length_reads_the_header_and_refuses_what_cannot_be_a_frame():
    good = _frame(3)
    assert frame_length(good, 0) == (OK, len(good))
    assert frame_length(good[:9], 0) == (NEED, 0)
    # a heartbeat's full payload is 9 bytes: a header claiming 255 is no heartbeat
    assert frame_length(_liar(255), 0) == (BAD, 0)
    # an unknown incompatibility flag (only signing exists)
    assert frame_length(bytes([0xFD, 9, 0x02]) + bytes(7), 0) == (BAD, 0)
    # a message id the dialect lacks: its length is taken from the header, unchecked
    assert frame_length(_liar(30, msgid=0xABCDE), 0) == (UNKNOWN, 10 + 30 + 2)


def test_a_datagram_never_spills_into_the_next():
    cutter = FrameCutter()
    # the attack of issue 20: a datagram claiming 255 bytes, then good requests
    out = cutter.datagram(_liar(255))
    assert out == [] and cutter.bad_frames >= 1
    assert _params(cutter.datagram(_frame(1))) == [1]
    # a frame cut short at the end of its datagram goes with it
    assert cutter.datagram(_frame(2)[:-5]) == []
    assert _params(cutter.datagram(_frame(3))) == [3]
    # a liar whose claimed length is a plausible one (a long message id) cannot hold the next
    # datagram either
    long_liar = _liar(200, msgid=mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE)
    assert cutter.datagram(long_liar) == []
    assert _params(cutter.datagram(_frame(4))) == [4]
    # several frames in one datagram, with garbage between them
    assert _params(cutter.datagram(_frame(5) + b"\x00\x01" + _frame(6))) == [5, 6]
    assert cutter.waiting == 0


def test_a_stream_resynchronises_on_the_next_start_byte():
    cutter = FrameCutter()
    # a bad length: the liar's own start byte is all it costs
    data = _liar(255) + _frame(1) + _frame(2)
    assert _params(cutter.stream(data)) == [1, 2]
    # a bad CRC inside a frame of plausible length: the frames after it are found again
    bad = bytearray(_frame(3))
    bad[15] ^= 0x10
    assert _params(cutter.stream(bytes(bad) + _frame(4))) == [4]
    # a frame split across reads waits for its tail, and only for that
    whole = _frame(5) + _frame(6)
    assert cutter.stream(whole[:7]) == []
    assert cutter.waiting == 7
    assert _params(cutter.stream(whole[7:])) == [5, 6]
    assert cutter.waiting == 0
    # a frame that claims an unknown message id and a long payload does not hold the stream
    assert _params(cutter.stream(_liar(250, msgid=0xABCDE, size=12) + _frame(7))) == [7]


@pytest.mark.parametrize("mode", ["datagram", "stream"])
def test_seeded_garbage_around_good_frames_loses_no_good_frame(mode):
    """Random garbage (some of it start bytes and headers) between good frames: on a stream
    every good frame is recovered; per datagram, every datagram that holds one whole good
    frame gives it."""
    rng = np.random.default_rng(20)
    cutter = FrameCutter()
    got: list[float] = []
    sent = []
    for i in range(300):
        junk = bytes(rng.integers(0, 256, size=int(rng.integers(0, 40))).tolist())
        if rng.random() < 0.3:
            junk += _liar(int(rng.integers(0, 256)), msgid=int(rng.integers(0, 400)), size=int(rng.integers(10, 30)))
        frame = _frame(i)
        sent.append(float(i))
        if mode == "stream":
            got += _params(cutter.stream(junk + frame))
        else:
            got += _params(cutter.datagram(junk))
            got += _params(cutter.datagram(frame))
    # (on the stream, a junk start byte whose header claims more bytes than follow holds the
    # next good frame back only until the bytes after it are in)
    assert got == sent
    assert cutter.bad_frames > 0
