"""Real links: a pymavlink connection string used as a non-blocking byte pipe.

``UrlLink("udpin:0.0.0.0:14550")`` listens and answers whoever last wrote to it;
``udpout:host:port`` sends to a fixed address; ``tcp:host:port`` connects;
``tcpin:0.0.0.0:5760`` accepts one client; a device path (``/dev/ttyUSB0``) opens a
serial port at ``baud``. pymavlink's own parser is not used: bytes are handed to the
vehicle or station, which parse (and verify signatures) themselves. UDP links keep their
datagrams apart (:attr:`UrlLink.datagrams`, :meth:`UrlLink.recv_datagrams`), so that each
is cut into frames on its own.
"""

from __future__ import annotations

import logging

from fleet.mavlink_profile import mavutil

log = logging.getLogger(__name__)

_MAX_READS = 256
"""Upper bound of socket reads in one :meth:`UrlLink.recv` call (keeps it bounded)."""


class UrlLink:
    """A link end over a pymavlink connection string.

    Parameters
    ----------
    url : str
        pymavlink connection string (see module docstring).
    baud : int
        Serial baud rate (ignored by network links).
    source_system : int
        System id pymavlink is told we are (only used by pymavlink's own bookkeeping).
    """

    def __init__(self, url: str, *, baud: int = 57600, source_system: int = 255) -> None:
        if not isinstance(url, str) or not url:
            raise ValueError(f"UrlLink: a connection string is required, got {url!r}")
        self.url = url
        try:
            self._conn = mavutil.mavlink_connection(url, baud=baud, source_system=source_system)
        except ImportError as exc:  # serial ports need pyserial, which pymavlink does not require
            raise ValueError(f"UrlLink: cannot open {url!r}: {exc} (serial links need pyserial)") from exc
        except OSError as exc:
            raise ValueError(f"UrlLink: cannot open {url!r}: {exc}") from exc
        self.datagrams = isinstance(self._conn, mavutil.mavudp)
        self.bytes_sent = 0
        self.bytes_received = 0

    def send(self, data: bytes) -> None:
        self._conn.write(bytes(data))
        self.bytes_sent += len(data)

    def recv(self) -> bytes:
        """Every byte that has arrived (datagrams joined), without blocking."""
        return b"".join(self.recv_datagrams())

    def recv_datagrams(self) -> list[bytes]:
        """What has arrived, one chunk per read: one datagram each on a UDP link."""
        chunks: list[bytes] = []
        for _ in range(_MAX_READS):
            data = self._conn.recv(65535)
            if not data:
                break
            chunks.append(data.encode("latin-1") if isinstance(data, str) else bytes(data))
        self.bytes_received += sum(map(len, chunks))
        return chunks

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> UrlLink:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_link(url: str, **kwargs: object) -> UrlLink:
    """Open a real link from a pymavlink connection string (see :class:`UrlLink`)."""
    return UrlLink(url, **kwargs)  # type: ignore[arg-type]
