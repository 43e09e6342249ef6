"""Every jitted kernel agrees with its plain-Python twin (``py_func``)."""

from __future__ import annotations

import numpy as np
import pytest

from perception import CurvatureMethod, EdgeTest, Scan, VisibilityConfig, visibility, wrap_angle
from perception.arc_horizons import arc_horizon_curvature_into
from perception.arcfit import arc_fit_kernel
from perception.binning import DATA, bin_kernel
from perception.curvature import obstacle_curvature_array
from perception.edges import confirm_edges_into, edge_kernel
from perception.eno import eno_build_kernel, eno_eval_kernel, node_derivatives_kernel, outline_kernel
from perception.horizons import horizon_table
from perception.pipeline import pipeline_kernel, tv_bins_kernel
from tests.perception.scenes import Circle, Wall, make_scan


def assert_same(a, b):
    if isinstance(a, tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
        return
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-12, atol=1e-12, equal_nan=True)


@pytest.fixture(scope="module", params=[720, 1080, 300])
def noisy(request):
    shapes = [Circle((0.8, 0.2), 0.3), Circle((-0.5, 0.6), 0.2), Wall((-1.5, -1.0), (1.5, -1.2))]
    scan = make_scan(shapes, (0.0, 0.0), request.param, max_range=2.5, sigma=0.02,
                     rng=np.random.default_rng(request.param))
    return scan, VisibilityConfig(n_bins=720, noise_sigma_m=0.02)


def test_pipeline_kernels_match_python(noisy):
    scan, cfg = noisy
    ang = np.ascontiguousarray(scan.angles + scan.pose[2])
    args = (ang, scan.ranges, 2.5, cfg.n_bins, cfg.resolved_max_beam_gap(scan.n_beams), 1)
    binned = bin_kernel(*args)
    assert_same(binned, bin_kernel.py_func(*args))
    rho, node_angle, state = binned
    tv = tv_bins_kernel(rho, state, 0.03)
    assert_same(tv, tv_bins_kernel.py_func(rho, state, 0.03))
    e_args = (tv, state, node_angle, cfg.bin_width_rad, cfg.resolved_edge_threshold(), 1.0)
    edges = edge_kernel(*e_args)
    assert_same(edges, edge_kernel.py_func(*e_args))
    b_args = (tv, state, node_angle, edges, 3, 2.0)
    built = eno_build_kernel(*b_args)
    assert_same(built, eno_build_kernel.py_func(*b_args))
    tables = built[1:]
    q = np.linspace(-4.0, 4.0, 333)
    assert_same(eno_eval_kernel(q, tv, state, node_angle, *tables),
                eno_eval_kernel.py_func(q, tv, state, node_angle, *tables))
    d = node_derivatives_kernel(tv, state, node_angle, *tables)
    assert_same(d, node_derivatives_kernel.py_func(tv, state, node_angle, *tables))
    assert_same(outline_kernel(tv, state, node_angle, *tables),
                outline_kernel.py_func(tv, state, node_angle, *tables))
    kappa = obstacle_curvature_array(tv, *d)
    assert_same(kappa, obstacle_curvature_array.py_func(tv, *d))
    h_args = (0.0, 0.0, tv, state, node_angle, edges, built[0], kappa, 2.5, 5, 3)
    assert_same(horizon_table(*h_args), horizon_table.py_func(*h_args))


