"""The scan-to-visibility pipeline on analytic scenes: binning, edges, horizons, curvature,
the indicator of eq. 3, the outline, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import Scan, VisibilityConfig, visibility, visibility_from_points
from perception.binning import DATA, FILLED, NO_RETURN, OUT
from tests.perception.scenes import Circle, Wall, cast, make_scan, visible_truth

HALF_DEG = math.radians(0.5)


def circle_scene(r=0.3, d=0.6):
    return [Circle((d, 0.0), r)]


def test_binning_takes_the_minimum_and_its_originator():
    # Three beams per bin over one bin: the smallest range wins (eq. 2).
    cfg = VisibilityConfig(n_bins=8, max_beam_gap_rad=1.0)
    angles = np.array([0.1, 0.2, 0.3, 2.0])
    ranges = np.array([3.0, 1.5, 2.0, np.inf])
    scan = Scan(angles=angles, ranges=ranges, pose=np.array([1.0, 2.0, 0.0]), max_range_m=5.0)
    vis = visibility(scan, cfg)
    b = 4  # [0, pi/4)
    assert vis.state[b] == DATA and vis.rho[b] == 1.5
    np.testing.assert_allclose(vis.originators[b], [1.0 + 1.5 * np.cos(0.2), 2.0 + 1.5 * np.sin(0.2)])
    assert vis.node_angle[b] == pytest.approx(0.2)
    assert vis.state[6] == NO_RETURN and vis.rho[6] == 5.0
    # Gaps wider than the field-of-view limit are outside the field of view.
    assert vis.state[0] == OUT and vis.rho[0] == 0.0 and np.all(np.isnan(vis.originators[0]))


def test_bins_finer_than_the_beams_are_filled_not_holes():
    shapes = [Wall((2.0, -5.0), (2.0, 5.0))]
    scan = make_scan(shapes, (0.0, 0.0), 360, max_range=10.0)  # 1-degree beams
    vis = visibility(scan, VisibilityConfig(n_bins=720))
    front = np.abs(vis.theta) < 1.0
    assert np.all(vis.has_data[front])
    assert np.any(vis.state[front] == FILLED)
    assert not np.any(vis.edges[front])


def test_limited_field_of_view_marks_the_blind_sector():
    shapes = [Circle((0.0, 0.0), 3.0)]  # a round room
    n = 270
    sensor = np.radians(np.linspace(-135, 135, n))
    r = cast(shapes, (0.0, 0.0), sensor + 0.5)
    scan = Scan(angles=sensor, ranges=r, pose=np.array([0.0, 0.0, 0.5]), max_range_m=10.0)
    vis = visibility(scan)
    behind = np.abs(((vis.theta - 0.5 - np.pi) + np.pi) % (2 * np.pi) - np.pi) < np.radians(40)
    assert np.all(vis.state[behind] == OUT)
    assert vis.horizons == ()  # the blind sector's borders are not horizons
    # A round room from its centre: curvature -1/R (concave, see perception.curvature).
    k = vis.curvature_at(np.array([0.5, 1.0, 0.0]))
    np.testing.assert_allclose(k, -1 / 3.0, rtol=1e-6)
    assert vis.xi(np.array([[-2.0 * np.cos(0.5), -2.0 * np.sin(0.5)]]))[0] < 0


@pytest.mark.parametrize("method", ["robust", "paper"])
@pytest.mark.parametrize("n_beams", [720, 1080])
def test_circle_curvature_and_horizons(n_beams, method):
    """Radius r = 0.3 from distance D = 0.6, p = 3, 0.5-degree bins, no noise; the
    noise-robust circle fits and the paper's reference (TV + ENO + eq. 28) alike.

    "Middle 80% of the visible arc" is read in the observer's angle: |theta| <= 0.8 alpha
    with alpha = asin(r / D) the tangent angle. (By arc length the band would reach to
    within a bin of the horizons, where rho_theta is unbounded, Appendix A.)
    """
    r, d = 0.3, 0.6
    scan = make_scan(circle_scene(r, d), (0.0, 0.0), n_beams, max_range=5.0, offset=0.37)
    cfg = VisibilityConfig.from_bin_width(HALF_DEG, eno_order=3)
    vis = visibility(scan, VisibilityConfig.robust(n_bins=cfg.n_bins, eno_order=3) if method == "robust" else cfg)
    alpha = math.asin(r / d)
    q = np.linspace(-0.8 * alpha, 0.8 * alpha, 2001)
    kappa = vis.curvature_at(q)
    assert np.max(np.abs(kappa * r - 1.0)) < 0.02
    # The ENO interpolant itself is close to the exact near side of the circle.
    exact = d * np.cos(q) - np.sqrt(r**2 - (d * np.sin(q)) ** 2)
    assert np.max(np.abs(vis.rho_at(q) - exact)) < 1e-6
    hs = sorted(vis.horizons, key=lambda h: h.theta)
    assert len(hs) == 2
    for h, tangent, side in zip(hs, (-alpha, alpha), (+1, -1)):
        assert abs(h.theta - tangent) <= vis.bin_width_rad
        assert h.side == side
        assert h.opens_to_free and h.far is None and h.far_range == 5.0
        assert h.curvature * r == pytest.approx(1.0, abs=0.05)
        assert np.hypot(*h.near) == pytest.approx(h.near_range)
        # The near point lies on the circle.
        assert np.hypot(h.near[0] - d, h.near[1]) == pytest.approx(r, abs=1e-6)


def test_occluding_edge_has_near_far_and_side():
    # A disc in front of a wall: both horizons of the disc jump to the wall.
    shapes = [Circle((1.0, 0.0), 0.2), Wall((3.0, -4.0), (3.0, 4.0))]
    scan = make_scan(shapes, (0.0, 0.0), 1080, max_range=20.0)
    vis = visibility(scan)
    hs = [h for h in vis.horizons if abs(h.theta) < 0.5]
    assert len(hs) == 2
    for h in hs:
        assert not h.opens_to_free
        assert h.near_range < 1.0 and h.far_range > 2.9
        assert abs(h.far[0] - 3.0) < 1e-9  # far point on the wall
        # The side points from the jump towards the occluder.
        assert h.side == (1 if h.theta < 0 else -1)
        # The outer normal is perpendicular to the view and points away from the disc.
        n = h.normal
        assert abs(n @ (h.near / np.linalg.norm(h.near))) < 1e-12
        assert n @ (h.near - np.array([1.0, 0.0])) > 0


def test_xi_is_nonnegative_exactly_on_the_visible_set():
    shapes = [
        Circle((0.5, 0.4), 0.25),
        Circle((-0.4, -0.5), 0.2),
        Wall((-0.8, 0.6), (-0.1, 0.8)),
        Wall((0.3, -0.7), (0.9, -0.2)),
    ]
    origin = np.array([0.0, 0.05])
    max_range = 1.5
    scan = make_scan(shapes, origin, 1080, max_range=max_range)
    vis = visibility(scan)
    rng = np.random.default_rng(9)
    pts = rng.uniform(-1.3, 1.3, (20000, 2))
    d = pts - origin
    dist = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    exact = cast(shapes, origin, ang, max_range)
    exact_r = np.where(np.isfinite(exact), exact, max_range)
    # Margins: away from the shadow boundary radially and from the jumps in angle.
    probe = cast(shapes, origin, ang[:, None] + np.array([-2, 2]) * vis.bin_width_rad, max_range)
    probe = np.where(np.isfinite(probe), probe, max_range)
    smooth = np.all(np.abs(probe - exact_r[:, None]) < 0.05, axis=1)
    clear = smooth & (np.abs(exact_r - dist) > 1e-3)
    truth = visible_truth(shapes, origin, pts) & (dist <= max_range)
    xi = vis.xi(pts)
    assert clear.sum() > 15000
    np.testing.assert_array_equal(xi[clear] >= 0, truth[clear])
    # Where it is smooth, xi is the radial distance to the shadow boundary.
    np.testing.assert_allclose(xi[clear], exact_r[clear] - dist[clear], atol=5e-4)


def test_polygon_outlines_the_visible_region():
    shapes = [Circle((0.0, 0.0), 2.0)]  # inside a round room: a disc of radius 2
    scan = make_scan(shapes, (0.5, 0.0), 720, max_range=10.0)
    vis = visibility(scan)
    poly = vis.polygon()
    x, y = poly[:, 0], poly[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert area == pytest.approx(np.pi * 4.0, rel=1e-4)  # counter-clockwise, right area
    np.testing.assert_allclose(np.hypot(x, y), 2.0, atol=1e-6)


def test_empty_and_all_no_return_scans():
    empty = Scan(angles=np.zeros(0), ranges=np.zeros(0), pose=np.zeros(3), max_range_m=4.0)
    vis = visibility(empty)
    assert vis.horizons == () and np.all(vis.state == OUT)
    assert np.all(vis.xi(np.array([[0.5, 0.0], [3.0, 1.0]])) < 0)  # nothing seen
    n = 360
    blank = Scan(
        angles=np.linspace(-np.pi, np.pi, n, endpoint=False),
        ranges=np.full(n, np.inf),
        pose=np.array([1.0, 1.0, 0.0]),
        max_range_m=4.0,
    )
    vis = visibility(blank)
    assert vis.horizons == () and np.all(vis.no_return)
    xi = vis.xi(np.array([[1.0, 4.9], [1.0, 5.1]]))
    assert xi[0] > 0 and xi[1] < 0  # visible up to the maximum range
    # An ideal sensor without a range limit uses the configured bound.
    ideal = Scan(angles=blank.angles, ranges=blank.ranges, pose=blank.pose)
    assert visibility(ideal, VisibilityConfig(unbounded_range_m=50.0)).max_range_m == 50.0


def test_bad_input_names_the_array_and_index():
    with pytest.raises(ValueError, match=r"ranges\[2\] is NaN"):
        Scan(angles=np.zeros(3), ranges=np.array([1.0, 1.0, np.nan]), pose=np.zeros(3))
    with pytest.raises(ValueError, match=r"ranges\[1\]"):
        Scan(angles=np.zeros(3), ranges=np.array([1.0, -1.0, 1.0]), pose=np.zeros(3))
    with pytest.raises(ValueError, match="ranges has 2 entries but angles has 3"):
        Scan(angles=np.zeros(3), ranges=np.ones(2), pose=np.zeros(3))
    # A NaN is named before an earlier negative range (it is the likelier bug: a NaN is
    # never a reading), angles before ranges, the pose last; inf is a valid no-return.
    with pytest.raises(ValueError, match=r"ranges\[2\] is NaN"):
        Scan(angles=np.zeros(3), ranges=np.array([np.inf, -1.0, np.nan]), pose=np.zeros(3))
    with pytest.raises(ValueError, match=r"angles\[1\] is inf"):
        Scan(angles=np.array([0.0, np.inf, np.nan]), ranges=np.array([1.0, np.nan, 1.0]), pose=np.zeros(3))
    with pytest.raises(ValueError, match=r"pose\[2\] is nan"):
        Scan(angles=np.zeros(3), ranges=np.array([np.inf, 0.0, 2.0]), pose=np.array([0.0, 1.0, np.nan]))
    assert Scan(angles=np.zeros(3), ranges=np.array([np.inf, 0.0, 2.0]), pose=np.zeros(3)).hit.tolist() == [
        False, True, True]
    vis = visibility(make_scan(circle_scene(), (0.0, 0.0), 360, max_range=5.0))
    with pytest.raises(ValueError, match=r"points\[1, 0\]"):
        vis.xi(np.array([[0.0, 0.0], [np.nan, 1.0]]))
    with pytest.raises(ValueError, match=r"shape \(k, 2\)"):
        vis.xi(np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"theta\[0\]"):
        vis.rho_at(np.array([np.inf]))
    with pytest.raises(ValueError, match=r"points\[0, 1\]"):
        visibility_from_points(np.array([[1.0, np.nan]]), np.zeros(2))
    with pytest.raises(ValueError, match="eno_order"):
        VisibilityConfig(eno_order=5)
    with pytest.raises(TypeError):
        visibility(np.zeros(3))  # type: ignore[arg-type]


def test_results_are_read_only_and_repeatable():
    scan = make_scan(circle_scene(), (0.0, 0.0), 720, max_range=5.0, sigma=0.01,
                     rng=np.random.default_rng(4))
    a = visibility(scan, VisibilityConfig(noise_sigma_m=0.01))
    b = visibility(scan, VisibilityConfig(noise_sigma_m=0.01))
    np.testing.assert_array_equal(a.rho_tv, b.rho_tv)
    assert a.tv_weight == pytest.approx(0.015)
    with pytest.raises(ValueError):
        a.rho[0] = 1.0


def test_isolated_dropouts_are_filled_but_real_gaps_open_to_free_space():
    shapes = [Circle((0.0, 0.0), 3.0)]  # a round room: no horizon anywhere
    scan = make_scan(shapes, (0.5, 0.2), 720, max_range=10.0)
    r = scan.ranges.copy()
    r[[100, 300, 301, 500]] = np.inf  # lost returns, one or two beams wide
    dropped = Scan(angles=scan.angles, ranges=r, pose=scan.pose, max_range_m=10.0)
    assert visibility(dropped, VisibilityConfig(dropout_fill_bins=2)).horizons == ()
    one = visibility(dropped, VisibilityConfig(dropout_fill_bins=1))
    assert len(one.horizons) == 2 and all(h.opens_to_free for h in one.horizons)
    off = visibility(dropped, VisibilityConfig(dropout_fill_bins=0))
    assert len(off.horizons) == 6
    r[200:206] = np.inf  # a real opening, six bins wide
    gap = Scan(angles=scan.angles, ranges=r, pose=scan.pose, max_range_m=10.0)
    hs = visibility(gap, VisibilityConfig(dropout_fill_bins=2)).horizons
    assert len(hs) == 2 and all(h.opens_to_free for h in hs)
    assert {h.side for h in hs} == {-1, 1}


def test_tv_weight_rule_follows_the_noise_model():
    cfg = VisibilityConfig(noise_sigma_m=0.01, noise_sigma_rel=0.02)
    assert cfg.resolved_tv_weight(2.0) == pytest.approx(1.5 * (0.01 + 0.04))
    assert VisibilityConfig(noise_sigma_m=0.01, tv_weight=0.3).resolved_tv_weight(5.0) == 0.3
    wall = [Wall((2.0, -9.0), (2.0, 9.0)), Wall((-2.0, -9.0), (-2.0, 9.0))]
    scan = make_scan(wall, (0.0, 0.0), 720, max_range=10.0)
    vis = visibility(scan, cfg)
    mean = float(np.mean(vis.rho[vis.state == 2]))
    assert vis.tv_weight == pytest.approx(1.5 * (0.01 + 0.02 * mean))


def test_edge_length_scale_makes_eq4_unit_free():
    # The same scene in paper units and scaled by 5 (metres per unit) gives the same
    # edges when eq. 4 measures ranges in that unit.
    unit = [Circle((0.4, 0.1), 0.2), Circle((-0.3, 0.5), 0.15),
            Wall((-0.9, -0.9), (0.9, -0.9)), Wall((0.9, -0.9), (0.9, 0.9))]
    big = [Circle((5 * s.centre[0], 5 * s.centre[1]), 5 * s.radius) if isinstance(s, Circle)
           else Wall(tuple(5 * np.asarray(s.a)), tuple(5 * np.asarray(s.b))) for s in unit]
    a = visibility(make_scan(unit, (-0.1, -0.2), 1080, max_range=3.0))
    b = visibility(make_scan(big, (-0.5, -1.0), 1080, max_range=15.0),
                   VisibilityConfig(edge_length_scale_m=5.0))
    np.testing.assert_array_equal(a.edges, b.edges)
    assert len(a.horizons) == len(b.horizons) >= 4
    # Measured in metres instead, the big world's grazing walls break into more pieces.
    c = visibility(make_scan(big, (-0.5, -1.0), 1080, max_range=15.0))
    assert c.edges.sum() > b.edges.sum()
