"""What the autopilot drives: the body protocol (the simulated tank or a test double)."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from perception.scan import Scan


class BodyState(Protocol):
    """What the vehicle reads from its body (``sim.TankState`` has these fields)."""

    x: float
    y: float
    yaw: float
    v: float
    omega: float


class Body(Protocol):
    """The robot as the autopilot sees it (ENU world frame, metres, radians).

    ``state()`` the current pose and speeds; ``go_to(target_xy (2,), speed_mps)`` start
    driving (or teleport) to a point, raising ``ValueError`` if the body cannot go there;
    ``hold()`` stop where it is; ``take_scans()`` the scans taken since the last call,
    oldest first.
    """

    def state(self) -> BodyState: ...

    def go_to(self, target_xy: np.ndarray, speed_mps: float) -> None: ...

    def hold(self) -> None: ...

    def take_scans(self) -> list[Scan]: ...
