"""The controller's compiled safety check against a plain numpy statement of the same rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.safety_kernel import BEHIND_BUMPER_M, gap_ahead, near_returns


def numpy_gap(xy, x, y, yaw, half_length, half_lane, stop, reach):
    d = xy - (x, y)
    fwd = d[:, 0] * math.cos(yaw) + d[:, 1] * math.sin(yaw)
    lat = -d[:, 0] * math.sin(yaw) + d[:, 1] * math.cos(yaw)
    gap = fwd - half_length
    ahead = (np.abs(lat) <= half_lane) & (gap > -BEHIND_BUMPER_M) & (gap < stop) & (fwd < reach)
    return float(gap[ahead].min()) if ahead.any() else math.inf


def test_compiled_check_matches_numpy_and_its_python_twin(rng):
    found = 0
    for _ in range(200):
        k = int(rng.integers(0, 300))
        x, y, yaw = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)
        xy = np.column_stack((x + rng.uniform(-0.6, 0.6, k), y + rng.uniform(-0.6, 0.6, k)))
        args = (xy, x, y, yaw, 0.15, 0.155, 0.12, rng.uniform(0.1, 2.0))
        ref = numpy_gap(*args)
        assert gap_ahead(*args) == pytest.approx(ref, abs=1e-12)
        assert gap_ahead.py_func(*args) == pytest.approx(ref, abs=1e-12)
        found += math.isfinite(ref)
    assert 50 < found < 200  # both outcomes exercised


def test_lane_edges_and_the_target_limit():
    # Body at the origin facing +y: the lane runs along +y, half width 0.2, bumper at 0.15.
    yaw = math.pi / 2
    pts = np.array([[0.19, 0.20], [-0.21, 0.18], [0.0, 0.15 - 0.005], [0.0, 0.15 - 0.02]])
    assert gap_ahead(pts[:1], 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 5.0) == pytest.approx(0.05)
    assert gap_ahead(pts[1:2], 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 5.0) == math.inf  # outside the lane
    assert gap_ahead(pts[2:3], 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 5.0) == pytest.approx(-0.005)
    assert gap_ahead(pts[3:], 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 5.0) == math.inf  # behind the bumper
    assert gap_ahead(pts[:1], 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 0.19) == math.inf  # beyond the target
    assert gap_ahead(np.empty((0, 2)), 0.0, 0.0, yaw, 0.15, 0.2, 0.12, 5.0) == math.inf


def test_near_returns_match_numpy_and_keep_beam_order(rng):
    n = 1080
    angles = -math.pi + np.arange(n) * (2 * math.pi / n)
    ranges = np.where(rng.random(n) < 0.2, np.inf, rng.uniform(0.15, 3.0, n))
    x, y, yaw, reach = 1.5, -2.0, 2.5, 0.7
    keep = ranges <= reach
    a = angles[keep] + yaw
    ref = np.column_stack((x + ranges[keep] * np.cos(a), y + ranges[keep] * np.sin(a)))
    for fn in (near_returns, near_returns.py_func):
        got = fn(ranges, angles, x, y, yaw, reach)
        assert got.shape == (int(keep.sum()), 2) and 50 < got.shape[0] < n
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)
    assert near_returns(np.full(n, np.inf), angles, x, y, yaw, reach).shape == (0, 2)
