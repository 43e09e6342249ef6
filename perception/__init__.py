"""Visibility of point clouds: scans to visibility function, TV, ENO, curvature, horizons.

Pure numpy/scipy (with numba kernels): no I/O, no project imports, never any ground truth.
"""

from perception.boundary import boundary_points, visible_boundaries
from perception.config import TV_WEIGHT_PER_SIGMA, VisibilityConfig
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
