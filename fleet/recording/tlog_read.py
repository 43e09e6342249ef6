"""Reading a telemetry log (``.tlog``) back into MAVLink messages.

A tlog is a sequence of records, each an 8-byte big-endian timestamp in microseconds
followed by one raw MAVLink packet (v1 ``0xFE`` or v2 ``0xFD``; a v2 packet is followed
by a 13-byte signature when its incompatibility flags say it is signed). There is no
header and no separator, so each packet's length comes from its own header.
"""

from __future__ import annotations

import logging
import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fleet.mavlink_profile import new_mav

log = logging.getLogger(__name__)

_STAMP = struct.Struct(">Q")
_V1, _V2 = 0xFE, 0xFD
_SIGNED = 0x01


@dataclass(frozen=True)
class TlogRecord:
    """One decoded record: ``t_s`` the tlog timestamp (seconds since 1970 UTC), ``msg`` the
    message, ``index`` its record number (0-based), ``us`` the timestamp as stored (integer
    microseconds: differences of these are exact)."""

    t_s: float
    msg: Any
    index: int
    us: int = 0


def _packet_length(data: bytes, at: int) -> int | None:
    """Length of the packet starting at ``data[at]``, or None when it is not a packet."""
    if at >= len(data):
        return None
    magic = data[at]
    if magic == _V2 and at + 3 <= len(data):
        signed = data[at + 2] & _SIGNED
        return 10 + data[at + 1] + 2 + (13 if signed else 0)
    if magic == _V1 and at + 2 <= len(data):
        return 6 + data[at + 1] + 2
    return None


def read_tlog(path: str | os.PathLike[str]) -> Iterator[TlogRecord]:
    """Yield every well-formed message of a tlog in file order.

    Packets whose CRC fails are skipped (and counted in the log at debug level); a record
    cut short at the end of the file (a run killed mid-write) ends the iteration with a
    warning.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When a record does not start with a MAVLink packet: the message names the file,
        the record number and its byte offset.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no telemetry log at {p}")
    data = p.read_bytes()
    mav = new_mav(255, 0)
    at = 0
    index = 0
    bad = 0
    while at < len(data):
        if at + _STAMP.size > len(data):
            log.warning("%s: %d trailing bytes after record %d ignored", p, len(data) - at, index)
            break
        (us,) = _STAMP.unpack_from(data, at)
        start = at + _STAMP.size
        length = _packet_length(data, start)
        if length is None:
            first = f"0x{data[start]:02x}" if start < len(data) else "end of file"
            raise ValueError(
                f"{p}: record {index} at byte {at}: expected a MAVLink packet (0xfd or 0xfe) "
                f"after the timestamp, found {first}"
            )
        end = start + length
        if end > len(data):
            log.warning("%s: record %d at byte %d is cut short; stopping there", p, index, at)
            break
        msgs = mav.parse_buffer(data[start:end]) or []
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                bad += 1
                continue
            yield TlogRecord(us / 1e6, msg, index, us)
        at = end
        index += 1
    if bad:
        log.debug("%s: %d packets failed to decode", p, bad)
