"""Visibility dynamics (Appendix B): predictions against exact scans after small motions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import (
    Scan,
    compensate_scan,
    horizon_point_velocity,
    predict_horizons,
    predict_rho,
    rho_rate,
    track_horizons,
    visibility,
)
from tests.perception.scenes import Circle, Wall, cast, make_scan

R, C = 0.3, np.array([0.6, 0.1])
SHAPES = [Circle(tuple(C), R)]
DIRECTION = np.array([0.3, 0.8]) / np.hypot(0.3, 0.8)
STEPS = [0.02, 0.01, 0.005, 0.0025]


def tangent_points(x):
    """The two exact horizon points of the disc seen from ``x``: (lower, upper)."""
    d = C - x
    L = np.hypot(*d)
    phi = math.atan2(d[1], d[0])
    a = math.asin(R / L)
    t = math.sqrt(L * L - R * R)
    return [x + t * np.array([math.cos(phi + s * a), math.sin(phi + s * a)]) for s in (-1, 1)]


def observed_orders(errors):
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def test_rho_prediction_error_shrinks_as_the_square_of_the_step():
    vis = visibility(make_scan(SHAPES, (0.0, 0.0), 1080, max_range=5.0))
    alpha = math.asin(R / np.hypot(*C))
    centre = math.atan2(C[1], C[0])
    theta = centre + np.linspace(-0.6, 0.6, 41) * alpha
    errors, printed_errors = [], []
    for h in STEPS:
        d = DIRECTION * h
        exact = cast(SHAPES, d, theta)
        errors.append(np.max(np.abs(predict_rho(vis, theta, d) - exact)))
        # Eq. 27 as printed, for comparison: it is not a first-order prediction.
        r, r1, _ = vis.rho_derivatives(theta)
        printed = -r1 / r * (d[0] * (np.sin(theta) + np.cos(theta)) + d[1] * (np.sin(theta) - np.cos(theta)))
        printed_errors.append(np.max(np.abs(r + printed - exact)))
    assert observed_orders(errors).min() > 1.7, errors
    assert observed_orders(printed_errors).max() < 1.3, printed_errors
    assert errors[-1] < 0.1 * printed_errors[-1]


def test_rho_rate_matches_a_finite_difference_of_exact_scans():
    vis = visibility(make_scan(SHAPES, (0.0, 0.0), 1080, max_range=5.0))
    theta = np.array([0.0, 0.1, 0.25])
    v = np.array([-0.4, 0.2])
    h = 1e-5
    fd = (cast(SHAPES, v * h, theta) - cast(SHAPES, -v * h, theta)) / (2 * h)
    np.testing.assert_allclose(rho_rate(vis, theta, v), fd, atol=1e-5)
    # No surface, no rate.
    assert rho_rate(vis, np.array([math.pi - 0.1]), v)[0] == 0.0


def test_horizon_motion_eq30_is_second_order_accurate():
    x0 = np.zeros(2)
    e_lo, e_hi = tangent_points(x0)
    errors = []
    for h in STEPS:
        d = DIRECTION * h
        n_lo, n_hi = tangent_points(x0 + d)
        p_lo = e_lo + horizon_point_velocity(e_lo, x0, d, 1.0 / R, side=+1)
        p_hi = e_hi + horizon_point_velocity(e_hi, x0, d, 1.0 / R, side=-1)
        errors.append(max(np.hypot(*(p_lo - n_lo)), np.hypot(*(p_hi - n_hi))))
    assert observed_orders(errors).min() > 1.7, errors
    # A flat occluder: the velocity formula is singular and returns zero (corner horizon).
    np.testing.assert_array_equal(horizon_point_velocity(e_lo, x0, DIRECTION, 0.0, 1), [0.0, 0.0])


def test_detected_horizons_move_as_predicted_and_are_tracked():
    x0 = np.zeros(2)
    d = DIRECTION * 0.02
    before = visibility(make_scan(SHAPES, tuple(x0), 1080, max_range=5.0))
    after = visibility(make_scan(SHAPES, tuple(x0 + d), 1080, max_range=5.0))
    exact_before = tangent_points(x0)
    exact_after = tangent_points(x0 + d)
    pred = predict_horizons(before, d)
    for k, h in enumerate(before.horizons):
        j = int(np.argmin([np.hypot(*(h.near - e)) for e in exact_before]))
        moved = exact_after[j] - exact_before[j]
        assert np.hypot(*((pred[k] - h.near) - moved)) < 0.1 * np.hypot(*moved)
    # The detected near points sit on the last sample before the tangent, whose spacing
    # there is a few centimetres (Appendix A): the tolerance is of that size.
    pairs = track_horizons(before, after, tolerance_m=0.03)
    assert len(pairs) == 2
    for i, j in pairs:
        assert before.horizons[i].side == after.horizons[j].side


def test_motion_compensation_recovers_the_scan_from_the_start_pose():
    shapes = [Circle((1.0, 0.3), 0.3), Wall((-2.0, -1.0), (2.0, -1.0)), Wall((2.0, -1.0), (2.0, 2.0))]
    n = 720
    sweep = 0.1
    v = np.array([0.5, 0.2])
    w = 0.8
    pose = np.array([0.0, 0.2, 0.3])
    dt = np.arange(n) * sweep / n
    sensor = -np.pi + (np.arange(n) + 0.5) * 2 * np.pi / n
    ranges = np.empty(n)
    for k in range(n):
        o = pose[:2] + v * dt[k]
        ranges[k] = cast(shapes, o, np.array([sensor[k] + pose[2] + w * dt[k]]))[0]
    moving = Scan(angles=sensor, ranges=ranges, pose=pose, max_range_m=10.0)
    fixed = compensate_scan(moving, v, w, dt)
    hit = np.isfinite(fixed.ranges)
    exact = cast(shapes, pose[:2], fixed.world_angles()[hit])
    np.testing.assert_allclose(fixed.ranges[hit], exact, atol=1e-9)
    # Without compensation the ranges are off by up to |v| * sweep.
    raw = cast(shapes, pose[:2], moving.world_angles())
    both = np.isfinite(raw) & np.isfinite(ranges)
    assert np.max(np.abs(raw[both] - ranges[both])) > 0.02
    with pytest.raises(ValueError, match="beam_dt_s"):
        compensate_scan(moving, v, w, dt[:-1])
