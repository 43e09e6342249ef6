"""The simulated link: real MAVLink bytes through seeded faults, driven by sim time.

Topology
--------
Each vehicle has its own pair of channels, like one telemetry radio pair per robot:
*uplink* (station -> vehicle) and *downlink* (vehicle -> station). What the station sends
is heard by every vehicle (a radio broadcasts): each datagram is offered to every
vehicle's uplink, which applies its own faults independently.

One datagram per ``send`` call
------------------------------
Vehicles and the station send one MAVLink frame per ``send``; faults apply per datagram.
In order, a datagram offered at sim time ``t`` (the time of the last :meth:`SimLink.advance`)

1. waits for the radio: with ``baud`` set, a byte takes 10 bit times (8N1 framing, so
   57600 baud carries 5760 bytes/s); if the bytes already waiting plus this datagram exceed
   ``queue_bytes`` the datagram is **dropped** (counted as ``dropped``), otherwise it is
   queued and sent when the radio is free;
2. is **lost** with probability ``loss``, or, in the bad state of a two-state
   Gilbert-Elliott chain (good -> bad with ``burst_enter``, bad -> good with ``burst_exit``,
   stepped once per datagram), with probability ``burst_loss``; lost datagrams used their
   air time;
3. is **corrupted** with probability ``corrupt``: 1..``corrupt_bits`` distinct random bits
   are flipped (CRC-16/X.25 of MAVLink has Hamming distance 4, so up to 3 flipped bits in
   a frame are always detected);
4. arrives ``latency_s`` plus a uniform ``[0, jitter_s]`` delay after its last byte was
   sent. Arrivals stay in send order (a serial radio is FIFO) except that with probability
   ``reorder`` a datagram is held back ``reorder_delay_s`` longer and may be overtaken;
5. is **duplicated** with probability ``duplicate`` (the copy arrives right after it).

All randomness comes from the ``rng`` passed to :class:`SimLink`: one child generator per
(vehicle, direction), derived from a number drawn once from ``rng`` and the system id, so
the faults a vehicle sees do not depend on the order vehicles were added in.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np

BITS_PER_BYTE = 10
"""Bits on the wire per byte for a UART radio (start + 8 data + stop)."""


def _check_probability(owner: str, name: str, value: float) -> None:
    if not (0.0 <= value <= 1.0):
        raise ValueError(f"{owner}.{name} must be a probability in [0, 1], got {value!r}")


@dataclass(frozen=True)
class ChannelConfig:
    """Faults of one direction of a link (see the module docstring for the model).

    Attributes
    ----------
    latency_s, jitter_s : float
        Fixed delay and the width of the uniform extra delay, seconds.
    loss : float
        Independent loss probability per datagram.
    burst_enter, burst_exit, burst_loss : float
        Gilbert-Elliott chain: P(good -> bad), P(bad -> good) per datagram, and the loss
        probability in the bad state.
    duplicate, reorder, corrupt : float
        Per-datagram probabilities.
    reorder_delay_s : float
        Extra delay of a reordered datagram, seconds.
    corrupt_bits : int
        Largest number of bits flipped in a corrupted datagram (>= 1).
    baud : float or None
        Radio rate in baud (``None``: no bandwidth cap).
    queue_bytes : int
        Bytes the radio buffers before new datagrams are dropped.
    """

    latency_s: float = 0.0
    jitter_s: float = 0.0
    loss: float = 0.0
    burst_enter: float = 0.0
    burst_exit: float = 1.0
    burst_loss: float = 1.0
    duplicate: float = 0.0
    reorder: float = 0.0
    reorder_delay_s: float = 0.05
    corrupt: float = 0.0
    corrupt_bits: int = 3
    baud: float | None = None
    queue_bytes: int = 4096

    def __post_init__(self) -> None:
        for name in ("latency_s", "jitter_s", "reorder_delay_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"ChannelConfig.{name} must be finite and >= 0, got {value!r}")
        for name in ("loss", "burst_enter", "burst_exit", "burst_loss", "duplicate", "reorder", "corrupt"):
            _check_probability("ChannelConfig", name, getattr(self, name))
        if self.corrupt_bits < 1:
            raise ValueError(f"ChannelConfig.corrupt_bits must be >= 1, got {self.corrupt_bits}")
        if self.baud is not None and not (math.isfinite(self.baud) and self.baud > 0):
            raise ValueError(f"ChannelConfig.baud must be > 0 or None, got {self.baud!r}")
        if self.queue_bytes < 0:
            raise ValueError(f"ChannelConfig.queue_bytes must be >= 0, got {self.queue_bytes}")

    @property
    def bytes_per_s(self) -> float:
        """Radio throughput in bytes per second (``inf`` without a cap)."""
        return math.inf if self.baud is None else self.baud / BITS_PER_BYTE

    @property
    def mean_loss(self) -> float:
        """Long-run fraction of datagrams lost (independent and burst loss combined)."""
        p_bad = 0.0
        if self.burst_enter > 0:
            p_bad = self.burst_enter / (self.burst_enter + self.burst_exit)
        return 1.0 - (1.0 - self.loss) * (1.0 - p_bad * self.burst_loss)


@dataclass(frozen=True)
class LinkConfig:
    """Both directions of a simulated link: ``uplink`` (station -> vehicle), ``downlink``."""

    uplink: ChannelConfig = field(default_factory=ChannelConfig)
    downlink: ChannelConfig = field(default_factory=ChannelConfig)

    def __post_init__(self) -> None:
        for name in ("uplink", "downlink"):
            if not isinstance(getattr(self, name), ChannelConfig):
                raise ValueError(f"LinkConfig.{name} must be a ChannelConfig")

    @classmethod
    def symmetric(cls, **channel: object) -> LinkConfig:
        """The same :class:`ChannelConfig` (from keyword arguments) in both directions."""
        c = ChannelConfig(**channel)  # type: ignore[arg-type]
        return cls(uplink=c, downlink=c)

    @classmethod
    def ideal(cls) -> LinkConfig:
        """No delay, no faults, no bandwidth cap."""
        return cls()

    @classmethod
    def radio_57600(cls) -> LinkConfig:
        """A SiK-style 57600-baud telemetry radio: 20 ms latency, 10 ms jitter, 1% loss."""
        return cls.symmetric(latency_s=0.02, jitter_s=0.01, loss=0.01, baud=57600.0)


@dataclass(frozen=True)
class ChannelStats:
    """Counters of one channel; datagrams unless named ``bytes_``.

    ``delivered`` counts every copy handed to the receiver (duplicates included);
    ``sent = delivered - duplicated + lost + dropped + in_flight`` (in flight counting
    duplicate copies too).
    """

    sent: int = 0
    delivered: int = 0
    lost: int = 0
    dropped: int = 0
    corrupted: int = 0
    duplicated: int = 0
    reordered: int = 0
    bytes_sent: int = 0
    bytes_delivered: int = 0
    mean_latency_s: float = 0.0
    in_flight: int = 0

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


class _Channel:
    """One direction of one vehicle's link."""

    def __init__(self, config: ChannelConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self._heap: list[tuple[float, int, bytes, float]] = []
        self._seq = 0
        self._radio_free_s = 0.0
        self._last_fifo_arrival_s = -math.inf
        self._bad = False
        self._counts = dict.fromkeys(
            ("sent", "delivered", "lost", "dropped", "corrupted", "duplicated", "reordered",
             "bytes_sent", "bytes_delivered"), 0)
        self._latency_sum = 0.0

    def _push(self, arrival_s: float, data: bytes, sent_s: float) -> None:
        heapq.heappush(self._heap, (arrival_s, self._seq, data, sent_s))
        self._seq += 1

    def send(self, now_s: float, data: bytes) -> None:
        c = self.config
        n = len(data)
        self._counts["sent"] += 1
        self._counts["bytes_sent"] += n
        rng = self.rng
        # 1. the radio's queue and air time
        if c.baud is not None:
            waiting_bytes = max(0.0, self._radio_free_s - now_s) * c.bytes_per_s
            if waiting_bytes + n > c.queue_bytes:
                self._counts["dropped"] += 1
                return
            start_s = max(now_s, self._radio_free_s)
            self._radio_free_s = start_s + n / c.bytes_per_s
            done_s = self._radio_free_s
        else:
            done_s = now_s
        # One draw of each kind per datagram, always in the same order, so that changing
        # one probability does not reshuffle the others' streams.
        u = rng.random(7)
        # 2. loss: Gilbert-Elliott state steps once per datagram
        if self._bad:
            if u[0] < c.burst_exit:
                self._bad = False
        elif u[0] < c.burst_enter:
            self._bad = True
        lost = u[1] < c.loss or (self._bad and u[2] < c.burst_loss)
        if lost:
            self._counts["lost"] += 1
            return
        # 3. corruption
        if u[3] < c.corrupt and n > 0:
            k = min(int(rng.integers(1, c.corrupt_bits + 1)), 8 * n)
            bits = rng.choice(8 * n, size=k, replace=False)
            buf = bytearray(data)
            for b in bits:
                buf[b // 8] ^= 1 << (b % 8)
            data = bytes(buf)
            self._counts["corrupted"] += 1
        # 4. delay and order
        arrival_s = done_s + c.latency_s + c.jitter_s * u[4]
        if u[5] < c.reorder:
            arrival_s += c.reorder_delay_s
            self._counts["reordered"] += 1
        else:
            arrival_s = max(arrival_s, self._last_fifo_arrival_s)
            self._last_fifo_arrival_s = arrival_s
        self._push(arrival_s, data, now_s)
        # 5. duplication
        if u[6] < c.duplicate:
            self._counts["duplicated"] += 1
            self._push(arrival_s, data, now_s)

    def deliver(self, now_s: float) -> list[tuple[float, int, bytes]]:
        out = []
        while self._heap and self._heap[0][0] <= now_s:
            arrival_s, seq, data, sent_s = heapq.heappop(self._heap)
            self._counts["delivered"] += 1
            self._counts["bytes_delivered"] += len(data)
            self._latency_sum += arrival_s - sent_s
            out.append((arrival_s, seq, data))
        return out

    def stats(self) -> ChannelStats:
        d = self._counts
        delivered = d["delivered"]
        return ChannelStats(
            **d,
            mean_latency_s=float(self._latency_sum / delivered) if delivered else 0.0,
            in_flight=len(self._heap),
        )


class SimLinkEnd:
    """One end of a :class:`SimLink` (``send`` / ``recv``), made by the link.

    The link carries datagrams (:attr:`datagrams`): :meth:`recv_datagrams` hands them over
    one by one, as a UDP socket does, so that a datagram corrupted on the way is never
    read as the start of the next.
    """

    datagrams = True

    def __init__(self, link: SimLink, sysid: int | None) -> None:
        self._link = link
        self.sysid = sysid

    def send(self, data: bytes) -> None:
        self._link._send(self.sysid, bytes(data))

    def recv(self) -> bytes:
        return b"".join(self.recv_datagrams())

    def recv_datagrams(self) -> list[bytes]:
        """Every datagram that has arrived since the last call, in arrival order."""
        return self._link._recv(self.sysid)


class SimLink:
    """An in-process link between one station and any number of vehicles.

    Parameters
    ----------
    config : LinkConfig
        Faults per direction; every vehicle gets channels with this configuration.
    rng : numpy.random.Generator
        Source of every fault (see module docstring).

    Examples
    --------
    >>> link = SimLink(LinkConfig.symmetric(latency_s=0.1), np.random.default_rng(0))
    >>> v, s = link.vehicle_end(1), link.station_end()
    >>> v.send(b"abc"); link.advance(0.1); s.recv()
    b'abc'
    """

    def __init__(self, config: LinkConfig, rng: np.random.Generator) -> None:
        if not isinstance(config, LinkConfig):
            raise ValueError(f"SimLink: config must be a LinkConfig, got {type(config).__name__}")
        self.config = config
        self._entropy = int(rng.integers(0, 2**63 - 1))
        self.now_s = 0.0
        self._up: dict[int, _Channel] = {}
        self._down: dict[int, _Channel] = {}
        self._station = SimLinkEnd(self, None)
        self._vehicle_ends: dict[int, SimLinkEnd] = {}
        self._pending_station: list[tuple[float, int, int, bytes]] = []
        self._pending_vehicle: dict[int, list[bytes]] = {}

    def vehicle_end(self, sysid: int) -> SimLinkEnd:
        """The end for vehicle ``sysid`` (created with its two channels on first call)."""
        if not 1 <= sysid <= 254:
            raise ValueError(f"SimLink.vehicle_end: sysid must be in 1..254, got {sysid}")
        if sysid not in self._vehicle_ends:
            self._up[sysid] = _Channel(self.config.uplink, np.random.default_rng([self._entropy, sysid, 0]))
            self._down[sysid] = _Channel(self.config.downlink, np.random.default_rng([self._entropy, sysid, 1]))
            self._vehicle_ends[sysid] = SimLinkEnd(self, sysid)
            self._pending_vehicle[sysid] = []
        return self._vehicle_ends[sysid]

    def station_end(self) -> SimLinkEnd:
        return self._station

    def advance(self, t_s: float) -> None:
        """Move the link's clock to sim time ``t_s`` and deliver what has arrived by then."""
        if t_s < self.now_s:
            raise ValueError(f"SimLink.advance: time went backwards ({t_s} < {self.now_s})")
        self.now_s = float(t_s)
        arrived: list[tuple[float, int, int, bytes]] = []
        for sysid, ch in self._down.items():
            arrived.extend((a, sysid, seq, d) for a, seq, d in ch.deliver(self.now_s))
        arrived.sort(key=lambda item: (item[0], item[1], item[2]))
        self._pending_station.extend(arrived)
        for sysid, ch in self._up.items():
            self._pending_vehicle[sysid].extend(d for _, _, d in ch.deliver(self.now_s))

    def _send(self, sysid: int | None, data: bytes) -> None:
        if sysid is None:
            for ch in self._up.values():
                ch.send(self.now_s, data)
        else:
            self._down[sysid].send(self.now_s, data)

    def _recv(self, sysid: int | None) -> list[bytes]:
        if sysid is None:
            out = [d for *_, d in self._pending_station]
            self._pending_station.clear()
            return out
        pending = self._pending_vehicle[sysid]
        out = list(pending)
        pending.clear()
        return out

    def stats(self) -> dict[int, dict[str, ChannelStats]]:
        """``{sysid: {"uplink": ChannelStats, "downlink": ChannelStats}}``."""
        return {s: {"uplink": self._up[s].stats(), "downlink": self._down[s].stats()} for s in self._up}

    def stats_dict(self) -> dict[str, dict[str, dict[str, float]]]:
        """:meth:`stats` as plain nested dicts (JSON-ready, keys are strings)."""
        return {str(s): {k: v.as_dict() for k, v in d.items()} for s, d in self.stats().items()}
