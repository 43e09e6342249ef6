"""A vehicle's parameter protocol: ``PARAM_REQUEST_LIST``, ``PARAM_REQUEST_READ``, ``PARAM_SET``."""

from __future__ import annotations

import math

from fleet.mavlink_profile import Every, mavlink
from fleet.vehicle.config import PARAMS
from fleet.vehicle.state import VehicleBase


class ParametersMixin(VehicleBase):
    """Parameter reads and writes, for :class:`fleet.vehicle.Vehicle`."""

    def _send_param(self, index: int) -> None:
        p = PARAMS[index]
        self._send(mavlink.MAVLink_param_value_message(
            p.name.encode("ascii"), float(self.params[p.name]), mavlink.MAV_PARAM_TYPE_REAL32,
            len(PARAMS), index))

    @staticmethod
    def _param_name(raw: bytes | str) -> str:
        if isinstance(raw, bytes):
            raw = raw.decode("ascii", "replace")
        return raw.split("\x00", 1)[0].strip()

    def _param_index(self, name: str) -> int | None:
        return next((i for i, p in enumerate(PARAMS) if p.name == name), None)

    def _param_read(self, msg: mavlink.MAVLink_message) -> None:
        index = int(msg.param_index)
        if index < 0:
            index = self._param_index(self._param_name(msg.param_id))
        if index is not None and 0 <= index < len(PARAMS):
            self._send_param(index)

    def _param_set(self, msg: mavlink.MAVLink_message) -> None:
        name = self._param_name(msg.param_id)
        index = self._param_index(name)
        if index is None:
            return
        spec = PARAMS[index]
        value = float(msg.param_value)
        if spec.read_only:
            self._say(mavlink.MAV_SEVERITY_WARNING, f"{name} is read only")
        elif not (math.isfinite(value) and spec.lo <= value <= spec.hi):
            self._say(mavlink.MAV_SEVERITY_WARNING, f"{name} {value:g} outside {spec.lo:g}..{spec.hi:g}")
        else:
            if name == "FS_GCS_ENABLE":
                value = float(round(value))
            if name == "SYSID_MYGCS":
                value = float(int(value))
            self.params[name] = value
            if name == "SR0_POSITION":
                self._pose_every = Every(value)
            elif name == "LDR_RATE_HZ":
                self._scan_every = Every(value)
        self._send_param(index)
