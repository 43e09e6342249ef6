"""The arithmetic of steps 16-25 of Algorithm 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import visibility
from planning.horizon_step import TAN_PI_3, min_delta, overshoot_length, plan_half_step
from tests.planning.conftest import FAST_VIS, Scene


def _disc_horizon(d: float = 1.6, r: float = 0.4):
    scene = Scene(discs=[(0.0, 0.0, r)])
    vis = visibility(scene.sensor(1440)(0, np.array([-d, 0.0, 0.0])), FAST_VIS)
    disc_h = [h for h in vis.horizons if np.hypot(*h.near) < r + 0.02]
    assert len(disc_h) == 2
    return vis, disc_h


def test_half_step_on_a_disc_matches_the_formula():
    d, r, lam = 1.6, 0.4, 0.1
    vis, hs = _disc_horizon(d, r)
    for h in hs:
        g = plan_half_step(vis, h, lam=lam, kappa_min=0.05, flat_shift_m=0.1)
        # the disc's curvature is 1/r within a few per cent
        assert g.kappa == pytest.approx(1 / r, rel=0.08)
        assert g.delta == pytest.approx(math.asin(lam / h.near_range), rel=1e-9)
        # Theta turns away from the disc: the ray passes the occluding point at lam
        u = g.unit
        rel = np.asarray(h.near) - g.origin
        assert abs(rel[0] * u[1] - rel[1] * u[0]) == pytest.approx(lam, rel=1e-6)
        assert np.hypot(*(g.origin + (rel @ u) * u)) > r
        assert g.r1 == pytest.approx(min(g.rho_dir, h.near_range - TAN_PI_3 / g.kappa), rel=1e-9)
        # the tangent length from (-d, 0) is sqrt(d^2 - r^2): x_{k+1/2} lies sqrt(3) r before it
        assert g.r1 == pytest.approx(math.sqrt(d * d - r * r) - TAN_PI_3 * r, abs=0.1)


def test_overshoot_length_rules():
    assert overshoot_length(3.0, 1.0, 2.0, 0.05) == pytest.approx(2 * TAN_PI_3 / 2.0)
    assert overshoot_length(1.5, 1.0, 2.0, 0.05) == pytest.approx(0.5)
    # kappa = 0: the paper's literal rho(Theta) - r1, or the finite corner radius
    assert overshoot_length(3.0, 1.0, 0.0, 0.05) == pytest.approx(2.0)
    assert overshoot_length(3.0, 1.0, 0.0, 0.05, flat_radius_m=0.2) == pytest.approx(0.4 * TAN_PI_3)
    assert overshoot_length(0.5, 1.0, 2.0, 0.05) == 0.0


def test_flat_horizon_shifts_by_the_small_amount():
    # a box corner: its faces are straight (kappa = 0 there)
    box = np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]])
    scene = Scene(polygons=[box])
    vis = visibility(scene.sensor(1440)(0, np.array([-1.5, -0.2, 0.0])), FAST_VIS)
    hs = [h for h in vis.horizons if np.max(np.abs(h.near)) < 0.32]
    assert hs
    for h in hs:
        g = plan_half_step(vis, h, lam=0.1, kappa_min=0.05, flat_shift_m=0.07)
        assert g.kappa == 0.0 and g.r1 == pytest.approx(0.07)


def test_min_delta():
    assert min_delta(1.0, 0.5) == pytest.approx(math.pi / 6)
    assert min_delta(0.1, 0.5) == pytest.approx(math.pi / 2)
