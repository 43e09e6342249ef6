"""Exact ROF denoising: optimality certificate, invariants, and denoising power."""

from __future__ import annotations

import numpy as np
import pytest

from perception import VisibilityConfig, total_variation, tv_denoise_1d, visibility
from perception.tv import open_tv_into, open_tv_kernel, periodic_tv_kernel, rof_energy, tv_workspace
from tests.perception.scenes import Circle, Wall, cast, make_scan

CERT_TOL = 1e-9


def certificate_violation(x: np.ndarray, y: np.ndarray, lam: float, periodic: bool) -> float:
    """Largest violation of the ROF optimality conditions (see perception.tv)."""
    r = y - x
    s = np.cumsum(r)
    if not periodic:
        w = -s[:-1]
        dx = np.diff(x)
    else:
        w = -s
        dx = np.roll(x, -1) - x
    jump = np.abs(dx) > 1e-12 * max(1.0, np.abs(y).max())
    viol = abs(s[-1])
    if periodic:
        # w is known up to a constant: take the one that fits the jumps (or the band).
        if jump.any():
            shifts = lam * np.sign(dx[jump]) - w[jump]
            c = 0.5 * (shifts.max() + shifts.min())
            viol = max(viol, float(np.ptp(shifts)) / 2)
        else:
            c = -0.5 * (w.max() + w.min())
        w = w + c
    elif jump.any():
        viol = max(viol, float(np.max(np.abs(w[jump] - lam * np.sign(dx[jump])))))
    if w.size:
        viol = max(viol, float(np.max(np.abs(w))) - lam)
    return viol


