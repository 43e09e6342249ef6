"""The visibility function of one vantage point and the pipeline that builds it.

:func:`visibility` runs Section 2 of the paper on one scan: projection onto a uniform polar
grid with the minimum per bin (eq. 2, :mod:`perception.binning`), exact total-variation
denoising of the binned values (Section 2.3, :mod:`perception.tv`), edge detection
(eq. 4, :mod:`perception.edges`), ENO interpolation on each continuous piece (Section 2.2,
:mod:`perception.eno`), curvature (eq. 28, :mod:`perception.curvature`) and the horizons
(:mod:`perception.horizons`).

Empty and all-no-return scans (choice): a scan without any beam sees nothing (every bin
is outside the field of view, ``rho = 0``, :meth:`Visibility.xi` is negative everywhere
but at the origin); a scan whose beams all return nothing sees everything up to the
maximum range (every bin is no return, ``rho = M``). Neither has horizons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from perception.binning import DATA, NO_RETURN, OUT, bin_centres
from perception.config import TV_WEIGHT_PER_SIGMA, VisibilityConfig
from perception.curvature import obstacle_curvature_array
from perception.eno import eno_eval_kernel, outline_kernel
from perception.horizons import Horizon, horizons_from_table
from perception.pipeline import pipeline_kernel
from perception.scan import Scan


@dataclass(frozen=True, eq=False)
class Visibility:
    """The visibility function ``rho`` of one vantage point on an ``m``-bin polar grid.

    ==================  ==============  ====================================================
    attribute           shape, dtype    meaning and units
    ==================  ==============  ====================================================
    ``origin``          (2,) float64    the vantage point ``x0``, world metres
    ``theta``           (m,) float64    bin centres, world rad in ``[-pi, pi)``
    ``rho``             (m,) float64    binned minimum range (eq. 2), metres; ``M`` where
                                        no return, 0 outside the field of view
    ``has_data``        (m,) bool       the bin holds a surface value
    ``originators``     (m, 2) float64  the point that gave each bin its minimum (``P~``),
                                        world metres; NaN rows where none
    ``rho_tv``          (m,) float64    TV-denoised ``rho`` (equal to ``rho`` at weight 0)
    ``max_range_m``     float           ``M``: the range of no-return bins, metres
    ``horizons``        tuple           :class:`~perception.horizons.Horizon`, by bin
                                        (``originators`` and ``horizons`` are built on
                                        first access from arrays the pipeline computed)
    ``state``           (m,) int8       bin states (``perception.binning`` table)
    ``node_angle``      (m,) float64    world angle of each bin's originator, NaN if none
    ``edges``           (m,) bool       ``edges[i]``: an edge between bins ``i``, ``i+1``
    ``curvature``       (m,) float64    ENO curvature at each originator angle, 1/m,
                                        convex positive; NaN where no originator
    ``piece``           (m,) int64      continuous piece of each bin (ENO support), -1
                                        where no data
    ``tv_weight``       float           the ROF weight used, metres
    ``config``          VisibilityConfig
    ==================  ==============  ====================================================
    """

    origin: np.ndarray
    theta: np.ndarray
    rho: np.ndarray
    has_data: np.ndarray
    rho_tv: np.ndarray
    max_range_m: float
    state: np.ndarray
    node_angle: np.ndarray
    edges: np.ndarray
    curvature: np.ndarray
    piece: np.ndarray
    tv_weight: float
    config: VisibilityConfig
    _eno: tuple = field(repr=False)
    #: ``(k, 12)`` horizon table of ``perception.pipeline.pipeline_kernel``.
    _horizon_arrays: np.ndarray = field(repr=False)
    #: ``(rho_tv, state, node_angle)`` as private writable views for the kernels (one
    #: compiled signature; the public fields are read-only views of the same memory).
    _kernel_bins: tuple = field(repr=False, default=())

    def __post_init__(self) -> None:
        shape = self.theta.shape
        arrays = (self.rho, self.has_data, self.rho_tv, self.state, self.node_angle, self.edges,
                  self.curvature, self.piece)
        for k, arr in enumerate(arrays):
            if arr.shape != shape:
                name = ("rho", "has_data", "rho_tv", "state", "node_angle", "edges", "curvature", "piece")[k]
                raise ValueError(f"Visibility.{name} must have shape {shape}, got {arr.shape}")
            arr.flags.writeable = False
        self.origin.setflags(write=False)
        self.theta.setflags(write=False)
        if not self._kernel_bins:
            object.__setattr__(self, "_kernel_bins", (self.rho_tv, self.state, self.node_angle))

    # ------------------------------------------------------------------ derived views
    @cached_property
    def originators(self) -> np.ndarray:
        """``(m, 2)`` world points that gave each bin its minimum (``P~``), NaN rows where
        none (built on first access from ``node_angle`` and ``rho``)."""
        own = self.state == DATA
        out = np.full((self.n_bins, 2), np.nan)
        a = self.node_angle[own]
        r = self.rho[own]
        out[own, 0] = self.origin[0] + r * np.cos(a)
        out[own, 1] = self.origin[1] + r * np.sin(a)
        out.setflags(write=False)
        return out

    @cached_property
    def horizons(self) -> tuple[Horizon, ...]:
        """The horizons, one per detected edge, ordered by bin."""
        return horizons_from_table(self._horizon_arrays)

    @property
    def n_bins(self) -> int:
        return int(self.theta.shape[0])

    @property
    def bin_width_rad(self) -> float:
        return 2.0 * math.pi / self.n_bins

    @property
    def no_return(self) -> np.ndarray:
        """``(m,) bool``: bins in view with no return."""
        return self.state == NO_RETURN

    # ------------------------------------------------------------------ evaluation
    def _eval(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = _check_angles(theta)
        return eno_eval_kernel(t, *self._kernel_bins, *self._eno)

    def rho_at(self, theta: np.ndarray) -> np.ndarray:
        """ENO interpolant of ``rho_tv`` at world angles ``theta (k,)`` rad -> ``(k,)`` m.

        No-return bins give ``max_range_m``; bins outside the field of view give 0.
        """
        return self._eval(theta)[0]

    def rho_derivatives(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rho, rho_theta, rho_thetatheta)`` at ``theta (k,)``: m, m/rad, m/rad^2.

        Derivatives are 0 in bins without a surface.
        """
        return self._eval(theta)

    def curvature_at(self, theta: np.ndarray) -> np.ndarray:
        """Curvature (eq. 28, sign flipped to convex positive; 1/m) at ``theta (k,)``.

        0 in bins without a surface. See :mod:`perception.curvature` for the sign.
        """
        r, r1, r2 = self._eval(theta)
        return obstacle_curvature_array(r, r1, r2)

    def xi(self, points: np.ndarray) -> np.ndarray:
        """The visibility indicator of eq. 3 at world points ``(k, 2)`` -> ``(k,)`` metres.

        ``xi(y) = rho(angle(y - x0)) - |y - x0|`` with the ENO interpolant of ``rho_tv``:
        ``>= 0`` visible, ``< 0`` occluded (or outside the field of view). No-return bins
        count as visible up to ``max_range_m``.
        """
        pts = _check_points(points)
        dx = pts[:, 0] - self.origin[0]
        dy = pts[:, 1] - self.origin[1]
        return self.rho_at(np.arctan2(dy, dx)) - np.hypot(dx, dy)

    def polygon(self) -> np.ndarray:
        """``(k, 2)`` outline of the visible region, world metres, counter-clockwise.

        Two vertices per bin, at its boundary angles, at the ENO range of that bin (the
        no-return range ``M`` where no return, the origin outside the field of view);
        consecutive duplicates removed.
        """
        r = outline_kernel(*self._kernel_bins, *self._eno)
        m = self.n_bins
        d = 2.0 * math.pi / m
        lo = -math.pi + np.arange(m) * d
        ang = np.empty(2 * m)
        ang[0::2] = lo
        ang[1::2] = lo + d
        pts = self.origin + np.column_stack((r * np.cos(ang), r * np.sin(ang)))
        keep = np.ones(2 * m, bool)
        keep[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 1e-12, axis=1)
        pts = pts[keep]
        if len(pts) > 1 and np.all(np.abs(pts[0] - pts[-1]) <= 1e-12):
            pts = pts[:-1]
        return pts


