"""Curvature and horizons under the range noise of a real lidar (``VisibilityConfig.robust()``:
circle fits at the noise's scale, edges confirmed against the noise), on analytic scenes
with seeded noise: discs (curvature 1/r on the arc and at the tangent horizons), an
ellipse (known curvature along the arc), squares (kappa = 0 on the faces, horizons at the
corners) and discs at grazing incidence. ``bench/curvature_noise.py`` measures the same
on many more poses, beside the paper's method."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception import VisibilityConfig, visibility

from .scenes import Circle, Ellipse, LidarNoise, Wall, disc_arc_samples, lidar_scan, square, tangent_horizons


def _config(n_beams: int, noise: LidarNoise | None) -> VisibilityConfig:
    """The robust estimators with the settings a station uses: one bin per beam, the
    sensor's noise figures."""
    if noise is None:
        return VisibilityConfig.robust(n_bins=n_beams)
    return VisibilityConfig.robust(n_bins=n_beams, noise_sigma_m=noise.sigma_m, noise_sigma_rel=noise.sigma_rel)


def _disc(r: float, d: float, rng: np.random.Generator) -> Circle:
    """A disc of radius ``r`` whose nearest point lies ``d`` from the origin, at a random
    bearing."""
    a = rng.uniform(-math.pi, math.pi)
    return Circle(((r + d) * math.cos(a), (r + d) * math.sin(a)), r)


def _disc_errors(cases, noise, rng, draws=2):
    """``|kappa r - 1|`` on the middle 80 % of the arcs, kappa r there, and ``|kappa r - 1|``
    of the tangent horizons, pooled; also the fewest tangent horizons of one scan."""
    arc_err, arc_kr, tan_err, fewest = [], [], [], 99
    for n_beams, r, d in cases:
        cfg = _config(n_beams, noise)
        for _ in range(draws):
            disc = _disc(r, d, rng)
            vis = visibility(lidar_scan([disc], (0.0, 0.0), n_beams, noise, rng,
                                        yaw=float(rng.uniform(-math.pi, math.pi))), cfg)
            kr = vis.curvature[disc_arc_samples(vis, disc.centre, r)] * r
            assert kr.size >= 10
            arc_kr.extend(kr)
            arc_err.extend(np.abs(kr - 1.0))
            th = tangent_horizons(vis, disc.centre, r)
            fewest = min(fewest, len(th))
            tan_err.extend(abs(h.curvature * r - 1.0) for h in th)
    return np.asarray(arc_err), np.asarray(arc_kr), np.asarray(tan_err), fewest


CASES = [(720, 0.3, 3.0), (720, 0.5, 2.0), (720, 1.0, 1.0), (1080, 0.3, 1.0), (1080, 0.75, 3.0), (1080, 1.0, 2.0)]


def test_disc_curvature_under_rplidar_noise_meets_the_issue_bars():
    # Issue bars: |kappa r - 1| <= 0.2 at >= 90 % of the middle 80 % of the arc and at the
    # tangent horizons, the sign right in >= 98 % of samples.
    err, kr, tan, fewest = _disc_errors(CASES, LidarNoise.rplidar(), np.random.default_rng(17))
    assert np.mean(err <= 0.2) >= 0.9
    assert np.mean(kr > 0) >= 0.98
    assert fewest >= 1 and tan.size >= len(CASES) * 2
    assert np.mean(tan <= 0.2) >= 0.9


def test_noise_free_tangent_horizons_carry_the_disc_curvature_within_5_percent():
    # Random bearings and sensor yaws: grazing views where an extra edge cuts the piece
    # next to the tangent short come up among them (the paper's method gave kappa = 0 there).
    rng = np.random.default_rng(5)
    cases = [(n, r, d) for n in (720, 1080) for r in (0.3, 1.0) for d in (1.0, 3.0)]
    err, _, tan, fewest = _disc_errors(cases, None, rng, draws=3)
    assert fewest >= 2  # both tangents of every disc are horizons
    assert np.max(tan) <= 0.05
    assert np.max(err) <= 0.01


def test_curvature_error_follows_the_noise():
    # The same poses with the noise scaled: exact scans give the curvature to rounding,
    # the rplidar noise to a few percent, four times that noise to more.
    med = {}
    for scale in (0.0, 1.0, 4.0):
        noise = None if scale == 0.0 else LidarNoise.gaussian(0.002 * scale, 0.01 * scale)
        err, _, _, _ = _disc_errors(CASES, noise, np.random.default_rng(3))
        med[scale] = float(np.median(err))
    assert med[0.0] < 1e-3
    assert med[0.0] < med[1.0] < med[4.0]
    assert med[1.0] <= 0.1


