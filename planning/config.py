"""Configuration of the horizon planners (Algorithms 1 and 2) and the target finder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from perception import VisibilityConfig
from planning.edge_book import SHADOW_TOL_SIGMAS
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
        does not define the phrase further; we read it as: only while the observer is still
        approaching the horizon from afar, i.e. when ``x_{k+1/2}`` at least halves the range
        to the occluding point: ``r1 > max(half_step_min_m, rho(theta_e) / 2)``. Otherwise
        the move to ``x_{k+1}`` is one APPROACH of length ``r1 + r2``. Why: the paper
        motivates ``x_{k+1/2}`` by homogeneous coverage (the observer kept at a uniform
        distance from the boundary gives the same level of detail everywhere); the arc per
        bin on the occluder grows with the range, so the extra observation is worth a step
        when it at least doubles the sampling density at the horizon -- for a disc of radius
        ``1/kappa``, when ``rho(theta_e) > 2 tan(pi/3)/kappa``, twice the tangent length at
        the vertex of Claim C.2's triangle. Closer than that, the single move goes along the
        same ray through ``x_{k+1/2}`` to the same ``x_{k+1}``. With ``r1 = 0`` the half step
        of Algorithm 1 as written is ``x_k`` itself, a wasted observation. ``False``
        inserts it always (a zero-length HALF_STEP when ``r1 = 0``), as Algorithm 1 is written.
        With the default ``half_step_min_m = flat_shift_m = lambda``, the small shift of a
        ``kappa = 0`` horizon is not an approach either: it becomes part of the single move.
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
        curvature is 0 (a polygon corner), metres (default ``3 lambda``; ``inf`` gives the
        paper's literal ``r2 = rho(Theta) - r1``).
    max_approaches : int
        How often the same horizon may be gone past (see ``edge_book``).
    skip_grazing_edges : bool
        Ignore edges that :func:`planning.edge_book.is_grazing` calls a flat surface seen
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
        default :data:`planning.edge_book.SHADOW_TOL_SIGMAS`); 0 keeps ``shadow_tol_m``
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
        Passed to ``perception.visibility``.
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
        return 3.0 * self.lam if self.flat_radius_m is None else float(self.flat_radius_m)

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