def _check_angles(theta: np.ndarray) -> np.ndarray:
    t = np.ascontiguousarray(np.atleast_1d(np.asarray(theta, dtype=np.float64)))
    if t.ndim != 1:
        raise ValueError(f"theta must be 1-D, got shape {t.shape}")
    if not np.isfinite(t).all():
        bad = np.flatnonzero(~np.isfinite(t))
        raise ValueError(f"theta[{bad[0]}] is {float(t[bad[0]])!r}: angles must be finite")
    return t


def _check_points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (k, 2), got {pts.shape}")
    if not np.isfinite(pts).all():
        i, j = np.argwhere(~np.isfinite(pts))[0]
        raise ValueError(f"points[{i}, {j}] is {float(pts[i, j])!r}: points must be finite")
    return pts


def _effective_max_range(max_range_m: float, config: VisibilityConfig) -> float:
    return float(max_range_m) if math.isfinite(max_range_m) else config.unbounded_range_m


def visibility(scan: Scan, config: VisibilityConfig | None = None) -> Visibility:
    """The visibility function of ``scan`` (Section 2 of the paper).

    Parameters
    ----------
    scan : Scan
        One scan with its pose; ``inf`` ranges are no return.
    config : VisibilityConfig, optional
        Defaults to ``VisibilityConfig()``.

    Returns
    -------
    Visibility
    """
    if not isinstance(scan, Scan):
        raise TypeError(f"visibility() needs a perception.Scan, got {type(scan).__name__}")
    cfg = VisibilityConfig() if config is None else config
    m_range = scan.max_range_m
    if not math.isfinite(m_range):
        m_range = cfg.unbounded_range_m
    yaw = float(scan.pose[2])
    # A Scan holds validated, read-only, contiguous 1-D float64 arrays: the kernel takes
    # them as they are (the yaw is added to the angles inside it) and the origin is a
    # read-only view of the pose. Point clouds hand over read-only arrays too, so that
    # the kernel has one compiled signature for both.
    return _pipeline(
        scan.angles,
        scan.ranges,
        yaw,
        scan.pose[:2],
        float(m_range),
        cfg,
        cfg.resolved_max_beam_gap(scan.angles.shape[0]),
        fill_empty_as_free=False,
    )


