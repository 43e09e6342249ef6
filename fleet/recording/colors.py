"""Colours of the recording: per-robot hues, a range colour ramp, map and horizon codes."""

from __future__ import annotations

import numpy as np

from worlds import palette

#: One hue per robot, cycled (RGB, uint8): :mod:`worlds.palette`, as in every other output.
ROBOT_COLORS = np.array([palette.robot_rgb(k) for k in range(len(palette.ROBOT_HEX))],
                        dtype=np.uint8)

EXPLORED = np.array([120, 120, 120], dtype=np.uint8)
UNEXPLORED = np.array([255, 64, 160], dtype=np.uint8)
OBSTACLE = np.array([40, 40, 40], dtype=np.uint8)
DOMAIN = np.array([90, 90, 90], dtype=np.uint8)
TARGET = np.array([230, 30, 30], dtype=np.uint8)

# Anchors of the range ramp: near = dark blue, through cyan, yellow, to far = dark red.
_RAMP = np.array(
    [
        [48, 18, 59],
        [70, 131, 248],
        [27, 229, 181],
        [163, 253, 60],
        [250, 186, 57],
        [228, 70, 10],
        [122, 4, 3],
    ],
    dtype=float,
)


def robot_color(robot: int) -> np.ndarray:
    """``(3,)`` uint8 colour of a robot."""
    return ROBOT_COLORS[int(robot) % len(ROBOT_COLORS)]


def range_colors(ranges: np.ndarray, max_range_m: float) -> np.ndarray:
    """Colours for ranges on a near-to-far ramp.

    Parameters
    ----------
    ranges : (n,) float64, metres
        Ranges to colour; values beyond ``max_range_m`` (and inf) take the far colour.
    max_range_m : float
        Range of the far end of the ramp; a non-finite value uses the largest finite range.

    Returns
    -------
    (n, 3) uint8
    """
    r = np.asarray(ranges, dtype=float).reshape(-1)
    top = float(max_range_m)
    if not np.isfinite(top) or top <= 0:
        finite = r[np.isfinite(r)]
        top = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    u = np.clip(np.where(np.isfinite(r), r, top) / top, 0.0, 1.0) * (len(_RAMP) - 1)
    lo = np.minimum(np.floor(u).astype(int), len(_RAMP) - 2)
    frac = (u - lo)[:, None]
    rgb = _RAMP[lo] * (1.0 - frac) + _RAMP[lo + 1] * frac
    return np.round(rgb).astype(np.uint8)
