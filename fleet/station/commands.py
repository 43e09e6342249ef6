"""The station's commands: sent once, resent after a timeout, given up after their tries."""

from __future__ import annotations

from typing import Any

from fleet.station.base import StationBase
from fleet.station.track import EventKind, Pending, Phase, RobotTrack


class CommandsMixin(StationBase):
    """Commands waiting for their answer (``_pending``) and their retries, for
    :class:`fleet.station.Station`."""

    def _command(self, track: RobotTrack, key: tuple, msg: Any) -> None:
        if any(p.sysid == track.sysid and p.key[0] == key[0] and (key[0] == "target" or p.key == key)
               for p in self._pending):
            return
        self._pending.append(Pending(track.sysid, key, msg, self._t_s))
        self._counts["commands_sent"] += 1
        self._send(msg)

    def _resolve(self, sysid: int, key_kind: str, match: Any) -> Pending | None:
        for p in self._pending:
            if p.sysid == sysid and p.key[0] == key_kind and match(p):
                self._pending.remove(p)
                return p
        return None

    def _retry(self) -> None:
        cfg = self.config
        for p in list(self._pending):
            if self._t_s - p.last_sent_s < cfg.command_timeout_s - 1e-9:
                continue
            track = self.robots.get(p.sysid)
            if p.tries >= cfg.command_tries:
                self._pending.remove(p)
                self._counts["command_failures"] += 1
                self._event(EventKind.COMMAND_FAILED, track.robot if track else None,
                            f"{p.msg.get_type()} {p.key} unanswered after {p.tries} tries", level="WARN")
                if track is not None and p.key[0] == "target" and track.phase == Phase.MOVING:
                    if track.pose is not None and not self._at_rest(track.pose):
                        # No echo, but the robot is on its way (an autopilot that does not
                        # echo targets, or echoes lost): follow it by telemetry.
                        track.target_accepted = True
                        track.moved_s = track.pose.t_s
                    else:
                        track.target_sent = False
                        self._abandon_move(track, "target never acknowledged")
                continue
            p.tries += 1
            p.last_sent_s = self._t_s
            if p.msg.get_type() == "COMMAND_LONG":
                p.msg.confirmation = min(p.tries - 1, 255)  # as the command protocol asks
            self._counts["command_retries"] += 1
            self._event(EventKind.COMMAND_RETRY, track.robot if track else None,
                        f"{p.msg.get_type()} {p.key} try {p.tries}")
            self._send(p.msg)
