"""The boundary store's clearances against brute force and one k-d tree over all of its
points, as observations come and go; the kernels against their Python twins."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from planning.boundary_kernels import ball_kernel, lower_clearance_kernel, nearest_kernel
from planning.boundary_store import BoundaryStore

BOUNDS = (-2.0, -1.0, 3.0, 2.5)
RES = 0.05


def _centres(store: BoundaryStore) -> np.ndarray:
    xs = BOUNDS[0] + (np.arange(store.nx) + 0.5) * RES
    ys = BOUNDS[1] + (np.arange(store.ny) + 0.5) * RES
    xx, yy = np.meshgrid(xs, ys)
    return np.stack((xx, yy), axis=-1).reshape(-1, 2)


def _brute(reps: np.ndarray, pts: np.ndarray) -> np.ndarray:
    if reps.shape[0] == 0:
        return np.full(pts.shape[0], np.inf)
    return np.min(np.hypot(pts[:, None, 0] - reps[None, :, 0], pts[:, None, 1] - reps[None, :, 1]), axis=1)


def _arc(rng: np.random.Generator, k: int) -> np.ndarray:
    """``(k, 2)`` points on a random arc inside the bounds (a scan's hits, in order)."""
    c = rng.uniform([-1.5, -0.5], [2.5, 2.0])
    r = rng.uniform(0.1, 0.6)
    a = rng.uniform(0.0, 2 * np.pi) + np.linspace(0.0, rng.uniform(0.5, 3.0), k)
    return c + r * np.stack((np.cos(a), np.sin(a)), axis=1)


def test_clearance_and_grid_equal_brute_force_as_scans_arrive_and_points_leave() -> None:
    rng = np.random.default_rng(7)
    store = BoundaryStore(BOUNDS, RES)
    centres = _centres(store)
    queries = rng.uniform(BOUNDS[:2], BOUNDS[2:], size=(300, 2))
    assert np.all(np.isinf(store.clearance(queries)))
    for step in range(40):
        index = store.add(_arc(rng, int(rng.integers(5, 120))))
        if step % 9 == 8:  # a teammate's body return: points of an older scan leave
            old = int(rng.integers(0, index + 1))
            store.drop(old, rng.random(store.raw(old).shape[0]) < 0.5)
        got = store.clearance(queries)
        reps = store.points()
        np.testing.assert_array_equal(got, cKDTree(reps).query(queries)[0])  # bit for bit
        np.testing.assert_allclose(got, _brute(reps, queries), rtol=0, atol=1e-12)
        grid = store.clearance_grid(centres)
        want = np.minimum(_brute(reps, centres), store.grid_cap_m).reshape(store.ny, store.nx)
        np.testing.assert_allclose(grid, want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("bucket_m", [0.01, 0.2, 10.0])
def test_clearance_off_the_buckets_and_far_from_every_point(bucket_m: float) -> None:
    """Points off the arena (a noisy return past a wall), queries far outside it, buckets
    smaller than the spacing and larger than the arena: still the k-d tree's numbers."""
    rng = np.random.default_rng(5)
    store = BoundaryStore(BOUNDS, RES, bucket_m=bucket_m)
    for _ in range(6):
        store.add(_arc(rng, 40))
    store.add(np.array([[-2.3, 0.0], [3.0, 2.5], [3.2, 3.1], [0.0, -1.0], [-40.0, 1.0]]))
    assert store._off_buckets.size >= 1  # at least the one 38 m out is off every bucket
    queries = np.vstack([rng.uniform([-8.0, -7.0], [9.0, 8.0], size=(400, 2)), store.points()[:20]])
    got = store.clearance(queries)
    np.testing.assert_array_equal(got, cKDTree(store.points()).query(queries)[0])
    assert np.all(got[-20:] == 0.0)
    with pytest.raises(ValueError, match="finite"):
        store.clearance(np.array([[np.nan, 0.0]]))


def test_nearest_and_ball_kernels_match_their_python_twins() -> None:
    rng = np.random.default_rng(2)
    store = BoundaryStore(BOUNDS, RES)
    for _ in range(5):
        store.add(_arc(rng, 50))
    store.drop(1, np.ones(store.raw(1).shape[0], bool))  # dead rows are skipped
    q = rng.uniform([-3.0, -2.0], [4.0, 3.5], size=(200, 2))
    args = (store._reps, store._rep_alive, store._bucket_head, store._bucket_next,
            store._off_buckets, *store._bucket_origin, store.bucket_m, store.bnx, store.bny)
    a, b = np.empty(200), np.empty(200)
    nearest_kernel(q, *args, a)
    nearest_kernel.py_func(q, *args, b)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, cKDTree(store.points()).query(q)[0])
    for p in q[:20]:
        rows = ball_kernel(p[0], p[1], 0.4, *args)
        np.testing.assert_array_equal(rows, ball_kernel.py_func(p[0], p[1], 0.4, *args))


@pytest.mark.parametrize("cap", [0.05, 0.3, 1.0])
def test_lower_clearance_kernel_matches_its_python_twin_and_the_disc(cap: float) -> None:
    rng = np.random.default_rng(11)
    store = BoundaryStore(BOUNDS, RES)
    centres = _centres(store).reshape(store.ny, store.nx, 2)
    pts = rng.uniform([-2.5, -1.5], [3.5, 3.0], size=(25, 2))  # some off the grid
    grid = np.full((store.ny, store.nx), cap)
    twin = grid.copy()
    lower_clearance_kernel(grid, centres, pts, BOUNDS[0], BOUNDS[1], RES, cap)
    lower_clearance_kernel.py_func(twin, centres, pts, BOUNDS[0], BOUNDS[1], RES, cap)
    np.testing.assert_array_equal(grid, twin)
    want = np.minimum(_brute(pts, centres.reshape(-1, 2)), cap).reshape(grid.shape)
    np.testing.assert_allclose(grid, want, rtol=0, atol=1e-12)
    assert (grid < cap).sum() > 0


def test_near_is_the_k_d_trees_ball_as_a_set_with_owners_and_exclusion() -> None:
    rng = np.random.default_rng(9)
    store = BoundaryStore(BOUNDS, RES)
    for _ in range(8):
        store.add(_arc(rng, 70))
    store.add(np.array([[-2.2, 0.3], [3.1, 2.6]]))  # off the arena
    store.drop(2, rng.random(store.raw(2).shape[0]) < 0.7)
    reps, owners = store.points(), store._rep_owner[store._live_rows()]
    tree = cKDTree(reps)
    for centre, radius in [((0.0, 0.5), 0.3), ((-2.1, 0.3), 0.15), ((3.0, 2.5), 0.2), ((1.0, 1.0), 0.0),
                           ((0.4, 0.9), 5.0)]:
        for exclude in (None, 3):
            pts, own = store.near(np.array(centre), radius, exclude)
            idx = np.array(tree.query_ball_point(centre, radius), dtype=np.int64)
            if exclude is not None:
                idx = idx[owners[idx] != exclude]
            order = np.lexsort(pts.T)
            want = np.lexsort(reps[idx].T)
            np.testing.assert_array_equal(pts[order], reps[idx][want])
            np.testing.assert_array_equal(own[order], owners[idx][want])
    assert store.near(np.array([0.4, 0.9]), 5.0)[0].shape[0] == reps.shape[0]  # the whole store
    with pytest.raises(ValueError, match="finite"):
        store.near(np.array([np.inf, 0.0]), 0.1)
