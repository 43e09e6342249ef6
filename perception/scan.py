"""The planar range scan: what a 2-D LIDAR (real or simulated) reports at one instant.

================  ===================  =========================================================
field             shape, dtype         meaning and units
================  ===================  =========================================================
``angles``        (n,) float64         beam directions in the *sensor* frame, radians,
                                       counter-clockwise from the sensor's +x axis
``ranges``        (n,) float64         measured range, metres; ``inf`` where no return
``pose``          (3,) float64         sensor pose in the world frame at scan time:
                                       ``x`` m, ``y`` m, ``yaw`` rad (ENU, CCW from +x)
``t_s``           float                sim time of the scan, seconds
``max_range_m``   float                the sensor's maximum range, metres
``min_range_m``   float                the sensor's minimum range, metres
================  ===================  =========================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np


def _check_array(name: str, value: np.ndarray, n: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"Scan.{name} must be 1-D, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"Scan.{name} has {arr.shape[0]} entries but angles has {n}")
    return arr


@numba.njit(cache=True)
def _first_bad(angles, ranges, pose):
    """``(code, index)`` of the first value that breaks a scan's rules, ``(0, -1)`` if none:
    code 1 a non-finite angle, 2 a NaN range, 3 a negative range (only when no range is
    NaN), 4 a non-finite pose entry. One compiled pass where numpy takes one a test."""
    for i in range(angles.shape[0]):
        if not np.isfinite(angles[i]):
            return 1, i
    negative = -1
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if not r >= 0.0:  # NaN too
            if r != r:
                return 2, i
            if negative < 0:
                negative = i
    if negative >= 0:
        return 3, negative
    for i in range(pose.shape[0]):
        if not np.isfinite(pose[i]):
            return 4, i
    return 0, -1


@dataclass(frozen=True, eq=False)
class Scan:
    """A validated planar scan; see the module docstring for the field table.

    Raises
    ------
    ValueError
        When an array is not 1-D, the lengths differ, an angle is not finite, a range is
        NaN or negative, or a pose entry is not finite. The message names the array and
        the first bad index.
    """

    angles: np.ndarray
    ranges: np.ndarray
    pose: np.ndarray
    t_s: float = 0.0
    max_range_m: float = math.inf
    min_range_m: float = 0.0

    def __post_init__(self) -> None:
        angles = _check_array("angles", self.angles)
        ranges = _check_array("ranges", self.ranges, angles.shape[0])
        pose = np.asarray(self.pose, dtype=float)
        if pose.shape != (3,):
            raise ValueError(f"Scan.pose must have shape (3,), got {pose.shape}")
        code, bad = _first_bad(angles, ranges, pose)
        if code == 1:
            raise ValueError(f"Scan.angles[{bad}] is {float(angles[bad])!r}: angles must be finite")
        if code == 2:
            raise ValueError(f"Scan.ranges[{bad}] is NaN: use inf for no return")
        if code == 3:
            raise ValueError(f"Scan.ranges[{bad}] is {float(ranges[bad])!r}: ranges must be >= 0")
        if code == 4:
            raise ValueError(f"Scan.pose[{bad}] is {float(pose[bad])!r}: the pose must be finite")
        if not (self.max_range_m > 0) or math.isnan(self.max_range_m):
            raise ValueError(f"Scan.max_range_m must be > 0, got {self.max_range_m!r}")
        if not math.isfinite(self.t_s):
            raise ValueError(f"Scan.t_s must be finite, got {self.t_s!r}")
        for name, arr in (("angles", angles), ("ranges", ranges), ("pose", pose)):
            arr = arr.copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_beams(self) -> int:
        return int(self.angles.shape[0])

    @property
    def origin(self) -> np.ndarray:
        """``(2,)`` sensor position in the world frame, metres."""
        return self.pose[:2].copy()

    @property
    def hit(self) -> np.ndarray:
        """``(n,)`` bool: the beam returned a finite range."""
        return np.isfinite(self.ranges)

    def world_angles(self) -> np.ndarray:
        """``(n,)`` beam directions in the world frame, wrapped to ``[-pi, pi)``."""
        return wrap_angle(self.angles + self.pose[2])

    def points(self) -> np.ndarray:
        """``(k, 2)`` world-frame hit points (metres) of the beams that returned."""
        a = self.world_angles()[self.hit]
        r = self.ranges[self.hit]
        return self.pose[:2] + np.column_stack((r * np.cos(a), r * np.sin(a)))


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Wrap radians to ``[-pi, pi)``; works elementwise on arrays.

    The floating-point remainder alone can round an angle just below ``-pi`` up to ``+pi``
    (``(a + pi) % 2 pi`` is then ``2 pi``); that case is folded back, so the upper end is
    always open.
    """
    w = (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi
    return np.where(w >= np.pi, w - 2.0 * np.pi, w)
