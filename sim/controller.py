"""On-board waypoint controller of a tank: turn in place, then drive with heading correction.

The controller runs at ``control_rate_hz`` (default 60 Hz) while :meth:`WaypointController.update`
is called every physics tick; between control instants it returns its last status without
touching pybullet, as a real fixed-rate motor controller does.

Safety stop: while driving, the last scan's returns are moved into the body frame at the
current pose; a return inside the corridor ahead (half width ``width/2 + side_margin_m``),
closer to the front bumper than ``stop_distance_m`` and not beyond the target, stops the
tank with status ``BLOCKED``. The controller never drives into what it can see.

Stuck detector: while turning or driving, if over ``stuck_window_s`` the distance to the
target shrank by less than ``stuck_progress_m`` and the heading error by less than
``stuck_turn_rad``, the tank stops with status ``STUCK`` instead of pushing forever.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

import numpy as np

from perception import Scan
from sim._checks import non_negative, positive
from sim.body_state import wrap
from sim.safety_kernel import gap_ahead, near_returns

if TYPE_CHECKING:
    from sim.tank import Tank


#: Extra reach (m) of the safety check beyond footprint + stop distance + margin: what the
#: tank may cover between two scans (0.1 s at 0.5 m/s is 5 cm) with room to spare.
NEAR_SLACK_M = 0.25


class ControllerStatus(str, Enum):
    """What the controller is doing (or why it stopped)."""

    IDLE = "idle"
    TURNING = "turning"
    DRIVING = "driving"
    ARRIVED = "arrived"
    STUCK = "stuck"
    BLOCKED = "blocked"

    #: Whether the tank is under way (turning or driving). A plain attribute of each
    #: member, set below: a loop asks it of every controller on every tick, and a
    #: property costs a call each time.
    active: bool


for _status in ControllerStatus:
    _status.active = _status.value in ("turning", "driving")
del _status

# On Python 3.11 an enum member looked up through its class costs about 0.2 us (the
# class's attribute lookup misses and falls back to a call); the control loop, which runs
# for every tank on every tick, names the two it tests through these module names.
_TURNING = ControllerStatus.TURNING
_DRIVING = ControllerStatus.DRIVING


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and tolerances of :class:`WaypointController` (SI units)."""

    control_rate_hz: float = 60.0
    arrive_tolerance_m: float = 0.02
    heading_tolerance_rad: float = math.radians(1.0)
    drive_heading_rad: float = math.radians(10.0)
    retarget_heading_rad: float = math.radians(35.0)
    turn_gain: float = 4.0
    min_turn_rate_radps: float = 0.15
    heading_gain: float = 3.0
    speed_gain: float = 1.5
    min_speed_mps: float = 0.03
    max_speed_mps: float | None = None
    stop_distance_m: float = 0.12
    side_margin_m: float = 0.03
    stuck_window_s: float = 2.0
    stuck_progress_m: float = 0.02
    stuck_turn_rad: float = math.radians(3.0)

    def __post_init__(self) -> None:
        for name in ("control_rate_hz", "arrive_tolerance_m", "heading_tolerance_rad",
                     "drive_heading_rad", "retarget_heading_rad", "turn_gain", "heading_gain",
                     "speed_gain", "stuck_window_s"):
            positive("ControllerConfig", name, getattr(self, name))
        for name in ("min_turn_rate_radps", "min_speed_mps", "stop_distance_m", "side_margin_m",
                     "stuck_progress_m", "stuck_turn_rad"):
            non_negative("ControllerConfig", name, getattr(self, name))
        if self.max_speed_mps is not None:
            positive("ControllerConfig", "max_speed_mps", self.max_speed_mps)
        if self.drive_heading_rad >= self.retarget_heading_rad:
            raise ValueError(
                "ControllerConfig.drive_heading_rad must be below retarget_heading_rad "
                f"({self.drive_heading_rad} >= {self.retarget_heading_rad})"
            )


