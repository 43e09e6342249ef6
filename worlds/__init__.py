"""World files, their loader and validator, the paper's world library, generators and the
exact 2-D ray caster over true geometry."""

from worlds.model import Obstacle, ObstacleKind, Pose2, World

__all__ = ["Obstacle", "ObstacleKind", "Pose2", "World"]