@pytest.mark.parametrize("noisy", [False, True])
def test_ellipse_curvature_along_the_arc(noisy):
    # Semi-axes 0.8 and 0.4 m (curvature 0.625 to 5 /m) seen from 2.8 m, 1080 beams: the
    # median relative error on the middle 80 % of the visible samples. Exact scans: 5 % (the
    # window's bias where the curvature changes); rplidar: 17 % measured, 0.3 allowed.
    rng = np.random.default_rng(11)
    noise = LidarNoise.rplidar() if noisy else None
    t = np.linspace(-math.pi, math.pi, 20001)
    errs = []
    for _ in range(4):
        a = rng.uniform(-math.pi, math.pi)
        el = Ellipse((2.8 * math.cos(a), 2.8 * math.sin(a)), 0.8, 0.4, float(rng.uniform(0, math.pi)))
        vis = visibility(lidar_scan([el], (0.0, 0.0), 1080, noise, rng), _config(1080, noise))
        pts = vis.originators
        on = np.flatnonzero(np.isfinite(pts[:, 0]) & (np.hypot(pts[:, 0], pts[:, 1]) < 4.0))
        mid = on[int(0.1 * on.size): int(0.9 * on.size)]
        c, s = math.cos(el.angle), math.sin(el.angle)
        u, v = el.a * np.cos(t), el.b * np.sin(t)
        curve = np.column_stack((u * c - v * s + el.centre[0], u * s + v * c + el.centre[1]))
        near = curve[np.argmin(((curve[None] - pts[mid][:, None]) ** 2).sum(-1), axis=1)]
        errs.extend(np.abs(vis.curvature[mid] / el.curvature_at(near) - 1.0))
    assert np.median(errs) <= (0.3 if noisy else 0.1)
    assert np.mean(np.asarray(errs) <= 0.5) >= (0.75 if noisy else 0.95)


@pytest.mark.parametrize("noisy", [False, True])
def test_square_faces_are_flat_and_its_corners_are_horizons(noisy):
    # A 1.2 m square turned at random 1.5-2.5 m away, 720 beams: |kappa| <= 0.2 / m on the
    # faces (the issue's bar; the originators within 10 cm of a corner aside), and a
    # horizon within 2 bins of each of the two silhouette corners. Exact scans: every
    # face originator. rplidar: 0.90-0.98 of them over seeds 24-31 (a face seen at a
    # grazing angle holds fewer originators than the noise's window, which then spans the
    # corner), so 0.85 here; the bench has the pooled figure.
    rng = np.random.default_rng(23 + noisy)
    noise = LidarNoise.rplidar() if noisy else None
    cfg = _config(720, noise)
    flat, corner_miss = [], 0
    for _ in range(6):
        a, dist = rng.uniform(-math.pi, math.pi), rng.uniform(1.5, 2.5)
        centre = np.array([dist * math.cos(a), dist * math.sin(a)])
        walls = square(tuple(centre), 1.2, float(rng.uniform(0, math.pi / 2)))
        vis = visibility(lidar_scan(walls, (0.0, 0.0), 720, noise, rng), cfg)
        pts = vis.originators
        for w in walls:
            p, q = np.asarray(w.a), np.asarray(w.b)
            e = (q - p) / 1.2
            along = (pts - p) @ e
            off = np.abs((pts - p) @ np.array([-e[1], e[0]]))
            on = np.isfinite(pts[:, 0]) & (off < 0.05) & (along > 0.1) & (along < 1.1)
            flat.extend(np.abs(vis.curvature[on]))
        corners = np.array([w.a for w in walls])
        bearings = np.arctan2(corners[:, 1], corners[:, 0])
        rel = (bearings - math.atan2(centre[1], centre[0]) + np.pi) % (2 * np.pi) - np.pi
        for k in (int(np.argmin(rel)), int(np.argmax(rel))):  # the silhouette corners
            gaps = [abs((h.theta - bearings[k] + np.pi) % (2 * np.pi) - np.pi) for h in vis.horizons]
            corner_miss += not gaps or min(gaps) > 2 * vis.bin_width_rad
    assert len(flat) > 300
    assert np.mean(np.asarray(flat) <= 0.2) >= (0.85 if noisy else 1.0)
    assert corner_miss == 0


def test_a_long_wall_reads_straight_where_no_fit_finds_a_curve():
    """A 4 m wall 1-3 m away under the rplidar noise, 720 and 1080 beams: a window whose
    best line fits it within three noise deviations of its circle reads 0, so the wall's
    originators (its last 10 cm aside) keep |kappa| <= 0.2 / m, and none reads a curve
    tighter than 1 / m. Without that test the circles fitted to the noise alone read
    up to 2.8 / m at the 99th percentile of the pooled faces of the bench."""
    rng = np.random.default_rng(41)
    noise = LidarNoise.rplidar()
    ks = []
    for n_beams in (720, 1080):
        cfg = _config(n_beams, noise)
        for _ in range(6):
            a, dist = rng.uniform(-math.pi, math.pi), rng.uniform(1.0, 3.0)
            n = np.array([math.cos(a), math.sin(a)])
            t = np.array([-n[1], n[0]])
            wall = Wall(tuple(dist * n - 2.0 * t), tuple(dist * n + 2.0 * t))
            vis = visibility(lidar_scan([wall], (0.0, 0.0), n_beams, noise, rng,
                                        yaw=float(rng.uniform(-math.pi, math.pi))), cfg)
            pts = vis.originators
            along = (pts - (dist * n - 2.0 * t)) @ t
            on = np.isfinite(pts[:, 0]) & (np.abs(pts @ n - dist) < 0.1) & (along > 0.1) & (along < 3.9)
            ks.extend(np.abs(vis.curvature[on]))
    ks = np.asarray(ks)
    assert ks.size > 1000
    assert np.mean(ks <= 0.2) >= 0.99
    assert ks.max() <= 1.0
