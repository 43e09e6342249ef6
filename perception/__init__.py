"""Visibility of point clouds: scans to visibility function, TV, ENO, curvature, horizons.

Pure numpy/scipy (with numba kernels): no I/O, no project imports, never any ground truth.
"""

from perception.config import TV_WEIGHT_PER_SIGMA, VisibilityConfig
from perception.horizons import Horizon
from perception.scan import Scan, wrap_angle
from perception.tv import rof_energy, total_variation, tv_denoise_1d
from perception.visibility import Visibility, visibility, visibility_from_points

__all__ = [
    "TV_WEIGHT_PER_SIGMA",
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
