"""How a robot's body gets to its commanded vantage point."""

from __future__ import annotations

from enum import Enum


class Motion(str, Enum):
    """Motion mode of a run.

    ``PHYSICS``: the tank drives under pybullet dynamics with its
    :class:`~sim.controller.WaypointController`. ``TELEPORT``: the body is set at the
    commanded pose (after a free-space check) as in the paper's simulations.
    ``KINEMATIC``: the body turns and drives to the commanded point at the tank's limits
    without dynamics, stopping short of what is in the way
    (:class:`~sim.kinematic.KinematicFleet`). The sensing is the same in all three.
    """

    PHYSICS = "physics"
    TELEPORT = "teleport"
    KINEMATIC = "kinematic"
