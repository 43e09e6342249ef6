"""Visibility of point clouds: scans to visibility function, TV, ENO, curvature, horizons.

Pure numpy/scipy: no I/O, no project imports, never any ground truth.
"""

from perception.scan import Scan, wrap_angle

__all__ = ["Scan", "wrap_angle"]