class WaypointController:
    """Drives one :class:`Tank` to a point (or a heading) and reports its status.

    Parameters
    ----------
    tank : Tank
    config : ControllerConfig, optional
    """

    def __init__(self, tank: Tank, config: ControllerConfig | None = None) -> None:
        self.tank = tank
        self._scene = tank.scene
        self.config = config or ControllerConfig()
        self._countdown = 0
        self._target: tuple[float, float] | None = None
        self._heading: float | None = None
        self._status = ControllerStatus.IDLE
        self._active = False
        self._scan: Scan | None = None
        self._scan_xy: np.ndarray | None = None
        self._mark_t = 0.0
        self._mark_dist: float | None = None
        self._mark_err = 0.0
        self.reason = ""

    @property
    def config(self) -> ControllerConfig:
        """The gains and tolerances; a new config takes effect at the next control instant."""
        return self._config

    @config.setter
    def config(self, config: ControllerConfig) -> None:
        c = self._config = config
        tc = self.tank.config
        self._period_ticks = max(1, round(1.0 / (c.control_rate_hz * self._scene.dt_s)))
        # Constants of the control law, worked out once a config (it runs 60 times a
        # second a tank).
        self._half_track = tc.track_width_m / 2
        self._vmax = tc.max_track_speed_mps if c.max_speed_mps is None else min(c.max_speed_mps,
                                                                                tc.max_track_speed_mps)
        self._half_length = tc.length_m / 2
        self._corridor = tc.width_m / 2 + c.side_margin_m
        self._near_reach = tc.footprint_radius_m + c.stop_distance_m + c.side_margin_m + NEAR_SLACK_M

    # -- commands -----------------------------------------------------------------------------
    @property
    def status(self) -> ControllerStatus:
        return self._status

    @property
    def target(self) -> np.ndarray | None:
        """``(2,)`` current target, metres, or None."""
        return None if self._target is None else np.array(self._target)

    def set_target(self, xy: np.ndarray | tuple[float, float]) -> None:
        """Go to ``xy`` (metres, world frame): turn toward it in place, then drive."""
        t = np.asarray(xy, dtype=float)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise ValueError(f"WaypointController.set_target: target must be finite (2,), got {xy!r}")
        self._target = (float(t[0]), float(t[1]))
        self._heading = None
        self._start(ControllerStatus.TURNING)

    def set_heading(self, yaw: float) -> None:
        """Turn in place to world heading ``yaw`` (rad) and report ``ARRIVED`` there."""
        if not math.isfinite(yaw):
            raise ValueError(f"WaypointController.set_heading: yaw must be finite, got {yaw!r}")
        self._target = None
        self._heading = wrap(yaw)
        self._start(ControllerStatus.TURNING)

    def hold(self) -> None:
        """Stop the tracks and forget the target (status ``IDLE``)."""
        self._target = None
        self._heading = None
        self._status = ControllerStatus.IDLE
        self._active = False
        self.tank.set_track_speeds(0.0, 0.0)

    def _start(self, status: ControllerStatus) -> None:
        self._status = status
        self._active = True
        self._countdown = 0
        self._mark_dist = None
        self.reason = ""

    def _stop(self, status: ControllerStatus, reason: str = "") -> ControllerStatus:
        self._status = status
        self._active = False
        self.reason = reason
        self.tank.set_track_speeds(0.0, 0.0)
        return status

    # -- the loop -----------------------------------------------------------------------------
    def update(self, scan: Scan | None = None) -> ControllerStatus:
        """One physics tick: remember ``scan`` if given; at control instants, act.

        Returns
        -------
        ControllerStatus
        """
        if scan is not None:
            self._scan = scan
            self._scan_xy = self._near_points(scan)
        if not self._active:
            return self._status
        if self._countdown > 0:
            self._countdown -= 1
            return self._status
        self._countdown = self._period_ticks - 1
        x, y, yaw = self.tank.pose_tuple()
        return self._act(x, y, yaw, self._scene.time_s)

    def _near_points(self, scan: Scan) -> np.ndarray:
        """World-frame ``(k, 2)`` returns close enough to matter before the next scan."""
        x, y, yaw = scan.pose
        return near_returns(scan.ranges, scan.angles, float(x), float(y), float(yaw), self._near_reach)

    def _act(self, x: float, y: float, yaw: float, t_s: float) -> ControllerStatus:
        c = self._config
        heading = self._heading
        if heading is not None:
            dist = 0.0
            err = wrap(heading - yaw)
            if abs(err) <= c.heading_tolerance_rad:
                return self._stop(ControllerStatus.ARRIVED)
        else:
            assert self._target is not None
            tx, ty = self._target
            dx = tx - x
            dy = ty - y
            dist = math.hypot(dx, dy)
            if dist <= c.arrive_tolerance_m:
                return self._stop(ControllerStatus.ARRIVED)
            err = wrap(math.atan2(dy, dx) - yaw)
        abs_err = abs(err)
        # The stuck check's window test first, here: inside a window (all but one control
        # instant in 120) it has nothing to do.
        if (self._mark_dist is None or t_s - self._mark_t >= c.stuck_window_s) and self._stuck(t_s, dist, abs_err):
            return self._stop(ControllerStatus.STUCK, f"no progress in {c.stuck_window_s:g} s")
        half_track = self._half_track
        vmax = self._vmax
        turning = self._status is _TURNING
        if turning and heading is None and abs_err <= c.drive_heading_rad:
            turning = False
        elif not turning and abs_err >= c.retarget_heading_rad:
            turning = True
        if turning:
            self._status = _TURNING
            rate = max(c.turn_gain * abs_err, c.min_turn_rate_radps)
            omega = math.copysign(min(rate, vmax / half_track), err)
            self.tank.set_track_speeds(-omega * half_track, omega * half_track)
            return _TURNING
        self._status = _DRIVING
        if self._scan_xy is not None and self._scan_xy.shape[0]:
            blocker = self._blocker(x, y, yaw, dist)
            if blocker is not None:
                return self._stop(ControllerStatus.BLOCKED, f"return at {blocker:.3f} m ahead of the bumper")
        v = min(vmax, max(c.speed_gain * dist, c.min_speed_mps)) * max(0.0, math.cos(err))
        omega = c.heading_gain * err
        left, right = v - omega * half_track, v + omega * half_track
        scale = max(1.0, abs(left) / vmax, abs(right) / vmax)
        self.tank.set_track_speeds(left / scale, right / scale)
        return _DRIVING

    def _stuck(self, t_s: float, dist: float, err: float) -> bool:
        """Whether the last stuck window ended without progress (called only when no
        window is open or the open one has run out: the caller tests that inline)."""
        c = self._config
        if self._mark_dist is None:
            self._mark_t, self._mark_dist, self._mark_err = t_s, dist, err
            return False
        progressed = (self._mark_dist - dist >= c.stuck_progress_m) or (self._mark_err - err >= c.stuck_turn_rad)
        self._mark_t, self._mark_dist, self._mark_err = t_s, dist, err
        return not progressed

    def _blocker(self, x: float, y: float, yaw: float, dist: float) -> float | None:
        """Distance (m) from the front bumper to the nearest return in the way, or None
        (called only with near returns to test: the caller checks there are some)."""
        c = self._config
        gap = gap_ahead(self._scan_xy, x, y, yaw, self._half_length, self._corridor,
                        c.stop_distance_m, dist + self._half_length + c.side_margin_m)
        return None if gap == math.inf else gap
