"""The run loop of kinematic motion: the fleet loop, with the bodies' tick made lean.

:class:`KinematicFleetLoop` is :class:`~fleet.run.fleet_loop.FleetLoop` (the same vehicles,
link, station, planner, recording and summary) with its per-tick body work replaced, so
that a tick costs a few Python calls whatever the fleet's size:

- one compiled call moves every body in motion (:meth:`sim.kinematic.KinematicFleet.advance`;
  no work when none is);
- the lidars are asked whether they are due only when the earliest of them is
  (:attr:`sim.Lidar.due_s`), and the scene's bodies are set at the fleet's poses only
  then, before the scan;
- only bodies with a scan are ticked (a kinematic :class:`~fleet.sim_body.SimBody`'s tick
  only keeps its scan);
- the robots' records (pose and path length, from the fleet's odometer: the exact length
  of the polyline driven) and the recording's poses are brought up to date at the pose
  log's rate (10 Hz of sim time) for the bodies that moved since, and for all of them when
  the run ends.

While no body moves, the loop steps straight to the next comms tick or scan, as in teleport
motion (:meth:`FleetLoop._next_event`). The physics and teleport motions keep :class:`FleetLoop`'s own per-body tick.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from fleet.run.fleet_loop import POSE_LOG_PERIOD_S, FleetLoop

log = logging.getLogger(__name__)


class KinematicTicks:
    """The bodies' and sensors' part of one tick of a kinematic fleet (shared by the run
    loop and ``bench/fleet_scale.py``).

    Parameters
    ----------
    fleet : sim.kinematic.KinematicFleet
    scene : the scene of its bodies
    lidars : list of sim.Lidar
        Robot ``i``'s is ``lidars[i]``.
    rng : numpy.random.Generator
        The scans' noise.
    """

    def __init__(self, fleet: Any, scene: Any, lidars: list[Any], rng: np.random.Generator) -> None:
        self.fleet = fleet
        self.scene = scene
        self.lidars = lidars
        self.rng = rng
        self._next_due = min((lid.due_s for lid in lidars), default=math.inf)

    def tick(self, t: float) -> list[tuple[int, Any]]:
        """Move the fleet by one tick; return ``(robot, scan)`` for each lidar due at ``t``."""
        fleet = self.fleet
        if fleet.busy:
            fleet.advance(1)
        if t < self._next_due:
            return []
        lidars = self.lidars
        due = [i for i, lid in enumerate(lidars) if lid.due(t)]
        fleet.sync()
        scans = self.scene.scan([lidars[i] for i in due], self.rng)
        self._next_due = min(lid.due_s for lid in lidars)
        return list(zip(due, scans))


class KinematicFleetLoop(FleetLoop):
    """:class:`FleetLoop` over a :class:`sim.kinematic.KinematicFleet` (see the module doc).

    Parameters
    ----------
    *args, **kwargs
        Those of :class:`FleetLoop`.
    fleet : sim.kinematic.KinematicFleet
        Moves ``tanks`` (robot ``i`` is the fleet's body ``i``).
    """

    def __init__(self, *args: Any, fleet: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.fleet = fleet
        self._ticks = KinematicTicks(fleet, self.scene, self.lidars, self.rng)
        self._logged = np.full((len(fleet), 3), np.nan)  # the poses last recorded

    def run(self) -> str:
        try:
            return super().run()
        finally:
            try:
                self._record(self.scene.time_s, every=True)
            except Exception:  # the records' last update must not mask how the run ended
                log.exception("recording the final poses failed")

    def _idle(self) -> bool:
        return not self.fleet.busy  # at rest, the ticks to the next comms tick or scan are void

    def _tick_bodies(self, t: float) -> None:
        for i, scan in self._ticks.tick(t):
            self.bodies[i].tick(scan)
        if t + 1e-12 >= self._next_pose_log:
            self._next_pose_log = t + POSE_LOG_PERIOD_S
            self._record(t)

    def _record(self, t: float, *, every: bool = False) -> None:
        """Bring the robots' records and the recording's poses up to date: those whose pose
        changed since they were last recorded (all of them with ``every``)."""
        pose, odometer = self.fleet.pose, self.fleet.odometer
        changed = np.any(pose != self._logged, axis=1)
        rows = range(len(pose)) if every else np.flatnonzero(changed).tolist()
        for i in rows:
            rec = self.state.robots[i]
            rec.pose = pose[i].copy()
            rec.path_length_m = float(odometer[i])
            if changed[i]:
                self.recorder.log_robot(i, t, rec.pose, self.footprint)
        self._logged[:] = pose
