"""Configuration of the baseline planners (random walk, frontier exploration)."""

from __future__ import annotations

from dataclasses import dataclass

from perception import VisibilityConfig
from planning.config import _positive
from planning.horizon_sides import SHADOW_TOL_SIGMAS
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
    probe_m, shadow_tol_m, shadow_tol_sigmas, merge_m : as in ``HorizonConfig``
        The random walk keeps the list of horizons too (:mod:`planning.edge_book`), to judge
        when the boundary is explored exactly as Algorithm 1 does.
    visibility : perception.VisibilityConfig or None
    teammates_visible : bool
        Whether robots show in each other's scans (tanks do, and their returns are masked
        from the map, :mod:`planning.teammates`; the paper's point observers do not).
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
    probe_m: float | None = None
    shadow_tol_m: float = 0.02
    shadow_tol_sigmas: float = SHADOW_TOL_SIGMAS
    merge_m: float | None = None
    visibility: VisibilityConfig | None = None
    teammates_visible: bool = True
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
        _positive("BaselineConfig.probe_m", self.probe_m)
        _positive("BaselineConfig.merge_m", self.merge_m)
        _positive("BaselineConfig.shadow_tol_m", self.shadow_tol_m, allow_none=False)
        _positive("BaselineConfig.shadow_tol_sigmas", self.shadow_tol_sigmas, allow_none=False, allow_zero=True)
        if self.step_cap < 1:
            raise ValueError(f"BaselineConfig.step_cap must be >= 1, got {self.step_cap}")
        if self.samples < 1:
            raise ValueError(f"BaselineConfig.samples must be >= 1, got {self.samples}")
        if not isinstance(self.mode, Mode):
            object.__setattr__(self, "mode", Mode(self.mode))
        if not isinstance(self.work, WorkConfig):
            raise ValueError(f"BaselineConfig.work must be a WorkConfig, got {type(self.work).__name__}")

    @property
    def probe(self) -> float:
        return float(self.probe_m) if self.probe_m is not None else max(2 * self.resolution_m, self.buffer_m)

    @property
    def merge(self) -> float:
        return float(self.merge_m) if self.merge_m is not None else max(2 * self.resolution_m, 0.5 * self.buffer_m)
