"""Optional MAVLink 2 message signing with a shared 32-byte secret key.

A key file holds the 32 raw key bytes (or, equivalently, 64 hexadecimal characters on
one line). :func:`load_key` refuses a file that its group or others may read or write
(``mode & 0o077``), like ``ssh`` does with private keys.

Timestamps follow the MAVLink 2 signing specification: 10 microsecond units since
2015-01-01 00:00 UTC, read from the clock (:attr:`SigningConfig.clock`, the system clock by
default), strictly increasing on each link (one more than the last whenever packets come
faster than the clock ticks) and never below the newest timestamp accepted from the other
side. So a process that restarts goes on from the clock, above every timestamp it sent
before: a packet recorded in an earlier session can never pass for a new one. (They were
taken from sim time, and began at 0 in every process: packets captured in one session
armed a robot when replayed after its restart.) The timestamps are the only wall-clock
input of a signed run; they decide nothing but which packets are accepted.

A receiver keeps the newest timestamp accepted on each stream (link id, system,
component) and refuses a packet whose timestamp is not newer. A stream it has not heard
yet is where a replay could slip in: the specification accepts a new stream's first packet
if its timestamp is at most a minute behind the receiver's own. Here a new stream's packet
must also be no older than the receiver's own start (:attr:`SignatureCheck.start_ticks`):
anything signed before this process started was signed for an earlier session, so it
cannot be a packet meant for this one. The cost is that a sender whose clock runs behind
the receiver's by ``d`` seconds is heard only ``d`` seconds after the receiver starts
(NTP keeps ``d`` to milliseconds).

:class:`SignatureCheck` verifies incoming packets itself rather than through pymavlink's
``check_signature`` so that it can tell *why* a packet is refused:

=================  =========================================================
``unsigned``       no signature block (incompat flag 0x01 clear)
``bad_signature``  the 48-bit SHA-256 signature does not match the key
``replayed``       a correct signature whose timestamp is not newer than the
                   last one accepted on its stream (link id, system, component);
                   for a new stream, older than our start or more than a minute
                   behind our clock
=================  =========================================================

The signature is checked before the timestamp, so a forged packet never advances a
stream's timestamp.
"""

from __future__ import annotations

import hashlib
import os
import stat
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from fleet.mavlink_profile import mavlink

KEY_BYTES = 32
SIGNATURE_BLOCK = 13
"""Bytes appended to a signed packet: link id (1), timestamp (6), signature (6)."""
TICKS_PER_S = 100_000
"""Signing timestamp units per second (10 us each)."""
EPOCH_2015_UNIX_S = 1_420_070_400
"""2015-01-01 00:00 UTC in seconds since 1970-01-01 UTC: where signing timestamps start."""
NEW_STREAM_WINDOW_TICKS = 60 * TICKS_PER_S
"""How far behind our clock a new stream's first timestamp may be (the spec's minute)."""


def load_key(path: str | os.PathLike) -> bytes:
    """Read a 32-byte signing key from ``path``.

    Raises
    ------
    ValueError
        If the file is readable or writable by group or others, or does not hold exactly
        32 bytes (raw) or 64 hex characters.
    FileNotFoundError
        If the file does not exist.
    """
    p = Path(path)
    mode = p.stat().st_mode
    if mode & 0o077:
        raise ValueError(
            f"{p}: signing key file has mode {stat.filemode(mode)} ({mode & 0o777:o}); "
            "it must not be accessible by group or others (chmod 600)"
        )
    data = p.read_bytes()
    if len(data) == KEY_BYTES:
        return data
    text = data.strip()
    if len(text) == 2 * KEY_BYTES:
        try:
            return bytes.fromhex(text.decode("ascii"))
        except (UnicodeDecodeError, ValueError):
            pass
    raise ValueError(
        f"{p}: a signing key file must hold {KEY_BYTES} raw bytes or {2 * KEY_BYTES} hex "
        f"characters, got {len(data)} bytes"
    )


