"""Optional MAVLink 2 message signing with a shared 32-byte secret key.

A key file holds the 32 raw key bytes (or, equivalently, 64 hexadecimal characters on
one line). :func:`load_key` refuses a file that its group or others may read or write
(``mode & 0o077``), like ``ssh`` does with private keys.

Signing timestamps count 10 microsecond units since 2015-01-01 00:00 UTC (MAVLink 2
signing spec). Here they are taken from *sim time*: ``(base_s + t_s) * 1e5``, where
``base_s`` is :attr:`SigningConfig.timestamp_base_s` (0 in simulation, so two runs with the
same seed are bit-identical; a real link can pass seconds since 2015 from a real clock).

:class:`SignatureCheck` verifies incoming packets itself rather than through pymavlink's
``check_signature`` so that it can tell *why* a packet is refused:

=================  =========================================================
``unsigned``       no signature block (incompat flag 0x01 clear)
``bad_signature``  the 48-bit SHA-256 signature does not match the key
``replayed``       a correct signature whose timestamp is not newer than the
                   last one accepted on its stream (link id, system, component),
                   or more than a minute older than our clock for a new stream
=================  =========================================================

The signature is checked before the timestamp, so a forged packet never advances a
stream's timestamp.
"""

from __future__ import annotations

import hashlib
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from fleet.mavlink_profile import mavlink

KEY_BYTES = 32
SIGNATURE_BLOCK = 13
"""Bytes appended to a signed packet: link id (1), timestamp (6), signature (6)."""
TICKS_PER_S = 100_000
NEW_STREAM_WINDOW_TICKS = 60 * TICKS_PER_S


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
    timestamp_base_s : float
        Seconds since 2015-01-01 UTC that sim time 0 stands for (see module docstring).
    """

    key: bytes
    link_id: int = 0
    timestamp_base_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.key, (bytes, bytearray)) or len(self.key) != KEY_BYTES:
            raise ValueError(f"SigningConfig.key must be {KEY_BYTES} bytes")
        if not 0 <= self.link_id <= 255:
            raise ValueError(f"SigningConfig.link_id must be in 0..255, got {self.link_id}")
        if not self.timestamp_base_s >= 0:
            raise ValueError(f"SigningConfig.timestamp_base_s must be >= 0, got {self.timestamp_base_s}")

    @classmethod
    def from_file(cls, path: str | os.PathLike, **kwargs: object) -> SigningConfig:
        return cls(load_key(path), **kwargs)  # type: ignore[arg-type]

    def ticks(self, t_s: float) -> int:
        """The signing timestamp for sim time ``t_s`` (10 us units since 2015)."""
        return int((self.timestamp_base_s + max(t_s, 0.0)) * TICKS_PER_S)


def enable_outgoing(mav: mavlink.MAVLink, config: SigningConfig) -> None:
    """Make ``mav`` sign every packet it packs (its parser must be a separate object)."""
    mav.signing.secret_key = bytes(config.key)
    mav.signing.link_id = config.link_id
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = config.ticks(0.0)


def advance_clock(mav: mavlink.MAVLink, config: SigningConfig, t_s: float) -> None:
    """Move the outgoing signing timestamp up to sim time (it only ever increases)."""
    mav.signing.timestamp = max(mav.signing.timestamp, config.ticks(t_s))


@dataclass
class SignatureCheck:
    """Verifies incoming signed packets and counts what it refuses (see module docstring)."""

    config: SigningConfig
    accepted: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    replayed: int = 0
    _streams: dict[tuple[int, int, int], int] = field(default_factory=dict, repr=False)

    def verify(self, packet: bytes, sysid: int, compid: int, now_s: float) -> str | None:
        """Return ``None`` to accept ``packet`` (one whole MAVLink 2 frame), else the reason.

        ``now_s`` is our sim time, used to bound how old a new stream may start.
        """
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
        if last is None and stamp + NEW_STREAM_WINDOW_TICKS < self.config.ticks(now_s):
            self.replayed += 1
            return "replayed"
        self._streams[key] = stamp
        self.accepted += 1
        return None

    def counts(self) -> dict[str, int]:
        return {
            "accepted": self.accepted,
            "unsigned": self.unsigned,
            "bad_signature": self.bad_signature,
            "replayed": self.replayed,
        }
