"""Kinematic motion: bodies follow their targets at the tank's limits, without dynamics.

A :class:`KinematicFleet` moves the bodies of a scene (planar or pybullet tanks, point
bodies) the way :class:`sim.controller.WaypointController` drives a tank, with the
dynamics taken out: sent to a point, a body turns in place towards it at its turn-rate
limit (:attr:`sim.tank_config.TankConfig.max_turn_rate_radps`), then drives straight to
it at the commanded speed (at most the tank's top speed) and stops on it. Its path is the
polyline of its targets. Collisions are checked geometrically, on the world's true
geometry and the other robots' footprints, and a body stops short as the controller's
safety check stops a tank: with its front bumper ``stop_distance_m`` from what lies in the
lane ahead (half width ``width / 2 + side_margin_m``; :class:`sim.controller.ControllerConfig`
gives both), status ``BLOCKED``; a turn that would bring its footprint within the
scene's clearance of an obstacle or a robot stops at the last free heading, ``BLOCKED``
too. Static obstacles are worked out once a leg (:mod:`sim.kinematic_clearance`), the
robots every tick (:mod:`sim.kinematic_kernel`).

Choices (and why):

- No acceleration: speed and yaw rate jump between 0 and their limits, so a leg takes
  ``|turn| / omega_max + length / speed``. The controller's ramps are a property of the
  pybullet tank, not of the plan; without them a kinematic run is a plan executed at the
  tank's limits.
- A point body (no hull) turns at once and keeps clear of obstacles only (points collide
  with no robot, as in the scenes' teleport test).
- A target within 1 micrometre of the body is arrived at where it stands.

The fleet's state is kept in arrays (a row a body), and one compiled call moves every
body in motion by one tick (:meth:`KinematicFleet.advance`), so a tick costs the same
few microseconds of Python whatever the fleet's size. The scene's bodies are set at the
fleet's poses only when something reads them, before a scan (:meth:`KinematicFleet.sync`).

State of a body, :meth:`KinematicFleet.state`:

=========  =====  ================================================================
field      unit   meaning
=========  =====  ================================================================
``x, y``   m      body centre
``yaw``    rad    heading, in [-pi, pi)
``v``      m/s    forward speed of the last tick (the drive speed, or 0)
``omega``  rad/s  yaw rate of the last tick (+- the turn rate, or 0)
=========  =====  ================================================================
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from sim.body_state import TankState, wrap
from sim.controller import ControllerConfig, ControllerStatus
from sim.free_space import TELEPORT_CLEARANCE_M
from sim.kinematic_clearance import StaticClearance
from sim.kinematic_kernel import ARRIVED, BLOCKED, DRIVING, IDLE, STATUS_NAMES, TURNING, advance

#: A target closer than this (m) is arrived at where the body stands.
ARRIVE_EPS_M = 1e-6

_STATUS = tuple(ControllerStatus(name) for name in STATUS_NAMES)


class KinematicFleet:
    """The kinematic motion of a scene's bodies (see the module docstring).

    Parameters
    ----------
    scene : sim.PlanarScene or sim.Scene
        Gives the world, the tick (``dt_s``) and the clock (``time_s``).
    bodies : sequence of the scene's bodies
        Moved by this fleet, robot ``i`` being ``bodies[i]``; each must have
        ``pose_tuple()``, ``half_extents``, ``footprint_radius_m``, ``collides``,
        ``config`` and ``place(x, y, yaw)``.
    config : sim.ControllerConfig, optional
        Its ``stop_distance_m``, ``side_margin_m`` and ``max_speed_mps`` (a cap on every
        commanded speed) are used.
    """

    def __init__(self, scene: Any, bodies: Sequence[Any], config: ControllerConfig | None = None) -> None:
        self.scene = scene
        self.bodies = tuple(bodies)
        self.config = c = config or ControllerConfig()
        n = len(self.bodies)
        self.pose = np.array([b.pose_tuple() for b in self.bodies], dtype=float).reshape(n, 3)
        self.half = np.array([b.half_extents or (0.0, 0.0) for b in self.bodies], dtype=float).reshape(n, 2)
        self.radius = np.array([b.footprint_radius_m for b in self.bodies], dtype=float)
        self.collides = np.array([bool(b.collides) for b in self.bodies], dtype=bool)
        tanks = [b.config for b in self.bodies]
        self.omega_max = np.array([math.inf if t is None else t.max_turn_rate_radps for t in tanks])
        self.vmax = np.array([math.inf if t is None else t.max_track_speed_mps for t in tanks])
        if c.max_speed_mps is not None:
            self.vmax = np.minimum(self.vmax, c.max_speed_mps)
        self.lane = self.half[:, 1] + c.side_margin_m
        self.phase = np.full(n, IDLE, dtype=np.int64)
        self.status = np.full(n, IDLE, dtype=np.int64)
        self.blocker = np.full(n, -1, dtype=np.int64)
        self.goal_yaw = self.pose[:, 2].copy()
        self.turn_stop = np.full(n, math.inf)
        self.leg = np.zeros(n)
        self.allowed = np.zeros(n)
        self.travelled = np.zeros(n)
        self.target = self.pose[:, :2].copy()
        self.speed = np.zeros(n)
        self.v_now = np.zeros(n)
        self.w_now = np.zeros(n)
        #: ``(N,)`` metres driven by each body so far.
        self.odometer = np.zeros(n)
        self.moved = np.zeros(n, dtype=bool)
        self._scratch = (np.empty((4, 2)), np.empty((4, 2)), np.empty(n, dtype=np.int64), np.empty(n))
        self._busy = 0
        cache = scene.world._cache
        self._clear = cache.get("kinematic_clearance")
        if self._clear is None:
            self._clear = cache["kinematic_clearance"] = StaticClearance(scene.world)

    def __len__(self) -> int:
        return len(self.bodies)

    @property
    def busy(self) -> int:
        """Bodies turning or driving."""
        return self._busy

    # -- commands -------------------------------------------------------------------------
    def go_to(self, i: int, xy: tuple[float, float] | np.ndarray, speed_mps: float) -> None:
        """Send body ``i`` to ``xy`` (metres, world frame) at ``speed_mps`` (capped at its
        top speed): a turn in place, then a straight drive, each stopped short of what is
        in the way."""
        tx, ty = float(xy[0]), float(xy[1])
        if not (math.isfinite(tx) and math.isfinite(ty)):
            raise ValueError(f"KinematicFleet.go_to: target must be finite, got {xy!r}")
        if not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"KinematicFleet.go_to: speed must be > 0 m/s, got {speed_mps!r}")
        x, y, yaw = (float(v) for v in self.pose[i])
        dist = math.hypot(tx - x, ty - y)
        self.blocker[i] = -1
        self.v_now[i] = self.w_now[i] = 0.0
        if dist <= ARRIVE_EPS_M:
            self.phase[i], self.status[i] = IDLE, ARRIVED
            self._busy = int(np.count_nonzero(self.phase))
            return
        heading = math.atan2(ty - y, tx - x)
        turn = wrap(heading - yaw)
        hl, hw = self.half[i]
        if not math.isfinite(self.omega_max[i]):  # a point turns at once
            self.pose[i, 2] = yaw = heading
            self.moved[i] = True
            turn = 0.0
        allow = self._clear.turn_allowance(x, y, yaw, turn, hl, hw)
        gap = self._clear.drive_gap(x, y, heading, hl, self.lane[i],
                                    dist + self.config.side_margin_m)
        self.goal_yaw[i] = heading
        self.turn_stop[i] = math.inf if allow >= abs(turn) else allow
        self.leg[i] = dist
        self.allowed[i] = dist if gap == math.inf else min(dist, max(0.0, gap - self.config.stop_distance_m))
        self.travelled[i] = 0.0
        self.target[i] = (tx, ty)
        self.speed[i] = min(float(speed_mps), self.vmax[i])
        self.phase[i] = self.status[i] = TURNING if turn != 0.0 else DRIVING
        self._busy = int(np.count_nonzero(self.phase))

    def hold(self, i: int) -> None:
        """Stop body ``i`` where it is (status ``IDLE``)."""
        self.phase[i] = self.status[i] = IDLE
        self.v_now[i] = self.w_now[i] = 0.0
        self._busy = int(np.count_nonzero(self.phase))

    # -- the clock ------------------------------------------------------------------------
    def advance(self, ticks: int = 1) -> int:
        """Move every body in motion by ``ticks`` ticks of the scene's ``dt_s``; return how
        many are still in motion (no work at all when none is)."""
        dt = self.scene.dt_s
        a, b, order, xs = self._scratch
        for _ in range(ticks):
            if not self._busy:
                break
            self._busy = advance(dt, self.config.stop_distance_m, TELEPORT_CLEARANCE_M, self.pose,
                                 self.half, self.radius, self.collides, self.phase, self.status,
                                 self.goal_yaw, self.turn_stop, self.leg, self.allowed,
                                 self.travelled, self.target, self.speed, self.omega_max,
                                 self.lane, self.v_now, self.w_now, self.odometer, self.moved,
                                 self.blocker, a, b, order, xs)
        return self._busy

    def sync(self) -> None:
        """Set the scene's bodies at the fleet's poses (those moved since the last sync)."""
        moved = np.flatnonzero(self.moved)
        if not len(moved):
            return
        for i in moved.tolist():
            x, y, yaw = self.pose[i]
            self.bodies[i].place(float(x), float(y), float(yaw))
        self.moved[moved] = False

    # -- readings -------------------------------------------------------------------------
    def state(self, i: int) -> TankState:
        """Body ``i``'s :class:`~sim.body_state.TankState` now (table in the module doc)."""
        x, y, yaw = self.pose[i]
        return TankState(float(x), float(y), float(yaw), float(self.v_now[i]), float(self.w_now[i]),
                         self.scene.time_s)

    def status_of(self, i: int) -> ControllerStatus:
        return _STATUS[int(self.status[i])]

    def reason(self, i: int) -> str:
        """Why body ``i`` stopped short, in words (empty unless ``BLOCKED``)."""
        if self.status[i] != BLOCKED:
            return ""
        j = int(self.blocker[i])
        return f"robot {j} in the way" if j >= 0 else "obstacle in the way"

    def drive(self, i: int) -> KinematicDrive:
        """The handle of body ``i`` (what :class:`fleet.sim_body.SimBody` drives)."""
        return KinematicDrive(self, i)


class KinematicDrive:
    """One body of a :class:`KinematicFleet`: ``go_to``, ``hold``, ``status``, ``state()``."""

    def __init__(self, fleet: KinematicFleet, index: int) -> None:
        self.fleet = fleet
        self.index = index

    def go_to(self, xy: np.ndarray, speed_mps: float) -> None:
        self.fleet.go_to(self.index, xy, speed_mps)

    def hold(self) -> None:
        self.fleet.hold(self.index)

    @property
    def status(self) -> ControllerStatus:
        return self.fleet.status_of(self.index)

    @property
    def reason(self) -> str:
        return self.fleet.reason(self.index)

    def state(self) -> TankState:
        return self.fleet.state(self.index)


__all__ = ["ARRIVED", "BLOCKED", "DRIVING", "IDLE", "TURNING", "KinematicDrive", "KinematicFleet"]
