"""A MAVLink endpoint on top of a byte link: pack and send messages, parse and vet what arrives.

Both the vehicle and the station talk through one :class:`MavEndpoint`. It keeps the
encoder and the parser apart (two pymavlink ``MAVLink`` objects) so that outgoing signing
never makes pymavlink check incoming signatures on its own; incoming signatures are
checked by :class:`fleet.signing.SignatureCheck`, which counts why it refuses a packet.

Frames are cut by :class:`fleet.link.framing.FrameCutter`: per datagram when the link
delivers datagrams (``link.datagrams`` true, read with ``link.recv_datagrams()``: UDP and
the simulated link), else as a byte stream that resynchronises on the next start byte
after a bad frame (serial, TCP).

What :meth:`MavEndpoint.poll` never returns: frames that failed their CRC or framing
(counted in ``bad_frames``), messages of unknown id (``unknown``), and, with signing on,
unsigned, wrongly signed or replayed packets.
"""

from __future__ import annotations

import logging
import threading

from fleet.link.framing import FrameCutter
from fleet.mavlink_profile import mavlink, new_mav
from fleet.signing import SignatureCheck, SigningConfig, advance_clock, enable_outgoing
from fleet.tlog import TlogWriter

log = logging.getLogger(__name__)


class MavEndpoint:
    """Send and receive MAVLink messages over a link end.

    Parameters
    ----------
    link : Link
        Byte link end (``send(bytes)``, ``recv() -> bytes``).
    sysid, compid : int
        Our MAVLink ids.
    signing : SigningConfig or None
        If given, every outgoing packet is signed and incoming packets must be signed with
        the same key, in timestamp order.
    tlog : TlogWriter or None
        If given, every packet sent and every well-formed packet received is logged.
    """

    def __init__(
        self,
        link: object,
        sysid: int,
        compid: int,
        *,
        signing: SigningConfig | None = None,
        tlog: TlogWriter | None = None,
    ) -> None:
        self.link = link
        self.sysid = sysid
        self.compid = compid
        self.signing = signing
        self.tlog = tlog
        self._enc = new_mav(sysid, compid)
        self._cutter = FrameCutter(sysid, compid)
        self.check = SignatureCheck(signing) if signing is not None else None
        if signing is not None:
            enable_outgoing(self._enc, signing)
        self.packets_sent = 0
        self.bytes_sent = 0
        self.packets_received = 0
        # Sending and logging may come from a second thread (fleet.run.shared_link's
        # HeartbeatKeeper): packing (sequence, signing timestamps), the link and the tlog
        # are taken one thread at a time.
        self._lock = threading.RLock()

    def pack(self, msg: mavlink.MAVLink_message, t_s: float) -> bytes:
        """Encode ``msg`` as one frame from us (signed if signing is on)."""
        with self._lock:
            if self.signing is not None:
                advance_clock(self._enc, self.signing, self.check.newest if self.check else 0)
            buf = msg.pack(self._enc)
            self._enc.seq = (self._enc.seq + 1) % 256
            return bytes(buf)

    def send(self, msg: mavlink.MAVLink_message, t_s: float) -> bytes:
        """Pack ``msg`` and send it as one datagram; returns the frame."""
        with self._lock:
            frame = self.pack(msg, t_s)
            self.send_raw(frame, t_s)
            return frame

    def send_raw(self, frame: bytes, t_s: float) -> None:
        """Send ready-made bytes (logged to the tlog as one packet)."""
        with self._lock:
            self.link.send(frame)  # type: ignore[attr-defined]
            self.packets_sent += 1
            self.bytes_sent += len(frame)
            if self.tlog is not None:
                self.tlog.write(t_s, frame)

    def poll(self, t_s: float) -> list[mavlink.MAVLink_message]:
        """Every valid, accepted message that has arrived since the last call."""
        if getattr(self.link, "datagrams", False):
            msgs = [m for d in self.link.recv_datagrams() for m in self._cutter.datagram(d)]  # type: ignore[attr-defined]
        else:
            data = self.link.recv()  # type: ignore[attr-defined]
            msgs = self._cutter.stream(data) if data else []
        out = []
        for m in msgs:
            frame = bytes(m.get_msgbuf())
            if self.tlog is not None:
                with self._lock:
                    self.tlog.write(t_s, frame)
            if self.check is not None:
                reason = self.check.verify(frame, m.get_srcSystem(), m.get_srcComponent())
                if reason is not None:
                    log.debug("sysid %d: dropped %s from %d: %s", self.sysid, m.get_type(),
                              m.get_srcSystem(), reason)
                    continue
            self.packets_received += 1
            out.append(m)
        return out

    @property
    def bad_frames(self) -> int:
        """Candidate frames refused (bad start, length or CRC) and runs of garbage bytes."""
        return self._cutter.bad_frames

    @property
    def unknown(self) -> int:
        """Frames of a message id the dialect does not know."""
        return self._cutter.unknown

    @property
    def parser_errors(self) -> int:
        return self._cutter.parser_errors

    def counts(self) -> dict[str, int]:
        """Counters of this endpoint (signing refusals included when signing is on)."""
        d = {
            "packets_sent": self.packets_sent,
            "bytes_sent": self.bytes_sent,
            "packets_received": self.packets_received,
            "bad_frames": self.bad_frames,
            "unknown": self.unknown,
            "parser_errors": self.parser_errors,
        }
        if self.check is not None:
            d.update({f"signing_{k}": v for k, v in self.check.counts().items()})
        return d
