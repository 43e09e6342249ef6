"""Visibility of point clouds: scans to visibility function, TV, ENO, curvature, horizons.

Section 2 and Appendices A-B of Landa & Tsai. Pure numpy/scipy with numba kernels (each
tested against its plain-Python twin): no I/O, no project imports, never ground truth.

=====================  ================================================================
module                 what it holds
=====================  ================================================================
``scan``               the :class:`Scan` contract
``config``             :class:`VisibilityConfig` and the TV weight rule
``binning``            projection onto the polar grid, minimum per bin (eq. 1-2)
``tv``                 exact 1-D ROF denoising (linear-time dynamic programming, periodic too)
``edges``              the edge detector of eq. 4, and its check against the noise
``eno``                ENO interpolation on the continuous pieces (Section 2.2)
``curvature``          eq. 28 and its sign convention
``arcfit``             curvature by circle fits at the noise's scale (``VisibilityConfig.robust()``)
``circle_fit``         Taubin circle fits from a window's moments
``arc_horizons``       horizon curvature across the cuts of a grazing view
``horizons``           :class:`Horizon` and their extraction
``pipeline``           the per-scan pipeline fused into one compiled call
``visibility``         :class:`Visibility`, :func:`visibility`, :func:`visibility_from_points`
``levelset``           the distance-like level set ``phi`` on a grid, joint visibility (eq. 5-7)
``boundary``           visible obstacle boundaries as world polylines
``dynamics``           visibility and horizon motion under observer motion (eq. 22-30)
``kernel_cache``       keeps numba's cache of the kernels in step with their sources
=====================  ================================================================
"""

from pathlib import Path as _Path

from perception.kernel_cache import refresh as _refresh_kernel_cache

# Before any kernel is loaded from numba's cache: a kernel that calls kernels of other
# modules is not recompiled by numba when only those change (see kernel_cache).
_refresh_kernel_cache(_Path(__file__).resolve().parent)

from perception.boundary import boundary_points, visible_boundaries
from perception.config import TV_WEIGHT_PER_SIGMA, CurvatureMethod, EdgeTest, VisibilityConfig
from perception.dynamics import (
    angle_rate,
    compensate_scan,
    horizon_point_velocity,
    horizon_velocity,
    predict_horizons,
    predict_rho,
    rho_rate,
    track_horizons,
)
from perception.horizons import Horizon
from perception.levelset import (
    explored_mask,
    joint_phi,
    joint_visibility_phi,
    visibility_phi,
    visibility_xi,
    visible_mask,
)
from perception.scan import Scan, wrap_angle
from perception.tv import rof_energy, total_variation, tv_denoise_1d
from perception.visibility import Visibility, visibility, visibility_from_points

__all__ = [
    "TV_WEIGHT_PER_SIGMA",
    "CurvatureMethod",
    "EdgeTest",
    "angle_rate",
    "boundary_points",
    "compensate_scan",
    "explored_mask",
    "horizon_point_velocity",
    "horizon_velocity",
    "joint_phi",
    "joint_visibility_phi",
    "predict_horizons",
    "predict_rho",
    "rho_rate",
    "track_horizons",
    "visibility_phi",
    "visibility_xi",
    "visible_boundaries",
    "visible_mask",
    "Horizon",
    "Scan",
    "Visibility",
    "VisibilityConfig",
    "rof_energy",
    "total_variation",
    "tv_denoise_1d",
    "visibility",
    "visibility_from_points",
    "wrap_angle",
]
