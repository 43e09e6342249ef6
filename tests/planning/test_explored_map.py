"""ExploredMap: union by max, masks, exact queries, grid helpers, monotone growth."""

from __future__ import annotations

import numpy as np
import pytest

from perception import Scan, VisibilityConfig, visibility
from planning import ExploredMap
from planning.boundary_store import GRID_CLEARANCE_CAP_M
from tests.planning.conftest import FAST_VIS, Scene


def _vis(scene: Scene, pose):
    return visibility(scene.sensor(360)(0, np.asarray(pose, dtype=float)), FAST_VIS)


def test_phi_is_max_of_xi_and_masks_partition(circle_scene):
    m = ExploredMap(circle_scene.domain, 0.1)
    v1 = _vis(circle_scene, (-1.2, -1.2, 0.0))
    v2 = _vis(circle_scene, (1.2, 1.2, 0.0))
    m.add(v1)
    m.add(v2)
    c = m.cell_centres().reshape(-1, 2)
    expect = np.maximum(v1.xi(c), v2.xi(c)).reshape(m.shape)
    assert np.allclose(m.phi, expect)
    total = m.free_mask.astype(int) + m.occupied_mask.astype(int) + m.unknown_mask.astype(int)
    assert np.all(total == 1)
    # the disc's interior is never seen; a cell in front of observer 1 is free
    assert m.unknown_mask[tuple(m.cell_of([[0.0, 0.0]])[0])]
    assert m.free_mask[tuple(m.cell_of([[-1.0, -1.0]])[0])]
    assert m.occupied_mask[tuple(m.cell_of([[-0.36, -0.36]])[0])]


def test_is_seen_exact_and_clearance(circle_scene):
    m = ExploredMap(circle_scene.domain, 0.1)
    m.add(_vis(circle_scene, (0.0, -1.5, 0.0)))
    pts = np.array([[0.0, -1.0], [0.0, 1.0], [0.0, -0.6]])
    assert m.is_seen(pts).tolist() == [True, False, True]
    # nearest reconstructed boundary point of (0, -1) is the disc's front at (0, -0.5)
    assert m.clearance(pts[:1])[0] == pytest.approx(0.5, abs=0.02)
    assert m.explored_fraction() > 0.3


