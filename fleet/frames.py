"""Conversions between the project's ENU world frame and MAVLink's NED local frame.

===========  ===========================  ==========================================
quantity     ENU (inside the project)     NED (on the wire)
===========  ===========================  ==========================================
position     ``(x east, y north, z up)``  ``(x north, y east, z down)``
yaw          CCW from +x (east)           clockwise from north
angle of a   CCW in the sensor frame      clockwise in the body FRD frame
beam
===========  ===========================  ==========================================

``x_ned = y``, ``y_ned = x``, ``z_ned = -z``, ``yaw_ned = pi/2 - yaw``. Both maps are
involutions of the axes (swapping x and y twice is the identity), so the inverse has the
same form. Angles are wrapped to ``[-pi, pi)``.
"""

from __future__ import annotations

import numpy as np

from perception.scan import wrap_angle


def enu_to_ned(points: np.ndarray) -> np.ndarray:
    """ENU positions or velocities to NED.

    Parameters
    ----------
    points : (2,), (3,), (n, 2) or (n, 3) float64, metres (or m/s)

    Returns
    -------
    Same shape, float64: ``(y, x[, -z])``.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim not in (1, 2) or p.shape[-1] not in (2, 3):
        raise ValueError(f"enu_to_ned: points must have shape (2,), (3,), (n, 2) or (n, 3), got {p.shape}")
    out = p.copy()
    out[..., 0] = p[..., 1]
    out[..., 1] = p[..., 0]
    if p.shape[-1] == 3:
        out[..., 2] = -p[..., 2]
    return out


def ned_to_enu(points: np.ndarray) -> np.ndarray:
    """NED positions or velocities to ENU; same shapes as :func:`enu_to_ned`."""
    return enu_to_ned(points)


def yaw_enu_to_ned(yaw: np.ndarray | float) -> np.ndarray:
    """Yaw CCW from east (rad) to heading clockwise from north (rad), wrapped."""
    return wrap_angle(np.pi / 2.0 - np.asarray(yaw, dtype=float))


def yaw_ned_to_enu(yaw_ned: np.ndarray | float) -> np.ndarray:
    """Heading clockwise from north (rad) to yaw CCW from east (rad), wrapped."""
    return wrap_angle(np.pi / 2.0 - np.asarray(yaw_ned, dtype=float))


def body_to_world(offsets: np.ndarray, yaw: float) -> np.ndarray:
    """Rotate ``(n, 2)`` or ``(2,)`` ENU body-frame offsets (x forward, y left) by ``yaw``."""
    o = np.asarray(offsets, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    x = c * o[..., 0] - s * o[..., 1]
    y = s * o[..., 0] + c * o[..., 1]
    return np.stack((x, y), axis=-1)


def frd_offset_to_ned(forward: float, right: float, yaw_ned: float) -> tuple[float, float]:
    """A body offset (forward, right metres) to a NED offset (north, east metres).

    This is how ArduPilot Rover reads ``MAV_FRAME_BODY_NED`` / ``MAV_FRAME_BODY_OFFSET_NED``
    position targets: the x/y pair is rotated by the vehicle's heading.
    """
    c, s = np.cos(yaw_ned), np.sin(yaw_ned)
    return float(forward * c - right * s), float(forward * s + right * c)
