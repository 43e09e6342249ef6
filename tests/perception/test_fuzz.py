"""Random scans never crash the pipeline and never produce NaN where values are promised."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from perception import Scan, VisibilityConfig, visibility, visibility_phi, visible_boundaries

finite_range = st.floats(min_value=0.0, max_value=20.0, allow_nan=False)
a_range = st.one_of(finite_range, st.just(float("inf")), st.just(0.0))


@st.composite
def scans(draw):
    n = draw(st.integers(min_value=0, max_value=300))
    dense = draw(st.booleans())
    if dense and n > 0:
        angles = np.linspace(-np.pi, np.pi, n, endpoint=False) + draw(st.floats(-1.0, 1.0))
    else:
        angles = np.array(draw(st.lists(st.floats(-10.0, 10.0), min_size=n, max_size=n)), float)
    ranges = np.array(draw(st.lists(a_range, min_size=n, max_size=n)), float)
    if dense and n > 0 and draw(st.booleans()):
        # Smooth-ish surfaces with steps, like a real room.
        base = draw(st.floats(0.2, 5.0))
        ranges = np.where(np.isfinite(ranges), base + 0.1 * np.sin(3 * angles) + (ranges > 10), ranges)
    pose = np.array([draw(st.floats(-5, 5)), draw(st.floats(-5, 5)), draw(st.floats(-4, 4))])
    max_range = draw(st.one_of(st.just(float("inf")), st.floats(0.5, 30.0)))
    return Scan(angles=angles, ranges=ranges, pose=pose, max_range_m=max_range)


configs = st.builds(
    VisibilityConfig,
    n_bins=st.sampled_from([16, 90, 360, 720]),
    eno_order=st.integers(1, 4),
    noise_sigma_m=st.sampled_from([0.0, 0.01, 0.2]),
)


@settings(max_examples=60, deadline=None)
@given(scans(), configs)
def test_random_scans_never_crash_or_produce_nan(scan, cfg):
    vis = visibility(scan, cfg)
    for name in ("rho", "rho_tv"):
        arr = getattr(vis, name)
        assert np.all(np.isfinite(arr)), name
        assert np.all(arr >= 0) and np.all(arr <= vis.max_range_m), name
    q = np.linspace(-np.pi, np.pi, 97)
    r, r1, r2 = vis.rho_derivatives(q)
    assert np.all(np.isfinite(r)) and np.all(np.isfinite(r1)) and np.all(np.isfinite(r2))
    assert np.all(np.isfinite(vis.curvature_at(q)))
    pts = scan.pose[:2] + np.array([[0.3, 0.1], [-2.0, 1.0], [5.0, -5.0]])
    assert np.all(np.isfinite(vis.xi(pts)))
    assert np.all(np.isfinite(vis.polygon()))
    for h in vis.horizons:
        assert np.all(np.isfinite(h.near)) and np.isfinite(h.curvature)
        assert (h.far is None) == h.opens_to_free
        assert h.far is None or np.all(np.isfinite(h.far))
        assert h.near_range <= h.far_range
    for line in visible_boundaries(vis):
        assert np.all(np.isfinite(line))
    xs = np.linspace(-6, 6, 13)
    assert np.all(np.isfinite(visibility_phi(vis, xs, xs)) | np.isinf(visibility_phi(vis, xs, xs)))
