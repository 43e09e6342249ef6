"""Reading a telemetry log (``.tlog``) back into MAVLink messages.

A tlog is a sequence of records, each an 8-byte big-endian timestamp in microseconds
followed by one raw MAVLink packet (v1 ``0xFE`` or v2 ``0xFD``; a v2 packet is followed
by a 13-byte signature when its incompatibility flags say it is signed). There is no
header and no separator, so each packet's length comes from its own header. A run killed
outright leaves a log whose last record may be cut anywhere, even right after its
timestamp: the log is read up to its last whole record and the rest counted
(:attr:`TlogContents.dropped_bytes`).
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
    """Length of the packet starting at ``data[at]`` from its header; None when the file
    ends before the header does. Raises ``LookupError`` when ``data[at]`` starts no packet."""
    if at >= len(data):
        return None
    magic = data[at]
    if magic == _V2:
        if at + 3 > len(data):
            return None
        signed = data[at + 2] & _SIGNED
        return 10 + data[at + 1] + 2 + (13 if signed else 0)
    if magic == _V1:
        if at + 2 > len(data):
            return None
        return 6 + data[at + 1] + 2
    raise LookupError(magic)


@dataclass
class TlogContents:
    """A whole tlog read: its records, and what its end lost.

    ``dropped_bytes`` is the length of a last record cut short (a run killed while writing
    it, or its last buffered bytes never written): everything before it is read.
    ``bad_packets`` counts packets whose CRC failed (skipped).
    """

    records: list[TlogRecord]
    dropped_bytes: int = 0
    bad_packets: int = 0


def load_tlog(path: str | os.PathLike[str]) -> TlogContents:
    """Every well-formed message of a tlog, and how much of a cut-short end was dropped.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    ValueError
        When a record does not start with a MAVLink packet: the message names the file,
        the record number and its byte offset.
    """
    out = TlogContents([])
    out.records = list(_records(Path(path), out))
    return out


def read_tlog(path: str | os.PathLike[str]) -> Iterator[TlogRecord]:
    """Yield every well-formed message of a tlog in file order (see :func:`load_tlog`); a
    record cut short at the end of the file ends the iteration with a warning."""
    yield from _records(Path(path), TlogContents([]))


def _records(p: Path, stats: TlogContents) -> Iterator[TlogRecord]:
    if not p.is_file():
        raise FileNotFoundError(f"no telemetry log at {p}")
    data = p.read_bytes()
    mav = new_mav(255, 0)
    at = 0
    index = 0
    while at < len(data):
        start = at + _STAMP.size
        try:
            length = _packet_length(data, start) if start <= len(data) else None
        except LookupError:
            raise ValueError(
                f"{p}: record {index} at byte {at}: expected a MAVLink packet (0xfd or 0xfe) "
                f"after the timestamp, found 0x{data[start]:02x}") from None
        if length is None or start + length > len(data):
            stats.dropped_bytes = len(data) - at
            log.warning("%s: the last record (%d of %d bytes, at byte %d) is cut short: "
                        "dropped", p, len(data) - at, _STAMP.size + (length or 0), at)
            break
        (us,) = _STAMP.unpack_from(data, at)
        end = start + length
        for msg in mav.parse_buffer(data[start:end]) or []:
            if msg.get_type() == "BAD_DATA":
                stats.bad_packets += 1
                continue
            yield TlogRecord(us / 1e6, msg, index, us)
        at = end
        index += 1
    if stats.bad_packets:
        log.debug("%s: %d packets failed to decode", p, stats.bad_packets)
