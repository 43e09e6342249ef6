"""The LIDAR reads true geometry through the configured noise model."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sim
from sim import LidarConfig
from tests.sim.helpers import box, circle, make_world
from worlds import Pose2

WALL_AT_M = (1.0, 2.5, 4.0)


@pytest.fixture(scope="module")
def wall_scene():
    """A wall whose face is the plane x = 4.5 m, and one tank that teleports around."""
    with sim.Scene(make_world(box("wall", 4.5, -4.0, 4.8, 4.0), half=6.0)) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        yield scene, tank


@pytest.mark.parametrize("d", WALL_AT_M)
def test_wall_at_d_reads_d_within_three_sigma(wall_scene, d, rng):
    scene, tank = wall_scene
    tank.teleport(Pose2(4.5 - d, 0.0, 0.0))
    cfg = LidarConfig.preset("rplidar", dropout=0.0)
    lidar = sim.Lidar(tank, cfg)
    centre = int(np.argmin(np.abs(lidar.angles)))
    reads = np.array([scene.scan([lidar], rng)[0].ranges[centre] for _ in range(200)])
    sigma = cfg.sigma_at(d)
    assert np.all(np.abs(reads - d) <= 5 * sigma)
    assert abs(reads[0] - d) <= 3 * sigma
    assert abs(reads.mean() - d) <= 3 * sigma / math.sqrt(reads.size)
    assert reads.std(ddof=1) == pytest.approx(sigma, rel=0.25)


def test_noise_mean_sigma_and_dropout_match_config(wall_scene, rng):
    scene, tank = wall_scene
    tank.teleport(Pose2(1.5, 0.0, 0.0))
    noisy = LidarConfig(n_beams=720, sigma_m=0.01, sigma_rel=0.01, dropout=0.1, max_range_m=20.0, min_range_m=0.0)
    ideal = LidarConfig(n_beams=720, max_range_m=20.0, min_range_m=0.0)
    ln, li = sim.Lidar(tank, noisy), sim.Lidar(tank, ideal)
    errs, dropped, total = [], 0, 0
    for _ in range(20):
        sn, si = scene.scan([ln, li], rng)
        ok = np.isfinite(si.ranges)
        total += int(ok.sum())
        dropped += int((ok & ~np.isfinite(sn.ranges)).sum())
        both = ok & np.isfinite(sn.ranges)
        errs.append((sn.ranges[both] - si.ranges[both]) / (noisy.sigma_m + noisy.sigma_rel * si.ranges[both]))
    z = np.concatenate(errs)
    n = z.size
    assert abs(z.mean()) <= 3.0 / math.sqrt(n)
    assert abs(z.std(ddof=1) - 1.0) <= 3.0 / math.sqrt(2 * n)
    rate = dropped / total
    assert abs(rate - 0.1) <= 3.0 * math.sqrt(0.1 * 0.9 / total)


def test_quantisation_and_range_window(wall_scene, rng):
    scene, tank = wall_scene
    tank.teleport(Pose2(2.0, 0.0, 0.0))
    q = LidarConfig(n_beams=360, quantum_m=0.05, max_range_m=20.0)
    s = scene.scan([sim.Lidar(tank, q)], rng)[0]
    r = s.ranges[np.isfinite(s.ranges)]
    assert r.size > 300
    np.testing.assert_allclose(r / 0.05, np.round(r / 0.05), atol=1e-9)
    short = LidarConfig(n_beams=360, max_range_m=2.0, min_range_m=0.0)
    s = scene.scan([sim.Lidar(tank, short)], rng)[0]
    centre = int(np.argmin(np.abs(s.angles)))
    assert not np.isfinite(s.ranges[centre])  # the wall is 2.5 m away, beyond 2 m
    assert np.all(s.ranges[np.isfinite(s.ranges)] <= 2.0)
    near = LidarConfig(n_beams=360, max_range_m=20.0, min_range_m=3.0)
    s = scene.scan([sim.Lidar(tank, near)], rng)[0]
    assert not np.isfinite(s.ranges[centre])  # 2.5 m < min range: no return
    assert np.all(s.ranges[np.isfinite(s.ranges)] >= 3.0)


@pytest.mark.parametrize("preset", ["ideal", "rplidar"])
def test_circle_hits_and_horizons_at_tangent_angles(preset, rng):
    r, dist = 0.5, 2.5
    world = make_world(circle("drum", dist, 0.0, r), half=6.0)
    with sim.Scene(world) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        cfg = LidarConfig.preset(preset, n_beams=720, dropout=0.0)
        s = scene.scan([sim.Lidar(tank, cfg)], rng)[0]
    on = np.isfinite(s.ranges) & (s.ranges < 4.0)  # the circle, not the wall 5.5 m behind
    pts = s.points()[on[s.hit]]
    resid = np.hypot(pts[:, 0] - dist, pts[:, 1]) - r
    sigma = cfg.sigma_at(dist) + 1e-3  # + tessellation and angular-jitter allowance
    assert np.all(np.abs(resid) <= 4 * sigma)
    idx = np.flatnonzero(on)
    assert np.all(np.diff(idx) == 1)  # one contiguous run of beams on the circle
    tangent = math.asin(r / dist)
    # One beam, plus three sigma of angular jitter: a jittered beam is cast off its nominal angle.
    spacing = cfg.beam_spacing_rad + 3 * cfg.jitter_rad
    first, last = s.angles[idx[0]], s.angles[idx[-1]]
    assert abs(first - (-tangent)) <= spacing
    assert abs(last - tangent) <= spacing
    # Range jumps (horizons) just outside the run: from the circle to the wall behind.
    assert s.ranges[idx[0] - 1] > 5.0 and s.ranges[idx[-1] + 1] > 5.0


def test_presets_and_bad_input():
    rp = LidarConfig.preset("rplidar")
    assert (rp.n_beams, rp.min_range_m, rp.max_range_m) == (360, 0.15, 12.0)
    assert rp.sigma_at(1.0) == pytest.approx(0.012)
    lim = LidarConfig.preset("limited")
    assert lim.n_beams < 100 and lim.max_range_m <= 4.0 and lim.dropout > rp.dropout
    ideal = LidarConfig.preset("ideal")
    assert not ideal.noisy and ideal.dropout == 0 and ideal.jitter_rad == 0
    with pytest.raises(ValueError, match="unknown lidar preset 'velodyne'"):
        LidarConfig.preset("velodyne")
    with pytest.raises(ValueError, match="LidarConfig.dropout"):
        LidarConfig(dropout=1.5)
    with pytest.raises(ValueError, match="min_range_m 5.0 must be below max_range_m 2.0"):
        LidarConfig(min_range_m=5.0, max_range_m=2.0)


def test_rate_gives_ten_scans_per_second_and_seeded_noise(wall_scene):
    scene, tank = wall_scene
    tank.teleport(Pose2(0.0, 0.0, 0.0))
    cfg = LidarConfig.preset("rplidar")
    runs = []
    for _ in range(2):
        lidar = sim.Lidar(tank, cfg)
        rng = np.random.default_rng(7)
        start = scene.tick
        scans = []
        for _ in range(240):
            if lidar.due(scene.time_s):
                scans.append(scene.scan([lidar], rng)[0])
            scene.step()
        runs.append(scans)
        assert len(scans) == 10
        ticks = [round(s.t_s / scene.dt_s) - start for s in scans]
        assert ticks == list(range(0, 240, 24)) or np.all(np.diff(ticks) == 24)
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a.ranges, b.ranges)
    assert not np.array_equal(runs[0][0].ranges, runs[0][1].ranges)


def test_sensor_pose_includes_mount_offset(wall_scene, rng):
    scene, tank = wall_scene
    tank.teleport(Pose2(1.0, 0.5, math.pi / 2))
    cfg = LidarConfig(n_beams=360, mount_x_m=0.1)
    s = scene.scan([sim.Lidar(tank, cfg)], rng)[0]
    np.testing.assert_allclose(s.pose, [1.0, 0.6, math.pi / 2], atol=1e-9)
    # Sensor-frame -pi/2 is world +x: the wall face at x = 4.5 m, 3.5 m from the sensor.
    k = int(np.argmin(np.abs(s.angles + math.pi / 2)))
    assert s.ranges[k] == pytest.approx(3.5, abs=1e-4)
    # Sensor-frame -pi is world -y: the domain wall at y = -6 m, 6.6 m from the sensor.
    assert s.angles[0] == -math.pi
    assert s.ranges[0] == pytest.approx(6.6, abs=1e-4)


def test_jittered_beams_never_start_inside_the_own_hull(rng):
    from sim.beams import HULL_MARGIN_M, JITTER_CLIP, BeamPlan, hull_exit

    with sim.Scene(make_world(half=5.0)) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.3))
        cfg = LidarConfig(n_beams=720, jitter_rad=math.radians(2.0), mount_x_m=0.05, max_range_m=20.0)
        lidar = sim.Lidar(tank, cfg)
        plan = BeamPlan([lidar])
        hl, hw = tank.config.length_m / 2, tank.config.width_m / 2
        reach = JITTER_CLIP * cfg.jitter_rad
        for d in np.linspace(-reach, reach, 41):
            exits = hull_exit(lidar.angles + d, hl, hw, cfg.mount_x_m)
            assert np.all(exits <= plan.start - HULL_MARGIN_M + 1e-12)
        # With heavy jitter the tank alone in its arena only ever sees the domain walls.
        for _ in range(5):
            s = scene.scan([lidar], rng)[0]
            assert s.ranges.min() >= 4.5  # walls are >= 4.8 m away; a self-hit would read < 0.3 m


def test_beam_kernels_match_their_plain_python_twins(rng):
    from sim.beam_kernels import measured_ranges, ray_segments

    counts = np.array([200, 120, 180])
    k, n = counts.size, int(counts.sum())
    offsets = np.concatenate(([0], np.cumsum(counts)))
    poses = np.column_stack((rng.uniform(-3, 3, k), rng.uniform(-3, 3, k), rng.uniform(-3, 3, k)))
    angles = rng.uniform(-math.pi, math.pi, n)
    jitter = np.array([0.01, 0.0, 0.01])
    eps = rng.standard_normal(n) * 2
    start = rng.uniform(0.1, 0.2, n)
    args = (offsets, poses, jitter, np.full(k, 6.0), np.full(k, 0.1), angles, np.cos(angles),
            np.sin(angles), eps, start, np.array([-4.0, -4.0, 4.0, 4.0]))
    outs = [(np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty(n), np.empty((n, 2)))
            for _ in range(2)]
    ray_segments(*args, *outs[0])
    ray_segments.py_func(*args, *outs[1])
    for a, b in zip(*outs):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    starts, ends, d1, wall, _ = outs[0]
    assert np.all(wall <= math.hypot(8, 8)) and np.all(d1 <= 6.0 + 1e-9)
    frac = np.where(rng.random(n) < 0.3, 1.0, rng.random(n))
    margs = (offsets, frac, start, d1, wall, np.full(k, 0.15), np.full(k, 6.0), np.array([0.01, 0.0, 0.01]),
             np.array([0.01, 0.0, 0.0]), np.array([0.01, 0.0, 0.0]), np.array([0.1, 0.5, 0.0]),
             rng.standard_normal(n), rng.random(n) < 0.3)
    got, ref = np.empty(n), np.empty(n)
    measured_ranges(*margs, got)
    measured_ranges.py_func(*margs, ref)
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(ref))
    np.testing.assert_allclose(got[np.isfinite(got)], ref[np.isfinite(ref)], rtol=1e-12)
    assert 0.05 < np.mean(~np.isfinite(got)) < 0.9
    # Lidar 1 has no noise: its returns are the true ranges, exactly.
    lo, hi = offsets[1], offsets[2]
    true = start + frac * (d1 - start)
    hit = (frac[lo:hi] < 1.0) & np.isfinite(got[lo:hi])
    np.testing.assert_array_equal(got[lo:hi][hit], true[lo:hi][hit])


def _dropped_by_gaps(exponentials, counts, dropout):
    """Reference for the dropout draws: lidar by lidar, the beams kept before each drop are
    ``floor(E / -log1p(-p))``, until a gap runs past the lidar's last beam."""
    out, e = [], iter(exponentials)
    for m, p in zip(counts, dropout):
        mask = np.zeros(m, dtype=bool)
        if p > 0:
            i = 0
            while (x := next(e) / -math.log1p(-p)) < m - i:
                i += int(x)
                mask[i] = True
                i += 1
        out.append(mask)
    return np.concatenate(out)


