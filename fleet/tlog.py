"""Telemetry logs (``.tlog``): every MAVLink packet a station saw, as ground stations write them.

Format: for each packet, an 8-byte big-endian unsigned timestamp in microseconds followed
by the raw packet bytes, nothing else (no header, no separators). pymavlink reads it with
``mavutil.mavlink_connection("x.tlog")`` and ``mavlogdump.py``.

Timestamps are sim time plus ``epoch_s``: a run passes its start time (seconds since 1970
UTC), so that tools show the day and hour it ran; the packets themselves are those of any
equal run. Only whole frames are written: the station logs each packet it sent and each
well-formed packet it received (signature-refused ones included, so a log shows an
attack), not the bytes of frames that failed their CRC.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import BinaryIO

from fleet.files import file_error

_STAMP = struct.Struct(">Q")
FLUSH_EVERY_US = 1_000_000
"""The file is flushed once a second of its stamps: a run killed outright loses at most the
last second of its telemetry (and a partial last record, which readers drop)."""


class TlogWriter:
    """Append packets to a tlog file.

    Parameters
    ----------
    path : path-like
        The file to create (truncated if it exists); parent folders are created.
    epoch_s : float
        Seconds added to sim time in every timestamp.
    """

    def __init__(self, path: str | os.PathLike, *, epoch_s: float = 0.0) -> None:
        if not epoch_s >= 0:
            raise ValueError(f"TlogWriter: epoch_s must be >= 0, got {epoch_s!r}")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._f: BinaryIO | None = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise file_error(self.path, exc) from None
        self.epoch_s = float(epoch_s)
        self._epoch_us = int(round(self.epoch_s * 1e6))
        self.packets = 0
        self.bytes = 0
        self._last_us = 0
        self._flushed_us = 0

    def write(self, t_s: float, packet: bytes) -> None:
        """Write one packet stamped with sim time ``t_s`` (stamps never go backwards)."""
        if self._f is None:
            raise ValueError(f"TlogWriter: {self.path} is closed")
        # the epoch in whole microseconds plus sim time rounded alone: stamps of equal runs
        # differ by a constant, and differences of stamps are those of sim time
        us = max(self._last_us, self._epoch_us + int(round(t_s * 1e6)))
        self._last_us = us
        try:
            self._f.write(_STAMP.pack(us) + bytes(packet))
            if us - self._flushed_us >= FLUSH_EVERY_US:
                self._flushed_us = us
                self._f.flush()
        except OSError as exc:  # a full disk: the error names this file
            raise file_error(self.path, exc) from None
        self.packets += 1
        self.bytes += len(packet) + _STAMP.size

    def flush(self) -> None:
        if self._f is not None:
            try:
                self._f.flush()
            except OSError as exc:
                raise file_error(self.path, exc) from None

    def close(self) -> None:
        """Close the file (idempotent); a last write that fails names the file."""
        f, self._f = self._f, None
        if f is not None:
            try:
                f.close()
            except OSError as exc:
                raise file_error(self.path, exc) from None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
