"""ENO interpolation: exactness on polynomials, observed order, no overshoot at steps."""

from __future__ import annotations

import numpy as np
import pytest

from perception import VisibilityConfig, visibility_from_points
from perception.eno import eno_build_kernel, eno_eval_kernel

COEFFS = [2.0, 0.3, -0.1, 0.02, 0.005]


def poly(theta, degree):
    c = COEFFS[: degree + 1]
    v = sum(ck * theta**k for k, ck in enumerate(c))
    d1 = sum(k * ck * theta ** (k - 1) for k, ck in enumerate(c) if k >= 1)
    d2 = sum(k * (k - 1) * ck * theta ** (k - 2) for k, ck in enumerate(c) if k >= 2)
    return v, d1 + 0 * theta, d2 + 0 * theta


def cloud(theta, r, origin=(0.3, -0.2)):
    o = np.asarray(origin)
    return o + np.column_stack((r * np.cos(theta), r * np.sin(theta))), o


def nodes_one_per_bin(n_bins, lo, hi, rng=None, offset=0.37):
    d = 2 * np.pi / n_bins
    k = np.arange(n_bins)
    frac = offset if rng is None else rng.uniform(0.05, 0.95, n_bins)
    theta = -np.pi + (k + frac) * d
    return theta[(theta > lo) & (theta < hi)]


@pytest.mark.parametrize(
    ("order", "degree"), [(p, d) for p in (1, 2, 3, 4) for d in range(p + 1)]
)
def test_exact_on_polynomials_up_to_its_degree(order, degree):
    rng = np.random.default_rng(order * 10 + degree)
    theta = nodes_one_per_bin(720, -2.5, 2.5, rng)
    r, _, _ = poly(theta, degree)
    pts, o = cloud(theta, r)
    vis = visibility_from_points(pts, o, max_range_m=100.0, config=VisibilityConfig(eno_order=order))
    # The arc is one piece bounded by two jumps to no return.
    assert len(vis.horizons) == 2 and all(h.opens_to_free for h in vis.horizons)
    q = np.linspace(theta.min(), theta.max(), 4001)
    v, d1, d2 = vis.rho_derivatives(q)
    ev, ed1, ed2 = poly(q, degree)
    assert np.max(np.abs(v - ev)) < 1e-10
    assert np.max(np.abs(d1 - ed1)) < 1e-8
    if order >= 2:
        assert np.max(np.abs(d2 - ed2)) < 1e-6


def smooth_rho(theta):
    v = 1.5 + 0.3 * np.sin(theta) + 0.2 * np.cos(2 * theta) + 0.1 * np.sin(3 * theta + 0.4)
    return v


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_error_falls_at_order_p_plus_one_on_a_smooth_periodic_rho(order):
    errors = []
    q = np.linspace(-np.pi, np.pi, 6001, endpoint=False)
    for n_bins in (90, 180, 360, 720):
        theta = nodes_one_per_bin(n_bins, -np.pi, np.pi)
        pts, o = cloud(theta, smooth_rho(theta))
        vis = visibility_from_points(
            pts, o, max_range_m=100.0, config=VisibilityConfig(n_bins=n_bins, eno_order=order)
        )
        assert vis.horizons == ()  # one periodic piece
        errors.append(np.max(np.abs(vis.rho_at(q) - smooth_rho(q))))
    observed = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert observed[-2:].min() >= order + 1 - 0.3, (errors, observed)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("use_edges", [True, False])
def test_a_step_is_reproduced_without_overshoot(order, use_edges):
    m = 360
    d = 2 * np.pi / m
    node_angle = -np.pi + (np.arange(m) + 0.37) * d
    rho = np.where(node_angle < 0.3, 1.0, 2.0)
    state = np.full(m, 2, np.int8)
    edge = np.abs(np.roll(rho, -1) - rho) > 0 if use_edges else np.zeros(m, bool)
    tables = eno_build_kernel(rho, state, node_angle, edge, order, 2.0)
    q = np.linspace(-np.pi, np.pi, 20001, endpoint=False)
    v, _, _ = eno_eval_kernel(q, rho, state, node_angle, *tables[1:])
    assert v.min() >= 1.0 - 1e-12 and v.max() <= 2.0 + 1e-12
    if use_edges:
        # Each piece is reproduced exactly up to the bin boundary of its jump.
        b = ((q + np.pi) // d).astype(int) % m
        np.testing.assert_allclose(v, rho[b], atol=1e-12)


def test_stencils_never_cross_a_detected_edge():
    # A quadratic on one side, a different line on the other, joined by a jump: the
    # interpolant on each piece equals its own polynomial right up to the edge.
    rng = np.random.default_rng(1)
    theta = nodes_one_per_bin(720, -2.0, 2.0, rng)
    left = theta < 0.0
    r = np.where(left, 2.0 + 0.2 * theta**2, 1.0 + 0.1 * theta)
    pts, o = cloud(theta, r)
    vis = visibility_from_points(pts, o, max_range_m=100.0, config=VisibilityConfig(eno_order=3))
    assert any(not h.opens_to_free for h in vis.horizons)
    ql = np.linspace(theta[left].min(), theta[left].max(), 2000)
    qr = np.linspace(theta[~left].min(), theta[~left].max(), 2000)
    np.testing.assert_allclose(vis.rho_at(ql), 2.0 + 0.2 * ql**2, atol=1e-10)
    np.testing.assert_allclose(vis.rho_at(qr), 1.0 + 0.1 * qr, atol=1e-10)
