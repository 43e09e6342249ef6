"""Configuration of the baseline planners (random walk, frontier exploration)."""

from __future__ import annotations

from dataclasses import dataclass

from perception import VisibilityConfig
from planning.config import _positive
from planning.explored_map import Bounds, check_bounds
from planning.types import Mode
from planning.work_config import WorkConfig


@dataclass(frozen=True)
class BaselineConfig:
    """Parameters shared by :class:`RandomWalkPlanner` and :class:`FrontierPlanner`.

    Attributes
    ----------
    bounds : (xmin, ymin, xmax, ymax), metres
    resolution_m : float
        Explored-map cell size, metres.
    buffer_m : float
        ``lambda``: least distance of a vantage point (and of every move) to a seen boundary;
        also the body radius of :mod:`planning.teammates` (a teammate's chassis plus margin).
    step_cap : int
        Most vantage points per robot; 400 for the random walk as in Fig. 5.
    mode : Mode
        Turns for several robots.
    samples : int
        Candidate points drawn per random-walk decision before giving up.
    visibility : perception.VisibilityConfig or None
    work : WorkConfig
        How the work left is judged (:mod:`planning.work_left`): both baselines stop when
        none of it is reachable.
    """

    bounds: Bounds
    resolution_m: float = 0.05
    buffer_m: float = 0.2
    step_cap: int = 400
    mode: Mode = Mode.CONCURRENT
    samples: int = 512
    visibility: VisibilityConfig | None = None
    work: WorkConfig = WorkConfig()

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", check_bounds(self.bounds, "BaselineConfig.bounds"))
        if self.visibility is not None and not isinstance(self.visibility, VisibilityConfig):
            raise ValueError(
                "BaselineConfig.visibility must be a perception.VisibilityConfig or None, "
                f"got {type(self.visibility).__name__}"
            )
        _positive("BaselineConfig.resolution_m", self.resolution_m, allow_none=False)
        _positive("BaselineConfig.buffer_m", self.buffer_m, allow_none=False)
        if self.step_cap < 1:
            raise ValueError(f"BaselineConfig.step_cap must be >= 1, got {self.step_cap}")
        if self.samples < 1:
            raise ValueError(f"BaselineConfig.samples must be >= 1, got {self.samples}")
        if not isinstance(self.mode, Mode):
            object.__setattr__(self, "mode", Mode(self.mode))
        if not isinstance(self.work, WorkConfig):
            raise ValueError(f"BaselineConfig.work must be a WorkConfig, got {type(self.work).__name__}")