def test_into_kernels_match_python(noisy):
    # The *_into forms the fused pipeline calls (the allocating kernels above call their
    # compiled form, so their own twins are checked here), on outputs full of garbage.
    from perception.binning import bin_into
    from perception.eno import eno_build_into
    from perception.pipeline import tv_bins_into

    scan, cfg = noisy
    m = cfg.n_bins
    ang = np.ascontiguousarray(scan.angles + scan.pose[2])
    args = (ang, np.array(scan.ranges), 2.5, m, cfg.resolved_max_beam_gap(scan.n_beams), 1)
    outs = []
    for fn in (bin_into, bin_into.py_func):
        o = (np.full(m, 7.0), np.full(m, -3.0), np.full(m, 9, np.int8))
        fn(*args, *o)
        outs.append(o)
    assert_same(outs[0], outs[1])
    assert_same(outs[0], bin_kernel.py_func(*args))
    rho, node_angle, state = outs[0]
    tvs = []
    for fn in (tv_bins_into, tv_bins_into.py_func):
        o = np.full(m, 5.0)
        fn(rho, state, 0.03, o)
        tvs.append(o)
    assert_same(tvs[0], tvs[1])
    tv = tvs[0]
    edges = edge_kernel(tv, state, node_angle, cfg.bin_width_rad, cfg.resolved_edge_threshold(), 1.0)
    built = []
    for fn in (eno_build_into, eno_build_into.py_func):
        o = (np.full(m, 4, np.int64), np.full(m, 4, np.int64), np.full(m, 4, np.int64), np.full(m, 2.0),
             np.full((m, 4), 2.0), np.full((m, 4), 2.0), np.full(m, 4, np.int64))
        fn(tv, state, node_angle, edges, 3, 2.0, *o)
        built.append(o)
    assert_same(built[0], built[1])
    assert_same(built[0], eno_build_kernel.py_func(tv, state, node_angle, edges, 3, 2.0))


def test_the_pipeline_outputs_are_those_of_the_kernels(noisy):
    # visibility() is the composition of the kernels above, nothing else (the paper's
    # method here; the default's is checked below).
    scan, cfg = noisy
    cfg = VisibilityConfig.paper(n_bins=cfg.n_bins, noise_sigma_m=cfg.noise_sigma_m)
    vis = visibility(scan, cfg)
    ang = np.ascontiguousarray(scan.angles + scan.pose[2])
    rho, node_angle, state = bin_kernel.py_func(
        ang, scan.ranges, 2.5, cfg.n_bins, cfg.resolved_max_beam_gap(scan.n_beams), 1
    )
    np.testing.assert_array_equal(vis.rho, rho)
    np.testing.assert_array_equal(vis.state, state)
    tv = tv_bins_kernel.py_func(rho, state, cfg.resolved_tv_weight())
    np.testing.assert_allclose(vis.rho_tv, tv, atol=1e-12)
    # The curvature at the nodes, fused into the pipeline, is eq. 28 of the ENO derivatives.
    d1, d2 = node_derivatives_kernel.py_func(vis.rho_tv, vis.state, vis.node_angle, *vis._eno)
    data = vis.state == DATA
    assert data.sum() > 100
    ref = obstacle_curvature_array(vis.rho_tv[data], d1[data], d2[data])
    np.testing.assert_allclose(vis.curvature[data], ref, rtol=1e-10, atol=1e-10)
    assert np.all(np.isnan(vis.curvature[~data]))


def test_the_sensor_yaw_turns_the_scan_into_the_world_frame(noisy):
    # The kernel adds the yaw to the beam angles itself: a scan taken with yaw 0.9 gives
    # the visibility of the same beams handed over already turned, with yaw 0.
    scan, cfg = noisy
    x, y = scan.pose[:2]
    yawed = Scan(angles=scan.angles, ranges=scan.ranges, pose=np.array([x, y, 0.9]), max_range_m=2.5)
    turned = Scan(angles=wrap_angle(scan.angles + 0.9), ranges=scan.ranges, pose=np.array([x, y, 0.0]),
                  max_range_m=2.5)
    a, b = visibility(yawed, cfg), visibility(turned, cfg)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_allclose(a.rho_tv, b.rho_tv, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.node_angle, b.node_angle, rtol=0, atol=1e-12)
    assert len(a.horizons) == len(b.horizons) > 0
    # And not the same as ignoring the yaw: the visibility really turned.
    c = visibility(Scan(angles=scan.angles, ranges=scan.ranges, pose=np.array([x, y, 0.0]), max_range_m=2.5), cfg)
    assert np.mean(c.state != a.state) > 0.05


