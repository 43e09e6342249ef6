"""The simulated robot as its autopilot sees it: a :class:`fleet.vehicle.Body` over sim objects.

``SimBody(tank, lidar, controller, motion=Motion.PHYSICS)`` adapts a body of either scene (a
pybullet ``sim.Tank``, or a ``sim.PlanarTank`` or ``sim.PointBody`` in teleport or kinematic
motion), its ``sim.Lidar`` and, in physics motion, its ``sim.WaypointController`` (in
kinematic motion, its handle in the fleet's ``sim.KinematicFleet``, ``drive=``). The run loop, which owns the scene and its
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
               move is shorter than 1 mm); its LIDAR keeps its rate (a scan at once on
               arrival could catch a teammate sent in the same update not yet placed);
               ``sim.TeleportError`` (a ``ValueError``) if the footprint there is not
               free, which the vehicle turns into a refusal
KINEMATIC      the body turns towards ``xy`` and drives there at the tank's limits,
               without dynamics, stopping short of what is in the way
               (:class:`sim.kinematic.KinematicFleet`, which the run loop advances once
               a tick for the whole fleet; :meth:`SimBody.tick` only keeps the scan)
=============  =========================================================================

A chassis set down by pybullet (at its start or by a teleport) settles (a planar scene's
bodies do not: holding one where it is costs nothing): it slides back by
about 1.4 mm over its first second, most of it between 0.5 s and 1 s. A teleporting body is
the paper's observer *placed* at its vantage point, so it is held there: after each of its
LIDAR scans it is set at the pose it was placed at again (a choice: once a scan, not every
tick, which costs a quarter of the scene's step time per robot; between two scans at
10 Hz it settles by microns). Without that, two scans of one vantage point would differ
by when they were taken after the arrival, which on a lossy link, or behind a real link
paced to the wall clock, is timing and not the plan. For the same reason the heading of a
teleport is the direction from where the tank was placed, not from where it has slid to.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace

import numpy as np

from typing import TYPE_CHECKING, Any

from perception.scan import Scan
from sim.body_state import TankState
from sim.controller import ControllerStatus, WaypointController
from sim.motion import Motion
from worlds.model import Pose2

if TYPE_CHECKING:
    from sim.lidar import Lidar

log = logging.getLogger(__name__)


class SimBody:
    """A simulated body with lidar (and controller, in physics motion), as a vehicle body.

    Parameters
    ----------
    tank : sim.Tank, sim.PlanarTank or sim.PointBody
        Any body with ``state()`` and ``teleport(pose)``; physics motion needs a
        ``sim.Tank``.
    lidar : sim.Lidar
        Only kept for reference (the run loop scans and passes scans to :meth:`tick`).
    controller : sim.WaypointController or None
        Drives the tank in ``Motion.PHYSICS`` (a default one is made if ``None``); unused,
        and left ``None``, in the other motions.
    motion : sim.Motion
    drive : sim.kinematic.KinematicDrive or None
        This body's handle in the fleet's :class:`sim.kinematic.KinematicFleet`; needed in
        ``Motion.KINEMATIC``, and only there.
    """

    def __init__(self, tank: Any, lidar: Lidar | None = None, controller: WaypointController | None = None,
                 *, motion: Motion = Motion.PHYSICS, drive: Any = None) -> None:
        self.tank = tank
        self.lidar = lidar
        self._motion = Motion(motion)
        self._physics = self._motion is Motion.PHYSICS  # tested every tick: no enum lookup
        if (self._motion is Motion.KINEMATIC) != (drive is not None):
            raise ValueError(f"robot {tank.index}: a kinematic drive goes with kinematic motion, and "
                             f"kinematic motion needs one (motion {self._motion.value})")
        self._drive = drive
        if self._physics and not hasattr(tank, "set_track_speeds"):
            raise ValueError(f"physics motion drives a pybullet sim.Tank; robot {tank.index} is a "
                             f"{type(tank).__name__}, which only teleports")
        if controller is None and self._physics:
            controller = WaypointController(tank)
        self.controller = controller
        self._scans: list[Scan] = []
        self._status = ControllerStatus.IDLE
        s = tank.state()
        self._placed = Pose2(float(s.x), float(s.y), float(s.yaw))  # where it was last set

    @property
    def motion(self) -> Motion:
        """How the body moves (fixed for its life)."""
        return self._motion

    @property
    def status(self) -> ControllerStatus:
        """What the body is doing, or why it stopped (the kinematic drive's own, live)."""
        return self._status if self._drive is None else self._drive.status

    @status.setter
    def status(self, value: ControllerStatus) -> None:
        self._status = value

    # -- called by the run loop ------------------------------------------------------------
    def tick(self, scan: Scan | None = None) -> ControllerStatus:
        """One physics tick: keep ``scan`` for the vehicle and step the controller."""
        if scan is not None:
            self._scans.append(scan)
        if self._physics:
            self._status = self.controller.update(scan)
        elif self._drive is not None:
            pass  # the fleet's KinematicFleet moves it, once a tick for every body
        elif scan is not None:
            try:
                self.tank.teleport(self._placed)  # held where it was placed (see the module doc)
            except ValueError as exc:  # pragma: no cover - its own place was free a scan ago
                log.debug("tank not held at %s: %s", self._placed, exc)
        return self.status

    # -- the Body interface ----------------------------------------------------------------
    def state(self) -> TankState:
        return self.tank.state() if self._drive is None else self._drive.state()

    def go_to(self, target_xy: np.ndarray, speed_mps: float) -> None:
        xy = np.asarray(target_xy, dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise ValueError(f"SimBody.go_to: target must be 2 finite numbers, got {target_xy!r}")
        if self.motion is Motion.TELEPORT:
            dx, dy = xy[0] - self._placed.x, xy[1] - self._placed.y
            yaw = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-3 else self._placed.yaw
            pose = Pose2(float(xy[0]), float(xy[1]), yaw)
            self.tank.teleport(pose)
            self._placed = pose
            self.status = ControllerStatus.ARRIVED
            return
        if self._drive is not None:
            self._drive.go_to(xy, float(speed_mps))
            return
        cfg = self.controller.config
        if cfg.max_speed_mps != speed_mps:
            self.controller.config = replace(cfg, max_speed_mps=float(speed_mps))
        self.controller.set_target(xy)
        self.status = self.controller.status

    def hold(self) -> None:
        if self.motion is Motion.PHYSICS:
            self.controller.hold()
        elif self._drive is not None:
            self._drive.hold()
        self.status = ControllerStatus.IDLE

    def take_scans(self) -> list[Scan]:
        out, self._scans = self._scans, []
        return out
