"""Every jitted kernel agrees with its plain-Python twin (``py_func``)."""

from __future__ import annotations

import numpy as np
import pytest

from perception import VisibilityConfig, visibility
from perception.binning import bin_kernel
from perception.curvature import obstacle_curvature_array
from perception.edges import edge_kernel
from perception.eno import eno_build_kernel, eno_eval_kernel, node_derivatives_kernel, outline_kernel
from perception.horizons import horizon_kernel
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
    assert_same(horizon_kernel(*h_args), horizon_kernel.py_func(*h_args))


def test_the_pipeline_outputs_are_those_of_the_kernels(noisy):
    # visibility() is the composition of the kernels above, nothing else.
    scan, cfg = noisy
    vis = visibility(scan, cfg)
    ang = np.ascontiguousarray(scan.angles + scan.pose[2])
    rho, node_angle, state = bin_kernel.py_func(
        ang, scan.ranges, 2.5, cfg.n_bins, cfg.resolved_max_beam_gap(scan.n_beams), 1
    )
    np.testing.assert_array_equal(vis.rho, rho)
    np.testing.assert_array_equal(vis.state, state)
    tv = tv_bins_kernel.py_func(rho, state, cfg.resolved_tv_weight())
    np.testing.assert_allclose(vis.rho_tv, tv, atol=1e-12)


def test_fused_pipeline_kernel_matches_python(noisy):
    scan, cfg = noisy
    ang = np.ascontiguousarray(scan.angles + scan.pose[2])
    args = (ang, np.ascontiguousarray(scan.ranges), 0.0, 0.0, 2.5, cfg.n_bins,
            cfg.resolved_max_beam_gap(scan.n_beams), 1, False, -1.0, 1.5, 0.01, 0.01,
            cfg.resolved_edge_threshold(), 1.0, 3, 2.0, 5, 3)
    assert_same(pipeline_kernel(*args), pipeline_kernel.py_func(*args))
