"""The planar state of a robot body, as every scene reports it (no pybullet here).

State layout (:class:`TankState`, all in the ENU world frame):

=========  =====  ================================================================
field      unit   meaning
=========  =====  ================================================================
``x``      m      body centre, east
``y``      m      body centre, north
``yaw``    rad    heading, CCW from +x, wrapped to [-pi, pi)
``v``      m/s    forward speed (world velocity projected on the heading)
``omega``  rad/s  yaw rate, CCW positive
``t_s``    s      sim time of the reading
=========  =====  ================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from worlds import Pose2


def wrap(angle: float) -> float:
    """Wrap one angle to [-pi, pi): the scalar twin of :func:`perception.wrap_angle` (no
    numpy call: it runs for every tank on every physics tick)."""
    w = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return w - 2.0 * math.pi if w >= math.pi else w


@dataclass(frozen=True)
class TankState:
    """Typed planar state of a tank; see the module docstring for the table."""

    x: float
    y: float
    yaw: float
    v: float
    omega: float
    t_s: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw", "v", "omega", "t_s"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"TankState.{name} must be finite, got {value!r}")

    @property
    def pose(self) -> Pose2:
        return Pose2(self.x, self.y, self.yaw)

    @property
    def xy(self) -> np.ndarray:
        """``(2,)`` float64 position, metres."""
        return np.array([self.x, self.y])
