"""The controller's safety check as compiled loops (numba; the Python twins are ``.py_func``).

At each scan the returns near the robot are kept in the world frame (:func:`near_returns`);
at every control instant of every driving tank (60 Hz each) the nearest of them in the lane
ahead is found (:func:`gap_ahead`), often over a couple of hundred points. As a dozen numpy
passes each, the two cost about 40 and 30 us per call, a fifth of the testbed's own loop
time on the benchmark.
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


@numba.njit(cache=True)
def near_returns(ranges: np.ndarray, angles: np.ndarray, x: float, y: float, yaw: float,
                 reach_m: float) -> np.ndarray:  # pragma: no cover - compiled
    """World-frame points of the returns within ``reach_m`` of the sensor.

    Parameters
    ----------
    ranges : (n,) float64, metres; inf = no return
    angles : (n,) float64, sensor-frame radians
    x, y, yaw : float
        Sensor pose at scan time, metres and radians.
    reach_m : float
        Largest range kept, metres.

    Returns
    -------
    (k, 2) float64, metres
        ``(x + r cos(yaw + a), y + r sin(yaw + a))`` for every beam with ``r <= reach_m``, in
        beam order.
    """
    k = 0
    for i in range(ranges.shape[0]):
        if ranges[i] <= reach_m:
            k += 1
    out = np.empty((k, 2))
    j = 0
    for i in range(ranges.shape[0]):
        r = ranges[i]
        if r <= reach_m:
            a = angles[i] + yaw
            out[j, 0] = x + r * math.cos(a)
            out[j, 1] = y + r * math.sin(a)
            j += 1
    return out
