"""The simulated robot as its autopilot sees it: a :class:`fleet.vehicle.Body` over sim objects.

``SimBody(tank, lidar, controller, motion=Motion.PHYSICS)`` adapts a ``sim.Tank``, its
``sim.Lidar`` and ``sim.WaypointController``. The run loop, which owns the scene and its
batched scans, calls :meth:`SimBody.tick` once per physics tick *after* ``scene.step()``
with this robot's new scan (or ``None``); the vehicle then reads it through the
:class:`~fleet.vehicle.Body` methods.

=============  =========================================================================
motion         ``go_to(xy, speed_mps)``
=============  =========================================================================
PHYSICS        the controller turns the tank towards ``xy`` and drives there under
               pybullet dynamics, at most ``speed_mps``
TELEPORT       the tank is set at ``xy`` at once, facing the direction of travel from
               where it was last placed (its start or its last teleport; kept when the
               move is shorter than 1 mm); ``sim.TeleportError`` (a ``ValueError``) if
               the footprint there is not free, which the vehicle turns into a refusal
=============  =========================================================================

The heading of a teleport is taken from where the tank was *placed*, not from where it
stands: a chassis set down settles by about a millimetre in its first second under
pybullet, so the heading from its current position would depend on how long it waited
before the command came (which, behind a real link, is wall-clock timing).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from perception.scan import Scan
from sim import Lidar, Motion, Tank, TankState, WaypointController
from sim.controller import ControllerStatus
from worlds.model import Pose2


class SimBody:
    """A simulated tank with lidar and controller, as a vehicle body.

    Parameters
    ----------
    tank : sim.Tank
    lidar : sim.Lidar
        Only kept for reference (the run loop scans and passes scans to :meth:`tick`).
    controller : sim.WaypointController or None
        Required for ``Motion.PHYSICS``; a default one is made if ``None``.
    motion : sim.Motion
    """

    def __init__(self, tank: Tank, lidar: Lidar | None = None, controller: WaypointController | None = None,
                 *, motion: Motion = Motion.PHYSICS) -> None:
        self.tank = tank
        self.lidar = lidar
        self.motion = Motion(motion)
        self.controller = controller if controller is not None else WaypointController(tank)
        self._scans: list[Scan] = []
        self.status = ControllerStatus.IDLE
        s = tank.state()
        self._placed = (float(s.x), float(s.y))  # where a teleport last set the tank, m

    # -- called by the run loop ------------------------------------------------------------
    def tick(self, scan: Scan | None = None) -> ControllerStatus:
        """One physics tick: keep ``scan`` for the vehicle and step the controller."""
        if scan is not None:
            self._scans.append(scan)
        if self.motion is Motion.PHYSICS:
            self.status = self.controller.update(scan)
        return self.status

    # -- the Body interface ----------------------------------------------------------------
    def state(self) -> TankState:
        return self.tank.state()

    def go_to(self, target_xy: np.ndarray, speed_mps: float) -> None:
        xy = np.asarray(target_xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise ValueError(f"SimBody.go_to: target must be 2 finite numbers, got {target_xy!r}")
        if self.motion is Motion.TELEPORT:
            s = self.tank.state()
            dx, dy = xy[0] - self._placed[0], xy[1] - self._placed[1]
            yaw = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-3 else s.yaw
            self.tank.teleport(Pose2(float(xy[0]), float(xy[1]), yaw))
            self._placed = (float(xy[0]), float(xy[1]))
            self.status = ControllerStatus.ARRIVED
            return
        cfg = self.controller.config
        if cfg.max_speed_mps != speed_mps:
            self.controller.config = replace(cfg, max_speed_mps=float(speed_mps))
        self.controller.set_target(xy)
        self.status = self.controller.status

    def hold(self) -> None:
        if self.motion is Motion.PHYSICS:
            self.controller.hold()
        self.status = ControllerStatus.IDLE

    def take_scans(self) -> list[Scan]:
        out, self._scans = self._scans, []
        return out
