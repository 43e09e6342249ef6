"""Byte links between the station and its vehicles.

A link end is anything with ``send(data: bytes) -> None`` and ``recv() -> bytes``
(:class:`Link`): MAVLink frames go in one end and come out of the other. The vehicle and
the station never know which link they run on, so the simulated link can be swapped for
a real telemetry link without changing either.

- :class:`SimLink` (:mod:`fleet.link.sim`): in-process, real MAVLink bytes, seeded faults
  driven by sim time. ``link = SimLink(LinkConfig.symmetric(latency_s=0.05), rng)``;
  ``link.vehicle_end(sysid)`` / ``link.station_end()``; ``link.advance(t_s)`` each tick.
- :class:`UrlLink` (:mod:`fleet.link.real`): a pymavlink connection string
  (``udpin:0.0.0.0:14550``, ``udpout:host:port``, ``tcp:host:port``, ``tcpin:0.0.0.0:5760``,
  ``/dev/ttyUSB0`` with ``baud``) used as a plain byte pipe.
- :class:`MavEndpoint` (:mod:`fleet.link.endpoint`): MAVLink messages over any link end,
  with signing and tlog; what the vehicle and the station talk through.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from fleet.link.endpoint import MavEndpoint
from fleet.link.real import UrlLink, open_link
from fleet.link.sim import ChannelConfig, ChannelStats, LinkConfig, SimLink, SimLinkEnd


@runtime_checkable
class Link(Protocol):
    """One end of a byte link.

    ``send`` hands one datagram (normally one MAVLink frame) to the link; ``recv`` returns
    every byte that has arrived since the last call (``b""`` if none) and never blocks. A
    link that keeps datagrams apart (UDP, :class:`SimLink`) also has ``datagrams = True``
    and ``recv_datagrams() -> list[bytes]``, which :class:`MavEndpoint` then reads, so that
    each datagram is cut into frames on its own.
    """

    def send(self, data: bytes) -> None: ...

    def recv(self) -> bytes: ...


__all__ = [
    "ChannelConfig",
    "ChannelStats",
    "Link",
    "LinkConfig",
    "MavEndpoint",
    "SimLink",
    "SimLinkEnd",
    "UrlLink",
    "open_link",
]