def write_key(path: str | os.PathLike, key: bytes) -> Path:
    """Write ``key`` (32 bytes) to ``path`` with mode 0600; returns the path."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"a signing key must be {KEY_BYTES} bytes, got {len(key)}")
    p = Path(path)
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.write(fd, key)
    finally:
        os.close(fd)
    os.chmod(p, 0o600)
    return p


@dataclass(frozen=True)
class SigningConfig:
    """Signing setup of one end of a link.

    Attributes
    ----------
    key : bytes
        The 32-byte shared secret.
    link_id : int
        Link id written into outgoing signatures (0..255).
    clock : callable
        Seconds since 1970-01-01 UTC, as :func:`time.time` (the default) gives them; tests
        pass their own.
    """

    key: bytes
    link_id: int = 0
    clock: Callable[[], float] = field(default=time.time, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.key, (bytes, bytearray)) or len(self.key) != KEY_BYTES:
            raise ValueError(f"SigningConfig.key must be {KEY_BYTES} bytes")
        if not 0 <= self.link_id <= 255:
            raise ValueError(f"SigningConfig.link_id must be in 0..255, got {self.link_id}")
        if not callable(self.clock):
            raise ValueError("SigningConfig.clock must be callable (seconds since 1970 UTC)")

    @classmethod
    def from_file(cls, path: str | os.PathLike, **kwargs: object) -> SigningConfig:
        return cls(load_key(path), **kwargs)  # type: ignore[arg-type]

    def now_ticks(self) -> int:
        """The signing timestamp of this moment by :attr:`clock` (10 us units since 2015)."""
        return max(0, int((self.clock() - EPOCH_2015_UNIX_S) * TICKS_PER_S))


def enable_outgoing(mav: mavlink.MAVLink, config: SigningConfig) -> None:
    """Make ``mav`` sign every packet it packs (its parser must be a separate object)."""
    mav.signing.secret_key = bytes(config.key)
    mav.signing.link_id = config.link_id
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = config.now_ticks()


def advance_clock(mav: mavlink.MAVLink, config: SigningConfig, at_least: int = 0) -> None:
    """Move the outgoing signing timestamp up to the clock, and to ``at_least`` (the newest
    timestamp accepted from the other side); it only ever increases (pymavlink adds one
    per packet signed)."""
    mav.signing.timestamp = max(mav.signing.timestamp, config.now_ticks(), at_least)


@dataclass
class SignatureCheck:
    """Verifies incoming signed packets and counts what it refuses (see module docstring).

    :attr:`start_ticks` is the clock when the check was made (the process's start, for a
    vehicle or a station); :attr:`newest` the newest timestamp accepted on any stream.
    """

    config: SigningConfig
    accepted: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    replayed: int = 0
    start_ticks: int = -1
    newest: int = 0
    _streams: dict[tuple[int, int, int], int] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if self.start_ticks < 0:
            self.start_ticks = self.config.now_ticks()

    def verify(self, packet: bytes, sysid: int, compid: int) -> str | None:
        """Return ``None`` to accept ``packet`` (one whole MAVLink 2 frame), else the reason."""
        if len(packet) < 12 or packet[0] != mavlink.PROTOCOL_MARKER_V2 or not (packet[2] & 0x01):
            self.unsigned += 1
            return "unsigned"
        if len(packet) < 12 + SIGNATURE_BLOCK:
            self.bad_signature += 1
            return "bad_signature"
        digest = hashlib.sha256(bytes(self.config.key) + bytes(packet[:-6])).digest()[:6]
        if digest != bytes(packet[-6:]):
            self.bad_signature += 1
            return "bad_signature"
        link_id = packet[-13]
        stamp = int.from_bytes(bytes(packet[-12:-6]), "little")
        key = (link_id, sysid, compid)
        last = self._streams.get(key)
        if last is not None and stamp <= last:
            self.replayed += 1
            return "replayed"
        if last is None:
            now = max(self.config.now_ticks(), self.newest)
            if stamp < self.start_ticks or stamp + NEW_STREAM_WINDOW_TICKS < now:
                self.replayed += 1
                return "replayed"
        self._streams[key] = stamp
        self.newest = max(self.newest, stamp)
        self.accepted += 1
        return None

    def counts(self) -> dict[str, int]:
        return {
            "accepted": self.accepted,
            "unsigned": self.unsigned,
            "bad_signature": self.bad_signature,
            "replayed": self.replayed,
        }
