"""How a vehicle answers what it receives: heartbeats, commands, mode and arming."""

from __future__ import annotations

import math

from fleet.mavlink_profile import FORCE_ARM_MAGIC, SUPPORTED_MODES, VEHICLE_COMPID, RoverMode, is_for, mavlink
from fleet.vehicle.config import PARAMS
from fleet.vehicle.state import VehicleBase

REQUESTABLE = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: "heartbeat",
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: "sys_status",
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: "pose",
    mavlink.MAVLINK_MSG_ID_ATTITUDE: "pose",
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: "home",
    mavlink.MAVLINK_MSG_ID_OBSTACLE_DISTANCE: "scan",
}



class CommandsMixin(VehicleBase):
    """Dispatch of received messages and ``COMMAND_LONG``, for :class:`fleet.vehicle.Vehicle`."""

    def _handle(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if msg.get_srcSystem() == int(self.params["SYSID_MYGCS"]):
            self.last_gcs_packet_s = self._t_s
        if kind == "HEARTBEAT":
            if msg.get_srcSystem() == int(self.params["SYSID_MYGCS"]):
                self.last_gcs_heartbeat_s = self._t_s
                if self.failsafe:
                    self.failsafe = False
                    self._say(mavlink.MAV_SEVERITY_INFO, "GCS failsafe cleared")
            return
        if not is_for(msg, self.sysid, VEHICLE_COMPID):
            return
        if kind == "COMMAND_LONG":
            self._command_long(msg)
        elif kind == "COMMAND_INT":
            self._ack(msg, msg.command, mavlink.MAV_RESULT_UNSUPPORTED)
        elif kind == "SET_MODE":
            self._ack(msg, mavlink.MAV_CMD_DO_SET_MODE, self._set_mode(msg.custom_mode))
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._position_target(msg)
        elif kind == "PARAM_REQUEST_LIST":
            for i in range(len(PARAMS)):
                self._send_param(i)
        elif kind == "PARAM_REQUEST_READ":
            self._param_read(msg)
        elif kind == "PARAM_SET":
            self._param_set(msg)

    def _ack(self, msg: mavlink.MAVLink_message, command: int, result: int) -> None:
        self.stats.acks[result] = self.stats.acks.get(result, 0) + 1
        self._send(mavlink.MAVLink_command_ack_message(
            command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _command_long(self, msg: mavlink.MAVLink_message) -> None:
        self.stats.commands += 1
        cmd = msg.command
        if cmd == mavlink.MAV_CMD_DO_SET_MODE:
            result = mavlink.MAV_RESULT_DENIED
            if math.isfinite(msg.param2) and int(msg.param1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                result = self._set_mode(int(msg.param2))
            self._ack(msg, cmd, result)
        elif cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self._ack(msg, cmd, self._arm(msg.param1, msg.param2))
        elif cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            what = REQUESTABLE.get(int(msg.param1)) if math.isfinite(msg.param1) else None
            if what == "scan" and self._latest_scan is None and self._last_sent_scan is None:
                what = None  # no scan yet
            self._ack(msg, cmd, mavlink.MAV_RESULT_ACCEPTED if what else mavlink.MAV_RESULT_DENIED)
            if what == "heartbeat":
                self._send(self._heartbeat())
            elif what == "sys_status":
                self._send(self._sys_status())
            elif what == "pose":
                self._send_pose()
            elif what == "home":
                self._send(self._home_position())
            elif what == "scan":
                self._send_requested_scan()
        else:
            self._ack(msg, cmd, mavlink.MAV_RESULT_UNSUPPORTED)

    def _set_mode(self, number: int) -> int:
        try:
            mode = RoverMode(int(number))
        except ValueError:
            return mavlink.MAV_RESULT_DENIED
        if mode not in SUPPORTED_MODES:
            self._say(mavlink.MAV_SEVERITY_WARNING, f"Mode {mode.name} not supported")
            return mavlink.MAV_RESULT_DENIED
        if mode != self.mode:
            self.mode = mode
            if mode != RoverMode.GUIDED:
                self._stop()
        return mavlink.MAV_RESULT_ACCEPTED

    def _arm(self, param1: float, param2: float) -> int:
        if param1 == 1.0:
            self.armed = True
            return mavlink.MAV_RESULT_ACCEPTED
        if param1 == 0.0:
            if self.armed:
                self.armed = False
                self._stop()
            return mavlink.MAV_RESULT_ACCEPTED
        return mavlink.MAV_RESULT_DENIED if param2 != FORCE_ARM_MAGIC else mavlink.MAV_RESULT_FAILED
