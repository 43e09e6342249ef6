"""How a vehicle takes, refuses or ignores a position target."""

from __future__ import annotations

import logging
import math

import numpy as np

from fleet.frames import enu_to_ned, frd_offset_to_ned, ned_to_enu, yaw_enu_to_ned
from fleet.mavlink_profile import (
    ACC_IGNORE,
    POS_IGNORE,
    VEL_IGNORE,
    YAW_IGNORE,
    YAW_RATE_IGNORE,
    RoverMode,
    mavlink,
    time_boot_ms,
)
from fleet.vehicle.state import VehicleBase

log = logging.getLogger(__name__)

BODY_FRAMES = (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED)
TARGET_FRAMES = (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_OFFSET_NED, *BODY_FRAMES)
#: A target stamped (``time_boot_ms``) earlier than the last one taken from the same station,
#: by less than this, is a late packet and is ignored; a larger step back is a restarted
#: station, whose clock began again.
STALE_TARGET_WINDOW_MS = 10_000


class TargetsMixin(VehicleBase):
    """``SET_POSITION_TARGET_LOCAL_NED`` and its echo, for :class:`fleet.vehicle.Vehicle`."""

    def _refuse(self, why: str) -> None:
        self.stats.targets_refused += 1
        self._say(mavlink.MAV_SEVERITY_WARNING, f"Target refused: {why}")

    def _position_target(self, msg: mavlink.MAVLink_message) -> None:
        mask = int(msg.type_mask)
        frame = int(msg.coordinate_frame)
        if not self.armed:
            return self._refuse("disarmed")
        if self.mode != RoverMode.GUIDED:
            return self._refuse(f"mode {self.mode.name}, not GUIDED")
        if frame not in TARGET_FRAMES:
            return self._refuse(f"frame {frame} unsupported")
        pos = (mask & POS_IGNORE) != POS_IGNORE
        others = ((mask & VEL_IGNORE) != VEL_IGNORE, (mask & ACC_IGNORE) != ACC_IGNORE,
                  not mask & YAW_IGNORE, not mask & YAW_RATE_IGNORE)
        if not pos:
            return self._refuse("velocity/yaw targets unsupported")
        if any(others):
            # ArduPilot Rover ignores a target that mixes position with other parts.
            self.stats.targets_ignored += 1
            self._say(mavlink.MAV_SEVERITY_NOTICE, f"Target ignored: type_mask {mask} mixes position")
            return None
        x, y = float(msg.x), float(msg.y)
        if not (math.isfinite(x) and math.isfinite(y)):
            return self._refuse("NaN or infinite position")
        s = self.body.state()
        here_ne = enu_to_ned(np.array([s.x, s.y]))
        if frame == mavlink.MAV_FRAME_LOCAL_NED:
            ne = np.array([x, y])
        elif frame == mavlink.MAV_FRAME_LOCAL_OFFSET_NED:
            ne = here_ne + (x, y)
        else:
            ne = here_ne + frd_offset_to_ned(x, y, float(yaw_enu_to_ned(s.yaw)))
        target = ned_to_enu(np.asarray(ne, dtype=float))
        xmin, ymin, xmax, ymax = self.config.arena
        if not (xmin <= target[0] <= xmax and ymin <= target[1] <= ymax):
            return self._refuse(f"({target[0]:.2f}, {target[1]:.2f}) outside arena")
        if self.target_xy is not None and float(np.hypot(*(target - self.target_xy))) < 1e-6:
            # The target being followed, again (a retry or a duplicated packet): answer it
            # without restarting the body.
            self._send_target_echo()
            return None
        stamp = int(msg.time_boot_ms)
        last = self._target_stamps.get(msg.get_srcSystem())
        if stamp and last is not None and last - STALE_TARGET_WINDOW_MS < stamp < last:
            # Sent before the target we took from the same station: a packet the link held
            # back or duplicated late. Taking it would send the robot back.
            self.stats.targets_stale += 1
            log.debug("vehicle %d: stale target (%d ms < %d ms) ignored", self.sysid, stamp, last)
            return None
        try:
            self.body.go_to(target, self.params["WP_SPEED"])
        except ValueError as exc:
            return self._refuse(str(exc))
        self.target_xy = target
        if stamp:
            self._target_stamps[msg.get_srcSystem()] = stamp
        self.stats.targets_accepted += 1
        self._send_target_echo()
        self._report_arrival_after = self._t_s
        return None

    def _send_target_echo(self) -> None:
        assert self.target_xy is not None
        tn, te = (float(v) for v in enu_to_ned(self.target_xy))
        self._send(mavlink.MAVLink_position_target_local_ned_message(
            time_boot_ms(self._t_s), mavlink.MAV_FRAME_LOCAL_NED, 3580, tn, te, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
