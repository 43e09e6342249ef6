"""Cutting received bytes into MAVLink frames, per datagram or on a byte stream.

A MAVLink frame says its own length in its header, so a parser that trusts that byte can be
made to wait for bytes that never belong to the frame: a 20-byte datagram whose length byte
says 255 once made a vehicle swallow the next 250 bytes of good frames (7 requests, several
heartbeats). :class:`FrameCutter` never waits past what can be checked:

* On a datagram link (UDP, the simulated link) each datagram is cut on its own
  (:meth:`FrameCutter.datagram`): a frame never spills into the next datagram, and a frame
  cut short at the end of its datagram is dropped with it.
* On a stream link (serial, TCP) the bytes are one stream (:meth:`FrameCutter.stream`). A
  candidate frame that fails any check gives up only its start byte: the cutter looks for
  the next start byte (``0xFD`` or ``0xFE``) after it, so the good frames the bad one
  claimed are found again.

Checks on a candidate, in order: a start byte; MAVLink 2 incompatibility flags other than
signing (there are none); a message id this dialect knows (a frame of unknown id cannot be
checked: on a datagram it is skipped whole and counted ``unknown``, on a stream only its
start byte is skipped, since its length could be a lie); a payload no longer than the
message's full payload (MAVLink 2 only ever trims payloads); then pymavlink's decode,
which checks the CRC with the message's CRC extra. A stream keeps at most one incomplete
candidate waiting: at most 280 bytes, the longest MAVLink frame.
"""

from __future__ import annotations

import logging
from typing import Any

from fleet.mavlink_profile import mavlink, new_mav

log = logging.getLogger(__name__)

V1_START = 0xFE
V2_START = 0xFD
V1_HEADER = 6
V2_HEADER = 10
CRC_BYTES = 2
SIGNATURE_BYTES = 13
SIGNED_FLAG = 0x01

NEED, BAD, UNKNOWN, OK = "need", "bad", "unknown", "ok"
"""What :func:`frame_length` says of a candidate: header incomplete, not a frame of this
dialect, of an unknown message id (its length unchecked), or a frame of that length."""


def _payload_limit(msgid: int) -> int | None:
    """Full payload length (bytes) of message ``msgid``, or None when the dialect lacks it."""
    cls = mavlink.mavlink_map.get(msgid)
    return None if cls is None else int(cls.unpacker.size)


def frame_length(buf: bytes | bytearray, at: int) -> tuple[str, int]:
    """``(status, length)`` of the candidate frame starting at ``buf[at]`` (a start byte),
    from its header alone; ``status`` is one of :data:`NEED`, :data:`BAD`,
    :data:`UNKNOWN`, :data:`OK` and ``length`` the frame's length in bytes as its header
    gives it (0 for NEED and BAD)."""
    n = len(buf) - at
    if buf[at] == V2_START:
        if n < V2_HEADER:
            return NEED, 0
        plen, flags = buf[at + 1], buf[at + 2]
        if flags & ~SIGNED_FLAG:
            return BAD, 0
        msgid = buf[at + 7] | (buf[at + 8] << 8) | (buf[at + 9] << 16)
        length = V2_HEADER + plen + CRC_BYTES + (SIGNATURE_BYTES if flags & SIGNED_FLAG else 0)
    else:
        if n < V1_HEADER:
            return NEED, 0
        plen, msgid = buf[at + 1], buf[at + 5]
        length = V1_HEADER + plen + CRC_BYTES
    limit = _payload_limit(msgid)
    if limit is None:
        return UNKNOWN, length
    if plen > limit:
        return BAD, 0
    return OK, length


class FrameCutter:
    """Frames out of datagrams or a byte stream, decoded, with counts of what was refused.

    Parameters
    ----------
    sysid, compid : int
        Ids of the pymavlink decoder (they matter only for its bookkeeping).

    Attributes
    ----------
    bad_frames : int
        Candidates refused (bad start, flags, length or CRC) and runs of bytes that held
        no start byte.
    unknown : int
        Frames of a message id the dialect does not know.
    parser_errors : int
        Frames pymavlink failed on with anything but its own error (never seen; counted
        so that hostile input can never stop a robot).
    dropped_bytes : int
        Bytes given up: garbage between frames, refused start bytes, datagram tails.
    """

    def __init__(self, sysid: int = 255, compid: int = 0) -> None:
        self._mav = new_mav(sysid, compid)
        self._buf = bytearray()
        self.bad_frames = 0
        self.unknown = 0
        self.parser_errors = 0
        self.dropped_bytes = 0

    def datagram(self, data: bytes) -> list[Any]:
        """Every good message in one datagram; nothing of it is kept for later."""
        msgs, rest = self._cut(bytes(data), stream=False)
        if rest:
            self.bad_frames += 1
            self.dropped_bytes += rest
        return msgs

    def stream(self, data: bytes) -> list[Any]:
        """Every good message completed by ``data``, appended to what a stream left over."""
        self._buf += data
        msgs, rest = self._cut(bytes(self._buf), stream=True)
        self._buf = self._buf[len(self._buf) - rest:] if rest else bytearray()
        return msgs

    @property
    def waiting(self) -> int:
        """Bytes of an incomplete frame held for the stream's next bytes."""
        return len(self._buf)

    def _next_start(self, buf: bytes, at: int) -> int:
        a, b = buf.find(b"\xfd", at), buf.find(b"\xfe", at)
        if a < 0:
            return b
        return a if b < 0 else min(a, b)

    def _cut(self, buf: bytes, *, stream: bool) -> tuple[list[Any], int]:
        """Decode the frames of ``buf``; returns them and the length of the tail left
        (an incomplete candidate, kept by a stream, dropped by a datagram)."""
        out: list[Any] = []
        at, n = 0, len(buf)
        while at < n:
            start = self._next_start(buf, at)
            if start < 0:
                self.bad_frames += 1
                self.dropped_bytes += n - at
                return out, 0
            if start > at:
                self.bad_frames += 1
                self.dropped_bytes += start - at
                at = start
            status, length = frame_length(buf, at)
            if status == NEED:
                return out, n - at
            if status == UNKNOWN:
                self.unknown += 1
                whole = not stream and at + length <= n
                self.dropped_bytes += length if whole else 1
                at += length if whole else 1
                continue
            if status == BAD:
                self.bad_frames += 1
                self.dropped_bytes += 1
                at += 1
                continue
            if at + length > n:
                return out, n - at
            msg = self._decode(buf[at:at + length])
            if msg is None:
                self.dropped_bytes += 1
                at += 1
                continue
            out.append(msg)
            at += length
        return out, 0

    def _decode(self, frame: bytes) -> Any:
        try:
            return self._mav.decode(bytearray(frame))
        except mavlink.MAVError:
            self.bad_frames += 1
        except Exception as exc:  # noqa: BLE001 - a parser fault must not stop the robot
            log.debug("MAVLink decode fault on hostile input: %r", exc)
            self.parser_errors += 1
        return None