def test_clearance_grid_is_capped_unless_a_larger_distance_is_asked(circle_scene):
    m = ExploredMap(circle_scene.domain, 0.05)
    m.add(_vis(circle_scene, (0.0, -1.5, 0.0)))
    exact = m.clearance(m.cell_centres().reshape(-1, 2)).reshape(m.shape)
    assert exact.max() > 2 * GRID_CLEARANCE_CAP_M  # the map reaches past the cap
    np.testing.assert_allclose(m.clearance_grid(), np.minimum(exact, GRID_CLEARANCE_CAP_M), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(m.clearance_grid(exact_to_m=GRID_CLEARANCE_CAP_M), exact)
    # so a traversable test past the cap is still exact
    need = GRID_CLEARANCE_CAP_M + 0.2
    np.testing.assert_array_equal(m.traversable_mask(need), m.free_mask & (exact >= need) & (m.wall_distance() >= need))


def test_grid_helpers_round_trip():
    m = ExploredMap((-1.0, -2.0, 3.0, 2.0), 0.25)
    assert m.shape == (16, 16)
    cells = np.array([[0, 0], [15, 15], [3, 7]])
    assert np.array_equal(m.cell_of(m.centre_of(cells)), cells)
    assert m.in_bounds(np.array([[0.0, 0.0], [3.1, 0.0]])).tolist() == [True, False]


def test_map_never_shrinks_along_a_run(circle_scene):
    """phi, the occupied cells and the explored cells (free or occupied) only grow.

    A free cell may turn occupied when a later scan puts a boundary point in it, so the free
    mask alone is not monotone; what has been explored never becomes unknown again.
    """
    m = ExploredMap(circle_scene.domain, 0.1)
    prev_phi = m.phi.copy()
    prev_occ = m.occupied_mask
    prev_explored = ~m.unknown_mask
    for pose in [(-1.5, -1.5, 0), (1.5, -1.5, 0), (1.5, 1.5, 0), (-1.5, 1.5, 0)]:
        m.add(_vis(circle_scene, pose))
        assert np.all(m.phi >= prev_phi)
        assert np.all(m.occupied_mask >= prev_occ)
        assert np.all(~m.unknown_mask >= prev_explored)
        prev_phi, prev_occ, prev_explored = m.phi.copy(), m.occupied_mask, ~m.unknown_mask


@pytest.mark.parametrize("bounds", [(0, 0, 0, 1), (0, 0, 1), (0, 0, float("nan"), 1)])
def test_bad_bounds_raise(bounds):
    with pytest.raises(ValueError, match="bounds"):
        ExploredMap(bounds, 0.1)


def test_bad_resolution_raises():
    with pytest.raises(ValueError, match="resolution_m"):
        ExploredMap((0, 0, 1, 1), 0.0)


def test_horizon_seen_once_observed_from_round_the_disc(circle_scene):
    m = ExploredMap(circle_scene.domain, 0.1)
    v1 = _vis(circle_scene, (0.0, -1.5, 0.0))
    m.add(v1)
    disc = [h for h in v1.horizons if np.hypot(*h.near) < 0.52]
    assert len(disc) == 2
    assert not any(m.horizon_seen(v1, h) for h in disc)
    # from the east, the disc's east flank (behind the eastern horizon) comes into view
    m.add(_vis(circle_scene, (1.5, 0.0, 0.0)))
    east = max(disc, key=lambda h: h.near[0])
    west = min(disc, key=lambda h: h.near[0])
    assert m.horizon_seen(v1, east) and not m.horizon_seen(v1, west)


def test_horizon_with_an_unseen_sliver_between_it_and_seen_hidden_surface_stays_unseen():
    """A scan far round a disc shows hidden surface 0.17 m behind a horizon, but a third disc
    shadowed the stretch between (seed 0 of the fifty-layout test): the horizon is not seen
    until a scan shows that stretch too."""
    from planning.edge_book import EdgeBook
    from planning.horizon_sides import gap_depth, hidden_points, hidden_side_seen

    scene = Scene(discs=[(-0.5566, -1.1098, 0.3411), (0.9543, 0.2465, 0.3940),
                         (-1.1489, 0.8258, 0.3948), (-0.0370, 1.0181, 0.2431)])
    sliver = np.array([[-0.863, 1.098]])  # on the third disc, behind the horizon
    for extra, seen in [(None, False), ((-0.5, 1.5, 0.0), True)]:
        m = ExploredMap(scene.domain, 0.1)
        for x, y in [(1.5192, -0.4977), (1.5431, 0.9507), (0.1551, 0.6756), (-0.5463, 0.2590),
                     (-1.8322, 0.2423)]:
            m.add(_vis(scene, (x, y, 0.0)))
        vx = _vis(scene, (-1.6024, 1.6112, 0.0))
        own = m.add(vx)
        if extra is not None:
            m.add(_vis(scene, extra))
        h = min(vx.horizons, key=lambda h: float(np.hypot(*(np.asarray(h.near) - [-1.0, 1.19]))))
        assert np.hypot(*(np.asarray(h.near) - [-1.0067, 1.1941])) < 0.01
        pts = m.boundary_near(h.near, 0.2, exclude=own)
        hidden = hidden_points(vx, h, pts, 0.2, 0.02)
        # some hidden surface is seen either way: the old test alone called the horizon seen
        assert hidden_side_seen(vx, h, pts, 0.2, 0.02)
        tol = EdgeBook(m, 0.2, 0.1, 0.02).gap_tol(vx)
        assert tol == pytest.approx(np.radians(1.0) * np.hypot(4.0, 4.0) + 0.02)
        depth = gap_depth(m, h.near, hidden)
        if seen:  # the depth is taken on the binned rho: within a bin's arc (1.7 cm at 1 m) of 0
            assert depth < 0.02 and m.xi(sliver)[0] > -0.01
        else:
            assert depth > tol + 0.05 and m.xi(sliver)[0] < -0.15
        assert m.horizon_seen(vx, h, radius_m=0.2) == seen


def _noisy_vis(scene: Scene, pose, rng: np.random.Generator):
    """A 1080-beam scan with the ``rplidar`` range noise (2 mm + 1 % of the range)."""
    angles = np.linspace(-np.pi, np.pi, 1080, endpoint=False)
    pose = np.asarray(pose, dtype=float)
    r = scene.cast(pose[:2], angles + pose[2])
    r = r + rng.normal(size=r.size) * (0.002 + 0.01 * r)
    cfg = VisibilityConfig(noise_sigma_m=0.002, noise_sigma_rel=0.01)
    return visibility(Scan(angles=angles, ranges=r, pose=pose), cfg)


def test_noisy_rescans_from_the_same_place_do_not_see_behind_a_horizon(circle_scene):
    """Range noise puts points behind the surface they lie on. Scanning the disc again from
    where its horizons were found sees neither hidden side: such points are seen from the
    horizon's own grazing line, not from outside the hidden surface, and are no evidence
    (with hidden points alone and the fixed 2 cm shadow tolerance, 18 of these 24 tests
    said seen); a scan from the east still shows the hidden side of the east horizon and
    not of the west one."""
    from planning.edge_book import EdgeBook

    tangents = [np.array([0.4714, -0.1667]), np.array([-0.4714, -0.1667])]  # from (0, -1.5)
    fixed_only = default = east_seen = west_seen = 0
    seeds = range(12)
    for seed in seeds:
        rng = np.random.default_rng(seed)
        m = ExploredMap(circle_scene.domain, 0.05)
        v1 = _noisy_vis(circle_scene, (0.0, -1.5, 0.0), rng)
        m.add(v1)
        east, west = (min(v1.horizons, key=lambda h, t=t: np.hypot(*(np.asarray(h.near) - t))) for t in tangents)
        assert np.hypot(*(np.asarray(east.near) - tangents[0])) < 0.1
        for _ in range(2):
            m.add(_noisy_vis(circle_scene, (0.0, -1.5, 0.0), rng))
        fixed_only += sum(m.horizon_seen(v1, h, radius_m=0.2, tol_sigmas=0.0) for h in (east, west))
        default += sum(m.horizon_seen(v1, h, radius_m=0.2) for h in (east, west))
        m.add(_noisy_vis(circle_scene, (1.5, 0.0, 0.0), rng))
        east_seen += m.horizon_seen(v1, east, radius_m=0.2)
        west_seen += m.horizon_seen(v1, west, radius_m=0.2)
    # 24 tests each way (measured: 1 with the fixed tolerance alone, 0 with the default)
    assert fixed_only <= 2 and default <= 1
    assert east_seen >= 10 and west_seen <= 2  # of 12 (measured: 12 and 1)
    # the tolerance itself: the fixed floor, or 4 sigma of the noise at the point's range,
    # at most a quarter of the probe radius
    book = EdgeBook(ExploredMap(circle_scene.domain, 0.05), 1.0, 0.1, 0.02)
    assert book.shadow_tol(v1, np.array([0.0, 0.0])) == pytest.approx(4.0 * (0.002 + 0.01 * 1.5))
    assert book.shadow_tol(v1, np.array([0.0, -1.4])) == pytest.approx(0.02)
    assert EdgeBook(book.emap, 0.2, 0.1, 0.02).shadow_tol(v1, np.array([0.0, 0.0])) == pytest.approx(0.05)
    exact = _vis(circle_scene, (0.0, -1.5, 0.0))
    assert book.shadow_tol(exact, np.array([0.0, 0.0])) == pytest.approx(0.02)


def test_binned_joint_xi_agrees_with_the_visibility_functions(circle_scene):
    """The compiled joint indicator (eq. 3 with eq. 2's bins) equals the max of the
    binned indicators computed one visibility at a time, and the ENO one away from the
    shadow lines; the kernel equals its Python twin."""
    from planning.visibility_stack import joint_xi_kernel

    m = ExploredMap(circle_scene.domain, 0.1)
    views = [_vis(circle_scene, pose) for pose in [(-1.5, -1.5, 0), (1.5, -1.2, 0), (0.2, 1.6, 0)]]
    for v in views:
        m.add(v)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.9, 1.9, size=(400, 2))
    width = 2 * np.pi / views[0].n_bins

    def binned(v, p):
        d = p - v.origin
        b = np.floor((np.arctan2(d[:, 1], d[:, 0]) + np.pi) / width).astype(int) % v.n_bins
        return v.rho_tv[b] - np.hypot(*d.T)

    expect = np.max([binned(v, pts) for v in views], axis=0)
    assert np.allclose(m.xi_binned(pts), expect, atol=1e-12)
    assert np.allclose(m.xi_binned(pts, exclude=1), np.maximum(binned(views[0], pts), binned(views[2], pts)))
    # away from jumps (the two agree to well within a bin's arc at 2 m on most points)
    close = np.abs(m.xi_binned(pts) - m.xi(pts)) < 2 * width * 2.0
    assert close.mean() > 0.9
    fast = np.empty(pts.shape[0])
    slow = np.empty(pts.shape[0])
    stack = m._stacks[views[0].n_bins]
    joint_xi_kernel(pts, stack._origins, stack._rho, stack.n, -1, fast)
    joint_xi_kernel.py_func(pts, stack._origins, stack._rho, stack.n, -1, slow)
    assert np.array_equal(fast, slow)


def test_open_unknown_is_only_where_surface_can_still_hide(circle_scene):
    """Seen from below, the disc's front walls its inside off from free space, while its
    flanks' shadows are unknown space open to free space; seen from four sides, no
    unknown cell touches free space anywhere round the disc."""
    r = circle_scene.discs[0][2]
    m = ExploredMap(circle_scene.domain, 0.05)
    m.add(_vis(circle_scene, (0.0, -1.5, 0.0)))
    front = np.array([0.0, -r])
    flank = np.array([r, 0.1])  # just past the tangent point, in the cast shadow
    assert not m.open_unknown_near(front, 0.1)
    assert m.open_unknown_near(flank, 0.1)
    for pose in [(1.5, 0.0, 0.0), (0.0, 1.5, 0.0), (-1.5, 0.0, 0.0)]:
        m.add(_vis(circle_scene, pose))
    angles = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    round_disc = r * np.column_stack((np.cos(angles), np.sin(angles)))
    assert not any(m.open_unknown_near(p, 0.1) for p in round_disc)
