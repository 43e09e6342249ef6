"""Level-set visibility on a grid (eq. 5-7) and boundary reconstruction."""

from __future__ import annotations

import numpy as np
import pytest

from perception import (
    explored_mask,
    joint_phi,
    visibility,
    visibility_phi,
    visibility_xi,
    visible_boundaries,
)
from tests.perception.scenes import Circle, Wall, cast, make_scan, visible_truth

SHAPES = [
    Circle((0.3, 0.3), 0.25),
    Circle((-0.45, -0.35), 0.2),
    Wall((-0.7, 0.55), (-0.1, 0.75)),
]
MAX_RANGE = 1.4
XS = np.linspace(-1.2, 1.2, 161)
YS = np.linspace(-1.1, 1.1, 147)


def clear_nodes(vis, origin, pts):
    """Grid nodes safely away from the shadow boundary of ``origin`` (see test_visibility)."""
    d = pts - origin
    dist = np.hypot(d[:, 0], d[:, 1])
    ang = np.arctan2(d[:, 1], d[:, 0])
    exact = cast(SHAPES, origin, ang, MAX_RANGE)
    exact = np.where(np.isfinite(exact), exact, MAX_RANGE)
    probe = cast(SHAPES, origin, ang[:, None] + np.array([-2, 2]) * vis.bin_width_rad, MAX_RANGE)
    probe = np.where(np.isfinite(probe), probe, MAX_RANGE)
    smooth = np.all(np.abs(probe - exact[:, None]) < 0.05, axis=1)
    return smooth & (np.abs(exact - dist) > 1e-3)


def test_phi_has_the_sign_of_xi_and_is_bounded_by_it():
    origin = np.array([-0.1, 0.0])
    vis = visibility(make_scan(SHAPES, tuple(origin), 1080, max_range=MAX_RANGE))
    phi = visibility_phi(vis, XS, YS)
    xi = visibility_xi(vis, XS, YS)
    assert phi.shape == (YS.size, XS.size)
    np.testing.assert_array_equal(phi >= 0, xi >= 0)
    assert np.all(np.abs(phi) <= np.abs(xi) + 1e-15)
    # Across the shadow lines xi jumps, phi does not (up to about a grid cell).
    h = XS[1] - XS[0]
    jump_xi = max(np.abs(np.diff(xi, axis=0)).max(), np.abs(np.diff(xi, axis=1)).max())
    jump_phi = max(np.abs(np.diff(phi, axis=0)).max(), np.abs(np.diff(phi, axis=1)).max())
    assert jump_xi > 0.3
    assert jump_phi < 3 * h


def test_joint_visibility_is_the_union_of_the_visible_sets():
    origins = [np.array([-0.1, 0.0]), np.array([0.7, -0.5])]
    X, Y = np.meshgrid(XS, YS)
    pts = np.column_stack((X.ravel(), Y.ravel()))
    phis, truths, clears = [], [], []
    for o in origins:
        vis = visibility(make_scan(SHAPES, tuple(o), 1080, max_range=MAX_RANGE))
        phis.append(visibility_phi(vis, XS, YS))
        dist = np.hypot(*(pts - o).T)
        truths.append(visible_truth(SHAPES, o, pts) & (dist <= MAX_RANGE))
        clears.append(clear_nodes(vis, o, pts))
    joint = explored_mask(joint_phi(phis)).ravel()
    union = truths[0] | truths[1]
    clear = clears[0] & clears[1]
    assert clear.mean() > 0.9
    np.testing.assert_array_equal(joint[clear], union[clear])
    # The union is strictly larger than each set: the second vantage point adds area.
    assert union.sum() > 1.1 * max(truths[0].sum(), truths[1].sum())
    with pytest.raises(ValueError, match="phis\\[1\\]"):
        joint_phi([phis[0], phis[1][:-1]])


def test_grid_axes_are_validated():
    vis = visibility(make_scan(SHAPES, (0.0, 0.0), 360, max_range=MAX_RANGE))
    with pytest.raises(ValueError, match=r"xs\[2\]"):
        visibility_phi(vis, np.array([0.0, 1.0, 0.5]), YS)
    with pytest.raises(ValueError, match="uniformly"):
        visibility_phi(vis, np.array([0.0, 1.0, 3.0]), YS)


def test_boundaries_lie_on_the_obstacles():
    origin = (-0.1, 0.0)
    vis = visibility(make_scan(SHAPES, origin, 1080, max_range=MAX_RANGE))
    lines = visible_boundaries(vis)
    assert len(lines) >= 3
    on_something = []
    for line in lines:
        d = np.full(len(line), np.inf)
        for s in SHAPES:
            if isinstance(s, Circle):
                d = np.minimum(d, np.abs(np.hypot(*(line - s.centre).T) - s.radius))
            else:
                a, b = np.asarray(s.a), np.asarray(s.b)
                t = np.clip(((line - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
                d = np.minimum(d, np.hypot(*(line - (a + t[:, None] * (b - a))).T))
        on_something.append(d.max())
    assert max(on_something) < 1e-4
    # The disc nearest the observer is seen over most of its front half.
    disc = [ln for ln in lines if np.all(np.abs(np.hypot(*(ln - (0.3, 0.3)).T) - 0.25) < 1e-4)]
    assert len(disc) == 1
    assert len(disc[0]) > 50
