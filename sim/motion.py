"""How a robot's body gets to its commanded vantage point."""

from __future__ import annotations

from enum import Enum


class Motion(str, Enum):
    """Motion mode of a run.

    ``PHYSICS``: the tank drives under pybullet dynamics with its
    :class:`~sim.controller.WaypointController`. ``TELEPORT``: the body is set at the
    commanded pose (after a free-space check) as in the paper's simulations; the sensing
    is the same in both modes.
    """

    PHYSICS = "physics"
    TELEPORT = "teleport"
