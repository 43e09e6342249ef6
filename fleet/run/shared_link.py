"""One real link shared by several vehicles, and pacing a loop to the wall clock.

A telemetry radio or a UDP port carries the traffic of every vehicle behind it; each
vehicle picks the messages addressed to it. :class:`SharedLink` reads the real link once
per update and hands every vehicle's end a copy of what arrived.
"""

from __future__ import annotations

import threading
import time
from typing import Any


class SharedEnd:
    """One vehicle's end of a :class:`SharedLink` (datagrams kept apart when the real link
    keeps them)."""

    def __init__(self, hub: SharedLink) -> None:
        self._hub = hub
        self._buf: list[bytes] = []
        self.datagrams = bool(getattr(hub.link, "datagrams", False))

    def send(self, data: bytes) -> None:
        self._hub.link.send(data)

    def recv(self) -> bytes:
        return b"".join(self.recv_datagrams())

    def recv_datagrams(self) -> list[bytes]:
        out, self._buf = self._buf, []
        return out


class SharedLink:
    """Fan the bytes of one link end out to many readers.

    Parameters
    ----------
    link : Link
        The real link end (``send``, ``recv``).
    """

    def __init__(self, link: Any) -> None:
        self.link = link
        self._ends: list[SharedEnd] = []

    def end(self) -> SharedEnd:
        e = SharedEnd(self)
        self._ends.append(e)
        return e

    def pump(self) -> int:
        """Read what arrived on the link and queue it for every end; return its size."""
        read = getattr(self.link, "recv_datagrams", None)
        chunks = read() if read is not None else [self.link.recv()]
        chunks = [c for c in chunks if c]
        for e in self._ends:
            e._buf.extend(chunks)
        return sum(map(len, chunks))


class HeartbeatKeeper:
    """Keeps a station's heartbeat at its rate of *wall* time (a background thread).

    The station sends its heartbeat once a second of its own sim time. Behind a real link
    its loop is paced to the wall clock, but on a loaded machine it cannot keep up (and
    :class:`Pacer` then drops the lag: sim time runs slower than wall time), and a long
    step holds it for seconds: its vehicles then heard a heartbeat only every few
    seconds, enough for their failsafe, or for ``fleet vehicles --linger``, although the
    station was alive. Ground stations send their heartbeat on their own clock (MAVProxy,
    QGroundControl); so does this one: whenever ``period_s`` of wall time passes without a
    heartbeat sent (``station.heartbeats_sent`` unchanged), the thread sends one
    (:meth:`fleet.station.Station.send_heartbeat`; the endpoint serialises it with the
    loop's own sending). A computation that holds the interpreter lock for longer still
    delays it. Only for stations paced to the wall clock over a real link.
    """

    def __init__(self, station: Any, period_s: float = 1.0) -> None:
        if not period_s > 0:
            raise ValueError(f"period_s must be > 0, got {period_s!r}")
        self.station = station
        self.period_s = float(period_s)
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="station-heartbeat", daemon=True)

    def _run(self) -> None:
        seen, since = self.station.heartbeats_sent, time.monotonic()
        while not self._stop.wait(self.period_s / 4):
            now = time.monotonic()
            if self.station.heartbeats_sent != seen:
                seen, since = self.station.heartbeats_sent, now
            elif now - since >= self.period_s:
                try:
                    self.station.send_heartbeat()
                except Exception:  # noqa: BLE001 - the loop reports link errors itself
                    continue
                self.sent += 1
                seen, since = self.station.heartbeats_sent, now

    def __enter__(self) -> HeartbeatKeeper:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


class Pacer:
    """Keep simulated time in step with the wall clock (times ``speed``).

    The wall clock only decides *when* a step runs, never what it computes. A loop that
    falls more than ``max_lag_s`` of wall time behind (its process stopped, or starved on a
    loaded machine) does not rush through the missed sim time: the lag is dropped, as if
    the simulated world had stood still meanwhile. Rushed, a vehicle would run seconds of
    sim time in a moment, before its station's heartbeats could arrive, and its failsafe
    and ``--linger`` would fire on time that never passed for the station (and the
    station's lost timer likewise). :attr:`lag_dropped_s` adds up what was dropped.
    """

    def __init__(self, speed: float = 1.0, *, max_lag_s: float = 0.25) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        if not max_lag_s > 0:
            raise ValueError(f"max_lag_s must be > 0, got {max_lag_s!r}")
        self.speed = float(speed)
        self.max_lag_s = float(max_lag_s)
        self.lag_dropped_s = 0.0
        self._t0 = time.monotonic()

    def wait_until(self, sim_t_s: float) -> None:
        """Sleep until the wall clock reaches ``sim_t_s`` (scaled by ``speed``)."""
        ahead = sim_t_s / self.speed - (time.monotonic() - self._t0)
        if ahead > 0:
            time.sleep(ahead)
        elif -ahead > self.max_lag_s:
            self._t0 -= ahead  # the world stood still while we could not run
            self.lag_dropped_s -= ahead
