"""The controller's safety check as one compiled loop (numba; the Python twin is ``.py_func``).

The check runs at every control instant of every driving tank (60 Hz each) over the returns
of the last scan near the robot, often a couple of hundred points; as a dozen numpy passes
it cost about 30 us per call, a fifth of the testbed's own loop time on the benchmark.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: Returns this far behind the front bumper (m) still count as ahead: a point touching the
#: bumper, read with a little noise, must not slip through.
BEHIND_BUMPER_M = 0.01


@numba.njit(cache=True)
def gap_ahead(xy: np.ndarray, x: float, y: float, yaw: float, half_length_m: float,
              half_lane_m: float, stop_m: float, reach_m: float) -> float:  # pragma: no cover - compiled
    """Distance (m) from the front bumper to the nearest return in the lane ahead, or inf.

    Parameters
    ----------
    xy : (k, 2) float64, metres
        Returns in the world frame.
    x, y, yaw : float
        Body pose, metres and radians.
    half_length_m : float
        Body centre to front bumper, metres.
    half_lane_m : float
        Half width of the lane checked, metres.
    stop_m : float
        Only returns closer to the bumper than this count, metres.
    reach_m : float
        Only returns less than this far ahead of the body centre count (the target's
        distance plus margins), metres.

    Returns
    -------
    float
        The smallest ``forward - half_length_m`` over returns with ``|lateral| <= half_lane_m``,
        ``-BEHIND_BUMPER_M < gap < stop_m`` and ``forward < reach_m``; ``inf`` if none.
    """
    cy, sy = math.cos(yaw), math.sin(yaw)
    best = math.inf
    for i in range(xy.shape[0]):
        dx = xy[i, 0] - x
        dy = xy[i, 1] - y
        fwd = dx * cy + dy * sy
        lat = -dx * sy + dy * cy
        gap = fwd - half_length_m
        if abs(lat) <= half_lane_m and gap > -BEHIND_BUMPER_M and gap < stop_m and fwd < reach_m:
            best = min(best, gap)
    return best