def test_scan_draws_are_numpys_own_draws_in_the_documented_order(rng):
    """The compiled draws consume the generator exactly as numpy's draws in the order of
    :mod:`sim.beams` (jitter normals, noise normals, dropout gaps), fill in the same numbers
    bit for bit, and leave the beams of lidars without jitter, noise or dropout alone."""
    from sim.beam_kernels import draw_scan_noise

    counts = rng.integers(50, 400, 7)
    offsets = np.concatenate(([0], np.cumsum(counts)))
    n = int(offsets[-1])
    jittered, noisy = rng.random(7) < 0.5, rng.random(7) < 0.6
    dropout = np.where(rng.random(7) < 0.5, 0.05, 0.0)
    masks = [np.repeat(m, counts) for m in (jittered, noisy, dropout > 0)]
    assert all(m.any() and not m.all() for m in masks)
    seed = int(rng.integers(2**63))
    for fn in (draw_scan_noise, draw_scan_noise.py_func):
        ours, ref = np.random.default_rng(seed), np.random.default_rng(seed)
        eps_j, eps_n = np.full(n, -7.0), np.full(n, -7.0)
        dropped = np.ones(n, dtype=bool)  # beams of lidars without dropout must stay True
        fn(ours, offsets, jittered, noisy, dropout, eps_j, eps_n, dropped)
        for mask, out in zip(masks[:2], (eps_j, eps_n)):
            np.testing.assert_array_equal(out[mask], ref.standard_normal(int(mask.sum())))
            assert np.all(out[~mask] == -7.0)
        assert np.all(dropped[~masks[2]])
        n_draws = int(dropped[masks[2]].sum()) + int((dropout > 0).sum())
        want = _dropped_by_gaps(ref.standard_exponential(n_draws), counts, dropout)
        np.testing.assert_array_equal(dropped[masks[2]], want[masks[2]])
        assert ours.bit_generator.state == ref.bit_generator.state


