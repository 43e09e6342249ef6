"""The boundary store's clearances against brute force and one k-d tree over all of its
points, as observations come and go."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from planning.boundary_store import RECENT_SHARE, BoundaryStore, lower_clearance_kernel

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
    rebuilt = 0
    for step in range(40):
        index = store.add(_arc(rng, int(rng.integers(5, 120))))
        if step % 9 == 8:  # a teammate's body return: points of an older scan leave
            old = int(rng.integers(0, index + 1))
            store.drop(old, rng.random(store.raw(old).shape[0]) < 0.5)
        old_rows = store._old_rows
        got = store.clearance(queries)
        rebuilt += store._old_rows != old_rows
        reps = store.points()
        np.testing.assert_array_equal(got, cKDTree(reps).query(queries)[0])  # bit for bit
        np.testing.assert_allclose(got, _brute(reps, queries), rtol=0, atol=1e-12)
        grid = store.clearance_grid(centres)
        want = np.minimum(_brute(reps, centres), store.grid_cap_m).reshape(store.ny, store.nx)
        np.testing.assert_allclose(grid, want, rtol=0, atol=1e-12)
    assert rebuilt >= 2  # the older tree was rebuilt along the way, not only at the start


def test_the_newer_tree_stays_below_its_share_of_the_older() -> None:
    rng = np.random.default_rng(3)
    store = BoundaryStore(BOUNDS, RES)
    q = rng.uniform(BOUNDS[:2], BOUNDS[2:], size=(10, 2))
    for _ in range(30):
        store.add(_arc(rng, 60))
        store.clearance(q)
        trees = store._clearance_trees()
        if len(trees) == 2:
            assert trees[1].n <= RECENT_SHARE * trees[0].n + 1e-9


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
