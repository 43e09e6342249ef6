"""Lines of sight over the grid: the compiled kernels against their Python twins."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.grid_rays import first_reach_kernel, view_mask, view_mask_kernel

BOUNDS = (-1.0, -1.0, 1.0, 1.0)
RES = 0.1


def _room() -> np.ndarray:
    """A 20 x 20 grid, clear but for a wall at columns 12-13 with a door at rows 9-10."""
    clear = np.ones((20, 20), dtype=bool)
    clear[:, 12:14] = False
    clear[9:11, 12:14] = True
    return clear


def test_view_stops_at_walls_and_sees_through_the_door():
    clear = _room()
    seen = view_mask(clear, np.array([-0.55, -0.05]), BOUNDS, RES, math.inf, 720)
    assert seen[9, 4]  # the origin's cell
    assert not seen[:, 12:14][~clear[:, 12:14]].any()  # never inside the wall
    assert seen[9:11, 16:].any()  # the far side, straight through the door
    assert not seen[0, 19] and not seen[19, 19]  # corners behind the wall
    # a range limit keeps the view near
    near = view_mask(clear, np.array([-0.55, -0.05]), BOUNDS, RES, 0.3, 720)
    assert near.sum() < seen.sum() and not near[:, 10:].any()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernels_equal_their_python_twins(seed):
    rng = np.random.default_rng(seed)
    clear = rng.random((24, 31)) > 0.15
    target = rng.random((24, 31)) > 0.97
    x0, y0 = float(rng.uniform(-0.9, 0.9)), float(rng.uniform(-0.9, 0.9))
    args = (x0, y0, -1.2, -1.0, 0.08, 97, 40)
    fast = np.zeros(clear.shape, dtype=bool)
    slow = np.zeros(clear.shape, dtype=bool)
    view_mask_kernel(clear, *args, fast)
    view_mask_kernel.py_func(clear, *args, slow)
    assert np.array_equal(fast, slow) and fast.any()
    assert first_reach_kernel(clear, target, *args) == first_reach_kernel.py_func(clear, target, *args)


def test_first_reach_finds_the_first_target_in_view_or_none():
    clear = _room()
    target = np.zeros_like(clear)
    target[9, 18] = True  # beyond the door, in line with it
    origin = np.array([-0.55, -0.05])
    from planning.grid_rays import first_reach
    assert first_reach(clear, target, origin, BOUNDS, RES, math.inf, 720) == (9, 18)
    hidden = np.zeros_like(clear)
    hidden[1, 18] = True  # behind the wall
    assert first_reach(clear, hidden, origin, BOUNDS, RES, math.inf, 720) is None
