"""Configuration of the scan-to-visibility pipeline.

One frozen dataclass, :class:`VisibilityConfig`, holds every knob of Section 2 of the
paper: the polar grid (eq. 2), the edge threshold of eq. 4, the ENO order of Section 2.2,
and the total-variation weight of Section 2.3 with the rule that ties it to the sensor
noise; and the two estimators that replace the paper's where the range noise would
otherwise decide the result: :class:`CurvatureMethod` and :class:`EdgeTest`. The paper's
own path stays one switch away, :meth:`VisibilityConfig.paper`.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

#: The weight rule: ``tv_weight = TV_WEIGHT_PER_SIGMA * sigma`` with the sensor's range
#: noise ``sigma = noise_sigma_m + noise_sigma_rel * (mean binned range)``, the mean over
#: the bins with a return.
#:
#: Why 1.5: the ROF minimiser of pure noise is the taut string through a tube of radius
#: ``lambda`` around the running sum of the noise. That running sum is a random walk with
#: steps ``sigma``, which leaves a tube of half-width ``lambda`` after about
#: ``(2 lambda / sigma)**2`` samples, so plateaus are about 9 samples long and the noise
#: standard deviation falls about three-fold, while the staircase bias on a smoothly
#: curving surface (slope ``rho_theta * dtheta`` per sample) stays small for plateaus of a
#: few degrees.
TV_WEIGHT_PER_SIGMA = 1.5


class CurvatureMethod(enum.Enum):
    """How the curvature of the originators and of the horizons is estimated."""

    #: Local circle fits to the originators over a window sized from the noise model,
    #: chosen among overlapping windows by their fit (:mod:`perception.arcfit`). Default.
    ARC_FIT = "arc_fit"
    #: The paper's: eq. 28 from the ENO derivatives of the TV-denoised ranges, the median
    #: over a few samples next to a horizon (:mod:`perception.curvature`, Section 2.2).
    ENO = "eno"


class EdgeTest(enum.Enum):
    """Which edges of eq. 4 count."""

    #: Eq. 4 on the denoised ranges, then each edge between two surfaces confirmed
    #: against the raw ranges and the noise model: a significant jump or a slope steeper
    #: than eq. 4's (:func:`perception.edges.confirm_edges_into`). Default; without noise
    #: it is eq. 4 exactly.
    CONFIRMED = "confirmed"
    #: The paper's: eq. 4 on the denoised ranges alone.
    EQ4 = "eq4"


@dataclass(frozen=True)
class VisibilityConfig:
    """Knobs of :func:`perception.visibility`.

    Parameters
    ----------
    n_bins : int
        Number of uniform polar bins over ``[-pi, pi)`` (world frame); the bin width is
        ``delta_theta = 2 pi / n_bins``. Default 720 (0.5 degree).
    eno_order : int
        Order ``p`` of the ENO interpolant, 1..4 (Section 2.2; Harten et al. 1987).
    edge_threshold : float or None
        Threshold on the edge detector ``g`` of eq. 4: an edge lies between bins ``i`` and
        ``i + 1`` when ``g < edge_threshold``. ``None`` means the paper's choice, the bin
        width ``delta_theta``.
    edge_length_scale_m : float
        Length unit of eq. 4, metres: ranges are divided by it before the slope test
        (see :mod:`perception.edges`). 1 m by default; a paper world scaled by ``scale``
        metres per unit reproduces the paper's edges with ``edge_length_scale_m =
        scale``.
    tv_weight : float or None
        ROF weight ``lambda`` (metres). ``None`` applies the rule
        ``lambda = TV_WEIGHT_PER_SIGMA * sigma`` with ``sigma = noise_sigma_m +
        noise_sigma_rel * mean binned range`` (see the module constant).
        ``0`` disables denoising.
    noise_sigma_m : float
        Standard deviation of the range noise of the sensor, metres (0 = noiseless).
    noise_sigma_rel : float
        Part of the noise standard deviation proportional to range (per metre), as real
        LIDARs specify it; the weight rule uses the mean range over the bins with a
        return (one ROF weight per scan).
    dropout_fill_bins : int
        Runs of at most this many no-return bins with a surface on both sides are taken
        as dropped returns (a real LIDAR loses a beam now and then, e.g. on dark or
        glancing surfaces) and filled like bins without a beam; 0 turns it off. A gap
        that narrow (0.5 degrees is 4 cm at 5 m) cannot be passed through anyway.
    unbounded_range_m : float
        The range ``M`` used for no-return bins when the scan itself has no finite
        maximum range (an ideal sensor), metres.
    max_beam_gap_rad : float or None
        Angular gap between consecutive beams above which the bins in between count as
        outside the field of view. ``None`` means ``max(2 delta_theta, 3 * 2 pi / n)``
        for an ``n``-beam scan. Bins without a beam inside a smaller gap are filled from
        their neighbours (see :mod:`perception.binning`).
    curvature_method : CurvatureMethod
        The curvature estimator (default the paper's :attr:`CurvatureMethod.ENO`; the
        noise-robust circle fits :attr:`CurvatureMethod.ARC_FIT` with :meth:`robust`). The
        paper's stays the default while the planner's test of a horizon's hidden side
        leans on its curvature (a polygon corner read as flat, kappa = 0, made the
        ``fig7`` runs with the ``rplidar`` noise end "unreachable" at full coverage).
    curvature_noise_per_m : float
        Arc fits: the standard deviation of the curvature (1/m) the fit windows are sized
        for from the noise model (the scale rule of :mod:`perception.arcfit`). Smaller
        means longer windows: less noise, more bias where the curvature varies.
    curvature_min_nodes : int
        Arc fits: the shortest window, in originators (>= 3; a noise-free scan uses it).
    edge_test : EdgeTest
        Which edges of eq. 4 count (default the paper's :attr:`EdgeTest.EQ4`; those
        confirmed against the raw ranges and the noise, :attr:`EdgeTest.CONFIRMED`, with
        :meth:`robust`).
    edge_confirm_nodes : int
        Confirmed edges: originators per side in the line fits that measure a jump.
    edge_confirm_sigmas : float
        Confirmed edges: how many standard deviations of the measured jump (under the
        noise model) make it significant.
    horizon_curvature_nodes : int
        ENO curvature: how many samples of the near piece next to an edge enter the
        (median) curvature estimate of a horizon.
    horizon_curvature_skip : int
        ENO curvature: how many samples nearest the edge that estimate skips (grazing
        view, one-sided stencils; see :mod:`perception.horizons`).
    eno_bias : float
        Bias towards centred stencils in the ENO choice (>= 1; 1 is the classical rule of
        Harten et al.). When the stencil is lopsided, the side that re-centres it is taken
        unless its divided difference is more than ``eno_bias`` times larger in magnitude
        (the biased ENO of Shu 1990). Jumps give divided differences larger by factors of
        order ``1/delta_theta**k``, so a moderate bias keeps the non-oscillatory choice
        while the centred stencils have smaller error constants; on a circle seen from
        outside it shrinks the curvature error near the horizons about 2.5-fold at
        ``p = 3``. Stencils never cross a detected edge in any case.
    """

    n_bins: int = 720
    eno_order: int = 3
    edge_threshold: float | None = None
    edge_length_scale_m: float = 1.0
    tv_weight: float | None = None
    noise_sigma_m: float = 0.0
    noise_sigma_rel: float = 0.0
    dropout_fill_bins: int = 1
    unbounded_range_m: float = 100.0
    max_beam_gap_rad: float | None = None
    curvature_method: CurvatureMethod = CurvatureMethod.ENO
    curvature_noise_per_m: float = 0.07
    curvature_min_nodes: int = 5
    edge_test: EdgeTest = EdgeTest.EQ4
    edge_confirm_nodes: int = 8
    edge_confirm_sigmas: float = 3.0
    horizon_curvature_nodes: int = 5
    horizon_curvature_skip: int = 3
    eno_bias: float = 2.0

    def __post_init__(self) -> None:
        for name, kind in (("curvature_method", CurvatureMethod), ("edge_test", EdgeTest)):
            value = getattr(self, name)
            if not isinstance(value, kind):
                try:
                    object.__setattr__(self, name, kind(value))
                except ValueError:
                    known = ", ".join(repr(k.value) for k in kind)
                    raise ValueError(f"VisibilityConfig.{name} must be one of {known}, got {value!r}") from None
        if not (math.isfinite(self.curvature_noise_per_m) and self.curvature_noise_per_m > 0):
            raise ValueError(
                f"VisibilityConfig.curvature_noise_per_m must be finite and > 0, got {self.curvature_noise_per_m!r}"
            )
        for name, least in (("curvature_min_nodes", 3), ("edge_confirm_nodes", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"VisibilityConfig.{name} must be an int >= {least}, got {value!r}")
        if not (math.isfinite(self.edge_confirm_sigmas) and self.edge_confirm_sigmas > 0):
            raise ValueError(
                f"VisibilityConfig.edge_confirm_sigmas must be finite and > 0, got {self.edge_confirm_sigmas!r}"
            )
        if isinstance(self.n_bins, bool) or not isinstance(self.n_bins, int) or self.n_bins < 8:
            raise ValueError(f"VisibilityConfig.n_bins must be an int >= 8, got {self.n_bins!r}")
        if isinstance(self.eno_order, bool) or self.eno_order not in (1, 2, 3, 4):
            raise ValueError(f"VisibilityConfig.eno_order must be 1..4, got {self.eno_order!r}")
        if self.edge_threshold is not None and not (0.0 < self.edge_threshold < 1.0):
            raise ValueError(
                f"VisibilityConfig.edge_threshold must lie in (0, 1), got {self.edge_threshold!r}"
            )
        if not (math.isfinite(self.edge_length_scale_m) and self.edge_length_scale_m > 0):
            raise ValueError(
                f"VisibilityConfig.edge_length_scale_m must be finite and > 0, got {self.edge_length_scale_m!r}"
            )
        if self.tv_weight is not None and not (math.isfinite(self.tv_weight) and self.tv_weight >= 0):
            raise ValueError(f"VisibilityConfig.tv_weight must be finite and >= 0, got {self.tv_weight!r}")
        if not (math.isfinite(self.noise_sigma_m) and self.noise_sigma_m >= 0):
            raise ValueError(
                f"VisibilityConfig.noise_sigma_m must be finite and >= 0, got {self.noise_sigma_m!r}"
            )
        if not (math.isfinite(self.noise_sigma_rel) and self.noise_sigma_rel >= 0):
            raise ValueError(
                f"VisibilityConfig.noise_sigma_rel must be finite and >= 0, got {self.noise_sigma_rel!r}"
            )
        if (
            isinstance(self.dropout_fill_bins, bool)
            or not isinstance(self.dropout_fill_bins, int)
            or self.dropout_fill_bins < 0
        ):
            raise ValueError(
                f"VisibilityConfig.dropout_fill_bins must be an int >= 0, got {self.dropout_fill_bins!r}"
            )
        if not (math.isfinite(self.unbounded_range_m) and self.unbounded_range_m > 0):
            raise ValueError(
                f"VisibilityConfig.unbounded_range_m must be finite and > 0, got {self.unbounded_range_m!r}"
            )
        if self.max_beam_gap_rad is not None and not (0 < self.max_beam_gap_rad <= 2 * math.pi):
            raise ValueError(
                f"VisibilityConfig.max_beam_gap_rad must lie in (0, 2 pi], got {self.max_beam_gap_rad!r}"
            )
        if not (math.isfinite(self.eno_bias) and self.eno_bias >= 1.0):
            raise ValueError(f"VisibilityConfig.eno_bias must be finite and >= 1, got {self.eno_bias!r}")
        if (
            isinstance(self.horizon_curvature_skip, bool)
            or not isinstance(self.horizon_curvature_skip, int)
            or self.horizon_curvature_skip < 0
        ):
            raise ValueError(
                "VisibilityConfig.horizon_curvature_skip must be an int >= 0, "
                f"got {self.horizon_curvature_skip!r}"
            )
        if (
            isinstance(self.horizon_curvature_nodes, bool)
            or not isinstance(self.horizon_curvature_nodes, int)
            or self.horizon_curvature_nodes < 1
        ):
            raise ValueError(
                "VisibilityConfig.horizon_curvature_nodes must be an int >= 1, "
                f"got {self.horizon_curvature_nodes!r}"
            )

    @classmethod
    def paper(cls, **kwargs: object) -> VisibilityConfig:
        """The paper's method, the reference: eq. 4 on the TV-denoised ranges and eq. 28 on
        their ENO derivatives (:attr:`EdgeTest.EQ4`, :attr:`CurvatureMethod.ENO`); other
        fields from ``kwargs``."""
        kwargs.setdefault("edge_test", EdgeTest.EQ4)
        kwargs.setdefault("curvature_method", CurvatureMethod.ENO)
        return cls(**kwargs)  # type: ignore[arg-type]

    @classmethod
    def robust(cls, **kwargs: object) -> VisibilityConfig:
        """The estimators that hold up under range noise: curvature by circle fits at the
        noise's scale (:mod:`perception.arcfit`) and the edges of eq. 4 confirmed against
        the raw ranges and the noise (:attr:`CurvatureMethod.ARC_FIT`,
        :attr:`EdgeTest.CONFIRMED`); other fields from ``kwargs``."""
        kwargs.setdefault("edge_test", EdgeTest.CONFIRMED)
        kwargs.setdefault("curvature_method", CurvatureMethod.ARC_FIT)
        return cls(**kwargs)  # type: ignore[arg-type]

    @classmethod
    def from_bin_width(cls, bin_width_rad: float, **kwargs: object) -> VisibilityConfig:
        """A config whose ``n_bins`` is ``round(2 pi / bin_width_rad)``."""
        if not (math.isfinite(bin_width_rad) and 0 < bin_width_rad <= math.pi / 4):
            raise ValueError(f"bin_width_rad must lie in (0, pi/4], got {bin_width_rad!r}")
        return cls(n_bins=int(round(2 * math.pi / bin_width_rad)), **kwargs)  # type: ignore[arg-type]

    @property
    def bin_width_rad(self) -> float:
        """``delta_theta``, radians."""
        return 2.0 * math.pi / self.n_bins

    def resolved_edge_threshold(self) -> float:
        """The threshold on ``g`` of eq. 4 actually used."""
        return self.bin_width_rad if self.edge_threshold is None else float(self.edge_threshold)

    def resolved_tv_weight(self, typical_range_m: float = 0.0) -> float:
        """The ROF weight ``lambda`` actually used, metres, for a scan whose mean binned
        range is ``typical_range_m``."""
        if self.tv_weight is not None:
            return float(self.tv_weight)
        return TV_WEIGHT_PER_SIGMA * (self.noise_sigma_m + self.noise_sigma_rel * typical_range_m)

    @cached_property
    def kernel_params(self) -> np.ndarray:
        """The config's part of the arguments of ``perception.pipeline.pipeline_kernel``,
        resolved once per config: a read-only ``(18,) float64`` array ``n_bins,
        dropout_fill_bins, tv_fixed, tv_per_sigma, sigma0, sigma_rel, threshold,
        length_scale, order, bias, n_curv, n_skip, arc_fit, kappa_sigma, n_min_fit,
        confirm, n_confirm, z_confirm`` (``tv_fixed = -1`` selects the weight rule;
        ``arc_fit`` and ``confirm`` are 1 for :meth:`robust`'s methods, 0 for the paper's; the
        integers are exact in float64)."""
        out = np.array(
            [
                self.n_bins,
                self.dropout_fill_bins,
                -1.0 if self.tv_weight is None else float(self.tv_weight),
                TV_WEIGHT_PER_SIGMA,
                self.noise_sigma_m,
                self.noise_sigma_rel,
                self.resolved_edge_threshold(),
                self.edge_length_scale_m,
                self.eno_order,
                self.eno_bias,
                self.horizon_curvature_nodes,
                self.horizon_curvature_skip,
                1.0 if self.curvature_method is CurvatureMethod.ARC_FIT else 0.0,
                self.curvature_noise_per_m,
                self.curvature_min_nodes,
                1.0 if self.edge_test is EdgeTest.CONFIRMED else 0.0,
                self.edge_confirm_nodes,
                self.edge_confirm_sigmas,
            ],
            dtype=np.float64,
        )
        out.setflags(write=False)
        return out

    @cached_property
    def points_kernel_params(self) -> np.ndarray:
        """:attr:`kernel_params` for a point cloud, which has no dropouts to fill."""
        out = self.kernel_params.copy()
        out[1] = 0.0
        out.setflags(write=False)
        return out

    @cached_property
    def _beam_gaps(self) -> dict[int, float]:
        return {}

    def resolved_max_beam_gap(self, n_beams: int) -> float:
        """The field-of-view gap limit for an ``n_beams`` scan, radians (remembered per
        beam count)."""
        gaps = self._beam_gaps
        gap = gaps.get(n_beams)
        if gap is None:
            if self.max_beam_gap_rad is not None:
                gap = float(self.max_beam_gap_rad)
            else:
                gap = max(2.0 * self.bin_width_rad, 3.0 * 2.0 * math.pi / max(n_beams, 1))
            gaps[n_beams] = gap
        return gap
