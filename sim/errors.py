"""Exceptions raised by the simulator."""

from __future__ import annotations


class TeleportError(ValueError):
    """A teleport was refused: the commanded pose is not free or leaves the domain.

    Attributes
    ----------
    pose : worlds.Pose2
        The refused pose.
    obstacle : str
        What is in the way: an obstacle's name, ``"domain boundary"`` or ``"robot <i>"``.
    """

    def __init__(self, message: str, *, pose: object, obstacle: str) -> None:
        super().__init__(message)
        self.pose = pose
        self.obstacle = obstacle