@pytest.mark.parametrize("n_beams", [720, 1080])
def test_the_default_outputs_are_those_of_the_kernels(n_beams):
    # The default: eq. 4 confirmed against the noise, circle fits to the raw originators,
    # the horizons' curvature at their near originators or across a grazing cut.
    shapes = [Circle((0.8, 0.2), 0.3), Circle((-0.5, 0.6), 0.2), Wall((-1.5, -1.0), (1.5, -1.2))]
    scan = make_scan(shapes, (0.0, 0.0), n_beams, max_range=2.5, sigma=0.1, rng=np.random.default_rng(n_beams))
    cfg = VisibilityConfig.robust(n_bins=720, noise_sigma_m=0.1)
    assert cfg.edge_test is EdgeTest.CONFIRMED and cfg.curvature_method is CurvatureMethod.ARC_FIT
    vis = visibility(scan, cfg)
    rho, state, node_angle = vis.rho.copy(), vis.state.copy(), vis.node_angle.copy()
    d = cfg.bin_width_rad
    edges = edge_kernel.py_func(vis.rho_tv.copy(), state, node_angle, d, cfg.resolved_edge_threshold(), 1.0)
    candidates = edges.copy()
    confirm_edges_into.py_func(rho, state, node_angle, edges, d, cfg.resolved_edge_threshold(), 1.0,
                               cfg.noise_sigma_m, 0.0, cfg.edge_confirm_nodes, cfg.edge_confirm_sigmas)
    assert edges.sum() < candidates.sum()  # the noise made some edges the test drops
    np.testing.assert_array_equal(vis.edges, edges)
    fit = (cfg.noise_sigma_m, 0.0, cfg.curvature_noise_per_m, cfg.curvature_min_nodes)
    kappa, straight = arc_fit_kernel.py_func(rho, state, node_angle, edges, *fit)
    table = horizon_table(0.0, 0.0, vis.rho_tv.copy(), state, node_angle, edges, vis.piece.copy(), kappa, 2.5, 1, 0)
    arc_horizon_curvature_into.py_func(table, rho, state, node_angle, edges, *fit, kappa)
    assert straight.any()  # the noise of 10 cm leaves some windows without evidence of a curve
    kappa[straight] = 0.0
    assert_same(vis.curvature, kappa)
    np.testing.assert_allclose([h.curvature for h in vis.horizons], table[:, 5], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("method", [0.0, 1.0])
def test_fused_pipeline_kernel_matches_python(noisy, method):
    scan, cfg = noisy
    params = np.array([cfg.n_bins, 1, -1.0, 1.5, 0.01, 0.01, cfg.resolved_edge_threshold(), 1.0, 3, 2.0, 5, 3,
                       method, 0.1, 5, method, 8, 3.0])
    params.setflags(write=False)
    args = (scan.angles, scan.ranges, float(scan.pose[2]), 0.0, 0.0, 2.5,
            cfg.resolved_max_beam_gap(scan.n_beams), False, params)
    assert_same(pipeline_kernel(*args), pipeline_kernel.py_func(*args))


def test_helper_kernels_match_python():
    from perception.binning import _fill_dropouts, _mod_turn, _wrap
    from perception.curvature import obstacle_curvature
    from perception.eno import _divided_differences, _eno_intervals, bins_of, eval_bins_kernel
    from perception.tv import checked_tv_kernel

    rng = np.random.default_rng(12)
    for a in np.concatenate((rng.uniform(-20, 20, 200), [-np.pi, np.pi, 0.0, 2 * np.pi, -3 * np.pi])):
        assert _wrap(a) == pytest.approx(_wrap.py_func(a), abs=1e-12)
        assert -np.pi <= _wrap(a) < np.pi
        assert 0.0 <= _mod_turn(a) < 2 * np.pi
        assert _mod_turn(a) == pytest.approx(_mod_turn.py_func(a), abs=1e-12)
    for r, r1, r2 in rng.normal(size=(50, 3)):
        assert obstacle_curvature(r, r1, r2) == pytest.approx(obstacle_curvature.py_func(r, r1, r2), rel=1e-12)
    # Dropout filling.
    state = rng.choice(np.array([1, 2, 2, 2], np.int8), size=90)
    rho = np.where(state == 2, rng.uniform(1, 2, 90), 5.0)
    s1, r1 = state.copy(), rho.copy()
    s2, r2 = state.copy(), rho.copy()
    _fill_dropouts(r1, s1, 2)
    _fill_dropouts.py_func(r2, s2, 2)
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_array_equal(r1, r2)
    # Divided differences and ENO intervals on scattered nodes.
    n, p = 40, 3
    xs = np.sort(rng.uniform(0, 3, n))
    ys = np.sin(3 * xs) + (xs > 1.5)
    dd1 = np.zeros((p + 1, n))
    dd2 = np.zeros((p + 1, n))
    _divided_differences(xs, ys, n, p, dd1)
    _divided_differences.py_func(xs, ys, n, p, dd2)
    np.testing.assert_allclose(dd1, dd2, rtol=1e-12)
    nbin = np.arange(n)
    outs = []
    for fn in (_eno_intervals, _eno_intervals.py_func):
        a0, z, c, deg = np.zeros(n), np.zeros((n, 5)), np.zeros((n, 5)), np.zeros(n, np.int64)
        fn(xs, dd1, 0, n - 1, 0, n - 1, p, 2.0, nbin, xs, a0, z, c, deg)
        outs.append((a0, z, c, deg))
    assert_same(tuple(outs[0]), tuple(outs[1]))
    theta = rng.uniform(-7, 7, 64)
    assert_same(bins_of(theta, 90), bins_of.py_func(theta, 90))
    y = rng.normal(size=77)
    for periodic in (False, True):
        o1, o2 = np.empty(77), np.empty(77)
        assert checked_tv_kernel(y, 0.3, o1, periodic) == checked_tv_kernel.py_func(y, 0.3, o2, periodic) == -1
        np.testing.assert_allclose(o1, o2, atol=1e-12)
    bad = y.copy()
    bad[5] = np.inf
    assert checked_tv_kernel(bad, 0.3, np.empty(77), False) == 5


def test_eval_bins_kernel_matches_python(noisy):
    scan, cfg = noisy
    from perception.eno import eval_bins_kernel

    vis = visibility(scan, cfg)
    bins = np.arange(cfg.n_bins)
    theta = vis.theta.copy()
    args = (bins, theta, *vis._kernel_bins, *vis._eno)
    assert_same(eval_bins_kernel(*args), eval_bins_kernel.py_func(*args))


def test_horizon_objects_are_those_the_validating_constructor_builds(noisy):
    # horizons_from_table fills the slots directly; every object must be one that
    # Horizon(...) (with its checks) accepts and builds identically.
    import dataclasses

    from perception.horizons import Horizon

    scan, cfg = noisy
    hs = visibility(scan, cfg).horizons
    assert len(hs) >= 4
    for h in hs:
        fields = {f.name: getattr(h, f.name) for f in dataclasses.fields(Horizon)}
        again = Horizon(**fields)
        for name, value in fields.items():
            other = getattr(again, name)
            if value is None or other is None:
                assert value is None and other is None, name
            else:
                np.testing.assert_array_equal(np.asarray(value), np.asarray(other), err_msg=name)
        assert h.side in (-1, 1)
        assert (h.far is None) == h.opens_to_free
        assert type(h.index) is int and type(h.theta) is float and type(h.opens_to_free) is bool