def visibility_from_points(
    points: np.ndarray,
    origin: np.ndarray,
    *,
    max_range_m: float = math.inf,
    config: VisibilityConfig | None = None,
) -> Visibility:
    """The visibility function of a point cloud ``points (n, 2)`` from ``origin (2,)``.

    Unlike a scan, a point cloud has no beams: a bin with no point is free space up to
    ``max_range_m`` (no return), never outside the field of view.
    """
    cfg = VisibilityConfig() if config is None else config
    pts = _check_points(points) if np.asarray(points).size else np.zeros((0, 2))
    o = np.asarray(origin, dtype=np.float64)
    if o.shape != (2,):
        raise ValueError(f"origin must have shape (2,), got {o.shape}")
    bad = np.flatnonzero(~np.isfinite(o))
    if bad.size:
        raise ValueError(f"origin[{bad[0]}] is {float(o[bad[0]])!r}: the origin must be finite")
    if not (max_range_m > 0):
        raise ValueError(f"max_range_m must be > 0, got {max_range_m!r}")
    d = pts - o
    angles = np.ascontiguousarray(np.arctan2(d[:, 1], d[:, 0]))
    ranges = np.ascontiguousarray(np.hypot(d[:, 0], d[:, 1]))
    origin = o.copy()
    for arr in (angles, ranges, origin):
        arr.setflags(write=False)
    return _pipeline(
        angles,
        ranges,
        0.0,
        origin,
        _effective_max_range(max_range_m, cfg),
        cfg,
        -1.0,
        fill_empty_as_free=True,
    )


def _pipeline(
    angles: np.ndarray,
    ranges: np.ndarray,
    yaw: float,
    origin: np.ndarray,
    max_range: float,
    cfg: VisibilityConfig,
    max_gap: float,
    *,
    fill_empty_as_free: bool,
) -> Visibility:
    """Run the fused kernel on read-only ``angles (n,)`` (sensor frame, rad), ``ranges
    (n,)`` (m) and wrap its packed outputs in a :class:`Visibility`; ``origin (2,)`` is
    read-only."""
    m = cfg.n_bins
    params = cfg.points_kernel_params if fill_empty_as_free else cfg.kernel_params
    ox, oy = origin.tolist()
    floats, ints, flags, zc, hz, lam = pipeline_kernel(
        angles, ranges, yaw, ox, oy, max_range, max_gap, fill_empty_as_free, params
    )
    # Writable views for the kernels first, then the arrays go read-only; views taken
    # after that (the public fields) are read-only too.
    kernel_bins = (floats[2], flags[0], floats[1])
    floats.setflags(write=False)
    ints.setflags(write=False)
    flags.setflags(write=False)
    zc.setflags(write=False)
    bools = flags.view(np.bool_)
    # Every array comes from the kernel with shape (m,): the checks of __post_init__
    # cannot fail here, so the fields are set directly (the frozen dataclass's own
    # __init__ costs a round trip per field).
    vis = object.__new__(Visibility)
    vis.__dict__.update(
        origin=origin,
        theta=bin_centres(m),
        rho=floats[0],
        has_data=bools[2],
        rho_tv=floats[2],
        max_range_m=max_range,
        state=flags[0],
        node_angle=floats[1],
        edges=bools[1],
        curvature=floats[4],
        piece=ints[0],
        tv_weight=lam,
        config=cfg,
        _eno=(ints[1], ints[2], floats[3], zc[0], zc[1], ints[3]),
        _horizon_arrays=hz,
        _kernel_bins=kernel_bins,
    )
    return vis