@pytest.mark.parametrize("periodic", [False, True])
def test_output_satisfies_the_optimality_certificate(periodic):
    rng = np.random.default_rng(7)
    worst = 0.0
    for trial in range(400):
        n = int(rng.integers(3, 300))
        y = rng.normal(size=n) * rng.uniform(0.1, 3.0)
        if trial % 3 == 0:
            y = np.cumsum(y)
        if trial % 5 == 0:
            y = np.repeat(rng.normal(size=n // 10 + 1), 10)[:n] + 0.01 * rng.normal(size=n)
        lam = float(rng.uniform(0.01, 2.0))
        x = tv_denoise_1d(y, weight=lam, periodic=periodic)
        worst = max(worst, certificate_violation(x, y, lam, periodic))
    assert worst < CERT_TOL


@pytest.mark.parametrize("periodic", [False, True])
def test_weights_lost_in_the_rounding_of_the_signal_return_the_signal(periodic):
    """A weight below TINY_WEIGHT of the signal's samples is taken as 0: the output is the
    signal, which is within 2 lam of the minimiser. (Without that rule the sweep's knots
    tie, its slopes can reach 0 and its output is wrong or not finite.) Just above the
    rule's bound the sweep runs and still meets the certificate to rounding."""
    from perception.tv import TINY_WEIGHT

    rng = np.random.default_rng(11)
    for trial in range(120):
        n = int(rng.integers(2, 400))
        scale = 10.0 ** rng.uniform(-3, 3)
        y = rng.normal(size=n) * scale if trial % 2 else scale * (1 + 0.01 * rng.normal(size=n))
        big = float(np.abs(y).max())
        ulps = 32 * np.spacing(big)  # the rounding of y +- lam and of its sums
        for ratio in (1e-20, 1e-16, 1e-14, TINY_WEIGHT):
            x = tv_denoise_1d(y, weight=ratio * big, periodic=periodic)
            assert np.all(np.isfinite(x))
            assert np.max(np.abs(x - y)) <= 2 * ratio * big + ulps
        lam = 10 * TINY_WEIGHT * big
        x = tv_denoise_1d(y, weight=lam, periodic=periodic)
        assert np.max(np.abs(x - y)) <= 2 * lam * 1.01  # the sweep's rounding: ~1e-15 of y
        if not periodic:
            w = -np.cumsum(y - x)[:-1]
            assert np.max(np.abs(w)) <= lam * (1 + 0.05)
    # In the pipeline too: a tiny fixed weight leaves the binned ranges as they are.
    scan = make_scan([Circle((1.0, 0.5), 0.4), Wall((2.0, -1.0), (2.0, 1.0))], (0.0, 0.0), 720,
                     max_range=5.0, sigma=0.01, rng=np.random.default_rng(3))
    vis = visibility(scan, VisibilityConfig(tv_weight=1e-16))
    data = vis.has_data
    np.testing.assert_array_equal(vis.rho_tv[data], vis.rho[data])


def test_periodic_solver_handles_signals_without_a_surviving_jump():
    # A smooth periodic bump; at the largest weight the wrap guess t = +-lambda fails and
    # the root search runs.
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    y = np.sin(t) + 0.3 * np.cos(3 * t)
    for lam in (0.01, 0.3, 3.0, 300.0):
        x = tv_denoise_1d(y, weight=lam, periodic=True)
        assert certificate_violation(x, y, lam, True) < CERT_TOL
    # A huge weight flattens everything to the mean.
    x = tv_denoise_1d(y, weight=1e6, periodic=True)
    np.testing.assert_allclose(x, y.mean(), atol=1e-9)


def test_periodic_root_search_takes_few_sweeps():
    # Noisy smooth rooms (every bin has data, no jump survives a large weight): the wrap
    # dual lies inside the band. Halving the band to machine precision takes at least 52
    # sweeps; the secant on the piecewise-linear wrap gap needs far fewer.
    rng = np.random.default_rng(7)
    th = np.linspace(-np.pi, np.pi, 720, endpoint=False)
    counts = []
    for _ in range(60):
        y = 3.0 + 0.5 * np.sin(th * rng.integers(1, 5) + rng.uniform(0, 6)) + rng.normal(0, 0.03, 720)
        lam = float(rng.uniform(0.1, 1.0))
        x = np.empty(720)
        sweeps = periodic_tv_kernel(y, lam, x)
        assert certificate_violation(x, y, lam, True) < CERT_TOL
        if sweeps > 2:
            counts.append(sweeps)
    assert len(counts) >= 20  # the root search did run
    assert np.median(counts) <= 12
    assert max(counts) < 52


def test_energy_is_below_perturbations():
    rng = np.random.default_rng(3)
    y = rng.normal(size=100)
    lam = 0.4
    x = tv_denoise_1d(y, weight=lam)
    e0 = rof_energy(x, y, lam)
    for _ in range(50):
        assert rof_energy(x + 1e-3 * rng.normal(size=100), y, lam) > e0


@pytest.mark.parametrize("periodic", [False, True])
def test_tv_never_increases_and_constants_are_fixed_points(periodic):
    rng = np.random.default_rng(11)
    for _ in range(100):
        y = rng.normal(size=int(rng.integers(2, 200)))
        lam = float(rng.uniform(0.0, 1.5))
        x = tv_denoise_1d(y, weight=lam, periodic=periodic)
        assert total_variation(x, periodic=periodic) <= total_variation(y, periodic=periodic) + 1e-12
        # The mean is preserved (first optimality condition).
        assert abs(x.mean() - y.mean()) < 1e-12 * max(1.0, abs(y).max()) * 10
    for c in (0.0, -3.5, 1e3):
        y = np.full(57, c)
        x = tv_denoise_1d(y, weight=0.7, periodic=periodic)
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * (1.0 + abs(c)))


def test_step_edge_keeps_its_location_and_shrinks_by_the_known_amount():
    n, k = 100, 37
    y = np.where(np.arange(n) < k, 1.0, 3.0)
    lam = 0.5
    x = tv_denoise_1d(y, weight=lam)
    jumps = np.flatnonzero(np.abs(np.diff(x)) > 1e-12)
    np.testing.assert_array_equal(jumps, [k - 1])
    # Each plateau moves towards the other by lambda / length (the ROF contrast loss).
    np.testing.assert_allclose(x[:k], 1.0 + lam / k, atol=1e-12)
    np.testing.assert_allclose(x[k:], 3.0 - lam / (n - k), atol=1e-12)


def test_input_is_not_modified_and_bad_input_is_named():
    y = np.array([1.0, 2.0, 0.5])
    y0 = y.copy()
    tv_denoise_1d(y, weight=1.0)
    np.testing.assert_array_equal(y, y0)
    with pytest.raises(ValueError, match=r"signal\[1\]"):
        tv_denoise_1d(np.array([0.0, np.nan, 1.0]), weight=1.0)
    with pytest.raises(ValueError, match="weight"):
        tv_denoise_1d(y, weight=-1.0)


def _open_twin(y, lam, out):
    # The whole open solver in plain Python, scratch included.
    open_tv_into.py_func(y, lam, out, tv_workspace.py_func(y.shape[0]))


@pytest.mark.parametrize("kernel, twin", [(open_tv_kernel, _open_twin),
                                          (periodic_tv_kernel, periodic_tv_kernel.py_func)])
def test_jitted_kernel_matches_its_python_twin(kernel, twin):
    rng = np.random.default_rng(5)
    for _ in range(30):
        n = int(rng.integers(1, 120))
        y = np.cumsum(rng.normal(size=n))
        lam = float(rng.uniform(0.0, 2.0))
        a = np.empty(n)
        b = np.empty(n)
        kernel(y, lam, a)
        twin(y, lam, b)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_long_slowly_varying_signals_are_solved_exactly():
    # A wall seen obliquely: ranges 1/cos over +-1.2 rad, little noise, up to 8640 samples
    # (the signals on which a restarting sweep degrades; the solver stays exact).
    rng = np.random.default_rng(11)
    for n in (1080, 8640):
        y = 1.0 / np.cos(np.linspace(-1.2, 1.2, n)) + 0.002 * rng.normal(size=n)
        for lam in (0.005, 0.0567, 0.5):
            x = tv_denoise_1d(y, weight=lam)
            assert certificate_violation(x, y, lam, False) < CERT_TOL
            assert rof_energy(x, y, lam) <= rof_energy(y, y, lam)


def _room_scene():
    # Fig. 3-like scene in paper units: a disc and a wall inside the square [-1, 1]^2.
    return [
        Circle((0.35, 0.25), 0.25),
        Wall((-0.7, -0.55), (0.6, -0.55)),
        Wall((-1, -1), (1, -1)),
        Wall((1, -1), (1, 1)),
        Wall((1, 1), (-1, 1)),
        Wall((-1, 1), (-1, -1)),
    ]


def test_noisy_circle_and_wall_error_drops_by_forty_percent():
    shapes = _room_scene()
    origin = (-0.3, 0.05)
    sigma = 0.05
    rng = np.random.default_rng(2024)
    scan = make_scan(shapes, origin, 720, max_range=4.0, sigma=sigma, rng=rng)
    vis = visibility(scan, VisibilityConfig(n_bins=720, noise_sigma_m=sigma))
    own = vis.state == 2
    truth = cast(shapes, origin, vis.node_angle[own])
    raw_err = np.sqrt(np.mean((vis.rho[own] - truth) ** 2))
    tv_err = np.sqrt(np.mean((vis.rho_tv[own] - truth) ** 2))
    assert raw_err == pytest.approx(sigma, rel=0.15)
    assert tv_err <= 0.6 * raw_err