@pytest.mark.parametrize("p", [0.01, 0.3, 0.9, 1.0])
def test_dropout_gaps_give_independent_bernoulli_beams(p, rng):
    """Dropped beams drawn by geometric gaps: every beam (the first and last of each lidar
    too) drops with probability p, and neighbours independently (the pair rate is p^2,
    across a lidar boundary too); all within four standard errors."""
    from sim.beam_kernels import draw_scan_noise

    counts = np.array([60, 60, 60])
    offsets = np.concatenate(([0], np.cumsum(counts)))
    n, scans = int(offsets[-1]), 4000
    eps = np.zeros(n)
    hits = np.empty((scans, n), dtype=bool)
    dropped = np.zeros(n, dtype=bool)
    flags = np.zeros(3, dtype=bool)
    for k in range(scans):
        draw_scan_noise(rng, offsets, flags, flags, np.full(3, p), eps, eps, dropped)
        hits[k] = dropped

    def within(observed: np.ndarray, q: float, m: int) -> bool:
        return bool(np.all(np.abs(observed - q) <= 4 * math.sqrt(q * (1 - q) / m) + 1e-12))

    assert within(np.array([hits.mean()]), p, hits.size)
    edges = np.concatenate((offsets[:-1], offsets[1:] - 1))
    assert within(hits[:, edges].mean(axis=0), p, scans)
    pairs = hits[:, :-1] & hits[:, 1:]
    # Overlapping pairs are correlated: their mean varies up to twice as much as that of
    # as many independent pairs; a quarter of the count is a safe one.
    assert within(np.array([pairs.mean()]), p * p, pairs.size // 4)
    assert within(pairs[:, offsets[1:-1] - 1].mean(axis=0), p * p, scans)


def test_jittered_beams_point_along_the_jittered_angle(rng):
    """Small jitter turns the nominal direction by series for cos and sin, large jitter
    takes a cosine and a sine: both give the direction of the jittered angle to rounding."""
    from sim.beam_kernels import JITTER_CLIP, SMALL_JITTER_RAD, ray_segments

    n = 4000
    yaw = 0.7
    angles = rng.uniform(-math.pi, math.pi, n)
    # Jitter sigmas on both sides of the switch, and draws out to past the clip.
    jitter = rng.choice([math.radians(0.1), math.radians(0.5), SMALL_JITTER_RAD / JITTER_CLIP,
                         math.radians(3.0)], n)
    eps = rng.uniform(-1.2 * JITTER_CLIP, 1.2 * JITTER_CLIP, n)
    start = np.full(n, 0.2)
    starts, ends, d1, wall, dirs = (np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty(n),
                                    np.empty((n, 2)))
    # One lidar per sigma, all at the same pose: the beams sorted by sigma.
    order = np.argsort(jitter, kind="stable")
    angles, jitter, eps = angles[order], jitter[order], eps[order]
    sigmas, counts = np.unique(jitter, return_counts=True)
    k = sigmas.size
    ray_segments(np.concatenate(([0], np.cumsum(counts))), np.tile([0.5, -0.3, yaw], (k, 1)), sigmas,
                 np.full(k, 6.0), np.full(k, 0.1), angles, np.cos(angles), np.sin(angles), eps, start,
                 np.array([-8.0, -8.0, 8.0, 8.0]), starts, ends, d1, wall, dirs)
    a = angles + yaw + jitter * np.clip(eps, -JITTER_CLIP, JITTER_CLIP)
    # the directions written out are those of the jittered angles, and those the segments run along
    np.testing.assert_allclose(dirs[:, 0], np.cos(a), atol=1e-15)
    np.testing.assert_allclose(dirs[:, 1], np.sin(a), atol=1e-15)
    np.testing.assert_allclose(ends[:, :2], starts[:, :2] + (d1 - start)[:, None] * dirs, atol=1e-14)
    u = (ends[:, :2] - starts[:, :2]) / (d1 - start)[:, None]
    small = np.abs(jitter * np.clip(eps, -JITTER_CLIP, JITTER_CLIP)) < SMALL_JITTER_RAD
    assert 0.3 < small.mean() < 0.95  # both branches are exercised
    np.testing.assert_allclose(u[:, 0], np.cos(a), atol=1e-12)
    np.testing.assert_allclose(u[:, 1], np.sin(a), atol=1e-12)
    # The start points themselves (no division) agree to a few ulps.
    np.testing.assert_allclose(starts[:, 0], 0.5 + 0.2 * np.cos(a), atol=4e-16 * 8)
    np.testing.assert_allclose(starts[:, 1], -0.3 + 0.2 * np.sin(a), atol=4e-16 * 8)


def test_lidar_mount_must_see_the_obstacles_and_sit_inside_the_chassis(wall_scene):
    _, tank = wall_scene
    with pytest.raises(ValueError, match="above the obstacles"):
        sim.Lidar(tank, LidarConfig(height_m=0.6))
    with pytest.raises(ValueError, match="outside tank 0's chassis"):
        sim.Lidar(tank, LidarConfig(mount_x_m=0.2))
