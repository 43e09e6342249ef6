"""Configuration of the horizon planners (Algorithms 1 and 2) and the target finder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from perception import VisibilityConfig
from planning.horizon_sides import SHADOW_TOL_SIGMAS
from planning.explored_map import Bounds, check_bounds
from planning.types import EdgePolicy, Mode, StopRule
from planning.work_config import WorkConfig



def _positive(name: str, value: float | None, *, allow_none: bool = True, allow_zero: bool = False) -> None:
    if value is None:
        if not allow_none:
            raise ValueError(f"{name} must be given")
        return
    ok = value >= 0 if allow_zero else value > 0
    if not ok or not math.isfinite(value):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'} and finite, got {value!r}")


@dataclass(frozen=True)
class HorizonConfig:
    """Parameters of :class:`planning.HorizonPlanner`.

    Attributes
    ----------
    bounds : (xmin, ymin, xmax, ymax), metres
        The arena; the explored map covers it.
    resolution_m : float
        Explored-map cell size, metres.
    footprint_radius_m, clearance_margin_m : float
        The robot's footprint radius and an extra margin, metres. The buffer ``lambda`` of
        Algorithm 1 step 20 defaults to their sum; ``lambda`` is also the body radius of
        :mod:`planning.teammates` (every robot has the same footprint; the margin covers the
        range noise on a teammate's chassis).
    buffer_m : float or None
        ``lambda`` itself, metres (overrides the footprint rule).
    policy : EdgePolicy
        Which visible horizon to approach (step 9).
    mode : Mode
        Concurrent or sequential turns for several observers.
    order : tuple of int or None
        The order of turns in sequential mode (default ``0, 1, ..., n-1``).
    half_step_only_when_approaching : bool
        The paper's modified Algorithm 1 (its default, used for all its results) inserts the
        intermediate point ``x_{k+1/2}`` "only when approaching a cast horizon". The paper
        does not define the phrase further. We read "cast horizon" as the edge book does
        (:mod:`planning.edge_book`): the shadow a horizon casts on the surface behind it,
        next to its far point. So ``x_{k+1/2}`` is inserted when the occluder's own hidden
        surface behind the occluding point has been seen already and only the cast shadow
        is left (the observer goes for the far surface, and the halfway observation keeps
        its distance to the boundary even, the paper's reason for it), and ``r1`` exceeds
        ``half_step_min_m``; otherwise the move to ``x_{k+1}`` is one APPROACH of length
        ``r1 + r2`` along the same ray. Measured on the Fig. 5 worlds (seeds 0-29, point
        observer, lambda 0.1 m): 19 vantage points at the median, 22 at most, every run at
        >= 99.4 % of the boundary; the earlier reading (insert it whenever it at least
        halves the range to the occluding point) took 21 and 26 for the same coverage.
        ``False`` inserts it always (a zero-length HALF_STEP when ``r1 = 0``), as Algorithm
        1 is written.
    half_step_min_m : float or None
        Threshold on ``r1`` for the above (default ``lambda``), metres.
    step_cap : int
        Most vantage points per robot (the start counts as one).
    kappa_min : float
        ``|kappa|`` below this (1/m) counts as ``kappa = 0``.
    flat_shift_m : float or None
        For ``kappa = 0`` the paper shifts ``x_k`` "by a small amount to see the next edge":
        this amount, metres (default ``lambda``).
    flat_radius_m : float or None
        Radius of curvature assumed for the overshoot past a horizon whose measured
        curvature is 0 (a polygon corner), metres. Default (None): none, the paper's literal
        ``r2 = min(rho(Theta) - r1, 2 tan(pi/3) / 0) = rho(Theta) - r1``: the overshoot runs
        on to the far side (trimmed by the buffer). Measured with the point observer
        (lambda 0.1 m): fig7 in 4 + 4 vantage points (the paper's count) against 9 + 9 with
        a radius of 3 lambda, fig4a 11 against 12, Fig. 5 worlds unchanged (their blobs
        have no corners).
    max_approaches : int
        How often the same horizon may be gone past (see ``edge_book``).
    skip_grazing_edges : bool
        Ignore edges that :func:`planning.horizon_sides.is_grazing` calls a flat surface seen
        edge-on or a concave turn (off by default: every detected edge is a horizon, as in
        the paper; walls of the arena are dismissed anyway because the probe behind them lies
        outside the arena).
    probe_m : float or None
        Radius around a horizon's occluding point searched for reconstructed surface hidden
        from the vantage point it was found from, metres (default ``max(2 resolution,
        lambda)``); the horizon counts as seen once there is some (see ``edge_book``).
    shadow_tol_m : float
        How deep in that shadow (``-Xi``) such a point must lie, metres (at least).
    shadow_tol_sigmas : float
        With a noisy sensor (the noise figures of ``visibility``), how many standard
        deviations of its range noise such a point must lie in that shadow, when that is
        deeper than ``shadow_tol_m`` (:meth:`planning.edge_book.EdgeBook.shadow_tol`;
        default :data:`planning.horizon_sides.SHADOW_TOL_SIGMAS`); 0 keeps ``shadow_tol_m``
        alone. A noise-free sensor is not affected.
    merge_m : float or None
        Horizons whose occluding points lie closer than this are the same horizon, metres
        (default ``max(2 resolution, lambda / 2)``).
    separation_m : float or None
        Least distance between two robots' targets, metres (default ``2 lambda``: two
        footprints).
    max_orthogonal_moves : int
        Algorithm 2 step 10 moves a robot that sees no new horizon orthogonally to its
        nearest neighbour; at most this many times in a row before it takes over open
        horizons of the fleet by backtracking.
    orthogonal_step_m : float or None
        Length of that move, metres (default: half the free range in that direction).
    visibility : perception.VisibilityConfig or None
    teammates_visible : bool
        Whether robots show in each other's scans (tanks do, and their returns are masked
        from the map, :mod:`planning.teammates`; the paper's point observers do not).
        Passed to ``perception.visibility``.
    observe_on_backtrack : bool
        Algorithm 1 step 14 sets ``x_k`` back to an earlier vantage point. Its visibility
        function is on record (steps 4-5 are done), so by default the step for the chosen
        horizon is planned from there at once and the robot goes by way of it to the
        step's end (one vantage point: the step's). ``True`` sends the robot to the old
        vantage point to observe there again first (a vantage point that shows nothing new).
    look_into_slits : bool
        With ``stop=EXPLORED``: once the list of horizons is empty, look into every slit of
        the seen surface no scan has filled (:mod:`planning.slits`: a gap between
        neighbouring samples of a scan longer than ``resolution_m`` with a concave kink at
        one end, where a notch may hide surface behind a jump too small for eq. 4) before
        ending.
    slit_turn_rad : float
        The least concave turn of a slit's kink, radians.
    stop : StopRule
        ``EXPLORED`` (default): go on with frontier steps once the list of horizons is
        empty, until nothing reachable is left; ``HORIZONS``: Algorithm 1 as printed.
    work : WorkConfig
        How the work left is judged (:mod:`planning.work_left`).
    """

    bounds: Bounds
    resolution_m: float = 0.05
    footprint_radius_m: float = 0.15
    clearance_margin_m: float = 0.05
    buffer_m: float | None = None
    policy: EdgePolicy = EdgePolicy.NEAREST
    mode: Mode = Mode.CONCURRENT
    order: tuple[int, ...] | None = None
    half_step_only_when_approaching: bool = True
    half_step_min_m: float | None = None
    step_cap: int = 200
    kappa_min: float = 0.05
    flat_shift_m: float | None = None
    flat_radius_m: float | None = None
    max_approaches: int = 2
    skip_grazing_edges: bool = False
    probe_m: float | None = None
    shadow_tol_m: float = 0.02
    shadow_tol_sigmas: float = SHADOW_TOL_SIGMAS
    merge_m: float | None = None
    separation_m: float | None = None
    max_orthogonal_moves: int = 1
    orthogonal_step_m: float | None = None
    visibility: VisibilityConfig | None = None
    teammates_visible: bool = True
    observe_on_backtrack: bool = False
    look_into_slits: bool = True
    slit_turn_rad: float = 0.3
    stop: StopRule = StopRule.EXPLORED
    work: WorkConfig = WorkConfig()

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", check_bounds(self.bounds, "HorizonConfig.bounds"))
        if self.visibility is not None and not isinstance(self.visibility, VisibilityConfig):
            raise ValueError(
                "HorizonConfig.visibility must be a perception.VisibilityConfig or None, "
                f"got {type(self.visibility).__name__}"
            )
        _positive("HorizonConfig.resolution_m", self.resolution_m, allow_none=False)
        _positive("HorizonConfig.footprint_radius_m", self.footprint_radius_m, allow_none=False, allow_zero=True)
        _positive("HorizonConfig.clearance_margin_m", self.clearance_margin_m, allow_none=False, allow_zero=True)
        for name in ("buffer_m", "half_step_min_m", "flat_shift_m", "probe_m", "merge_m",
                     "separation_m", "orthogonal_step_m"):
            _positive(f"HorizonConfig.{name}", getattr(self, name))
        if self.lam <= 0:
            raise ValueError("HorizonConfig: the buffer lambda (footprint + margin) must be > 0")
        if not isinstance(self.policy, EdgePolicy):
            object.__setattr__(self, "policy", EdgePolicy(self.policy))
        if not isinstance(self.mode, Mode):
            object.__setattr__(self, "mode", Mode(self.mode))
        if not isinstance(self.stop, StopRule):
            object.__setattr__(self, "stop", StopRule(self.stop))
        if not isinstance(self.work, WorkConfig):
            raise ValueError(f"HorizonConfig.work must be a WorkConfig, got {type(self.work).__name__}")
        if self.step_cap < 1:
            raise ValueError(f"HorizonConfig.step_cap must be >= 1, got {self.step_cap}")
        if self.flat_radius_m is not None and not (self.flat_radius_m > 0):
            raise ValueError(f"HorizonConfig.flat_radius_m must be > 0, got {self.flat_radius_m!r}")
        if self.max_approaches < 1:
            raise ValueError(f"HorizonConfig.max_approaches must be >= 1, got {self.max_approaches}")
        if self.max_orthogonal_moves < 0:
            raise ValueError(f"HorizonConfig.max_orthogonal_moves must be >= 0, got {self.max_orthogonal_moves}")
        _positive("HorizonConfig.shadow_tol_m", self.shadow_tol_m, allow_none=False)
        _positive("HorizonConfig.shadow_tol_sigmas", self.shadow_tol_sigmas, allow_none=False, allow_zero=True)
        _positive("HorizonConfig.kappa_min", self.kappa_min, allow_none=False)
        _positive("HorizonConfig.slit_turn_rad", self.slit_turn_rad, allow_none=False)
        if self.order is not None:
            object.__setattr__(self, "order", tuple(int(i) for i in self.order))

    # resolved values -----------------------------------------------------------
    @property
    def lam(self) -> float:
        """The buffer ``lambda``, metres."""
        if self.buffer_m is not None:
            return float(self.buffer_m)
        return float(self.footprint_radius_m + self.clearance_margin_m)

    @property
    def half_step_min(self) -> float:
        return self.lam if self.half_step_min_m is None else float(self.half_step_min_m)

    @property
    def flat_shift(self) -> float:
        return self.lam if self.flat_shift_m is None else float(self.flat_shift_m)

    @property
    def flat_radius(self) -> float:
        return math.inf if self.flat_radius_m is None else float(self.flat_radius_m)

    @property
    def probe(self) -> float:
        if self.probe_m is not None:
            return float(self.probe_m)
        return max(2.0 * self.resolution_m, self.lam)

    @property
    def merge(self) -> float:
        if self.merge_m is not None:
            return float(self.merge_m)
        return max(2.0 * self.resolution_m, 0.5 * self.lam)

    @property
    def separation(self) -> float:
        return 2.0 * self.lam if self.separation_m is None else float(self.separation_m)
