"""The exact ray caster against hand-computed ranges and an independent shapely oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import worlds
from worlds.loader import parse_world

BOX_AND_NOTCH = """
domain = [-5, -5, 5, 5]
scale = 1.0
[[obstacles]]
kind = "box"
center = [2.0, 2.0]
size = [1.0, 1.0]
[[obstacles]]
name = "notched"
kind = "polygon"
# a block spanning x 1..3, y -3..-1 with a notch cut from its west face: 1..2 deep, y -2.25..-1.75
points = [[1, -3], [3, -3], [3, -1], [1, -1], [1, -1.75], [2, -1.75], [2, -2.25], [1, -2.25]]
[[obstacles]]
kind = "circle"
center = [-3.0, 0.0]
radius = 0.5
[[starts]]
x = 0
y = 0
"""


@pytest.fixture(scope="module")
def world():
    return parse_world(BOX_AND_NOTCH, source="hand.toml")


def test_circle_analytic(world):
    # along -x the ray meets the circle centred 3 m away, radius 0.5: 2.5 m
    assert worlds.raycast(world, (0, 0), [math.pi])[0] == pytest.approx(2.5, abs=1e-9)
    # off-axis: the chord formula d cos(a) - sqrt(r^2 - d^2 sin^2(a))
    a = math.pi - 0.1
    expected = 3 * math.cos(0.1) - math.sqrt(0.25 - 9 * math.sin(0.1) ** 2)
    assert worlds.raycast(world, (0, 0), [a])[0] == pytest.approx(expected, abs=1e-9)
    # tangent-missing ray (sin a > r / d) passes by and reaches the west wall at x = -5
    a = math.pi - 0.2
    assert worlds.raycast(world, (0, 0), [a])[0] == pytest.approx(5 / math.cos(0.2), abs=1e-9)


def test_box_corner_exactly(world):
    # the ray at 45 deg hits the box's corner (1.5, 1.5) exactly
    assert worlds.raycast(world, (0, 0), [math.pi / 4])[0] == pytest.approx(1.5 * math.sqrt(2), abs=1e-9)
    # from (0, 1.5), straight east grazes the bottom edge at the corner (1.5, 1.5)
    assert worlds.raycast(world, (0, 1.5), [0.0])[0] == pytest.approx(1.5, abs=1e-9)


def test_concave_notch(world):
    # from (0, -2) eastwards the ray enters the notch and stops at its bottom x = 2
    assert worlds.raycast(world, (0, -2), [0.0])[0] == pytest.approx(2.0, abs=1e-9)
    # just outside the notch it stops at the block face x = 1
    assert worlds.raycast(world, (0, -1.5), [0.0])[0] == pytest.approx(1.0, abs=1e-9)
    # into the notch at an angle: meets the notch's upper side y = -1.75 at x = 1.6
    a = math.atan2(0.25, 1.6)
    assert worlds.raycast(world, (0, -2), [a])[0] == pytest.approx(math.hypot(1.6, 0.25), abs=1e-9)


def test_domain_walls_and_max_range(world):
    r = worlds.raycast(world, (0, 0), [-math.pi / 2, -3 * math.pi / 4 + 2 * math.pi, 3 * math.pi / 2])
    assert r[0] == pytest.approx(5.0, abs=1e-9)
    assert r[1] == pytest.approx(5 * math.sqrt(2), abs=1e-9)  # angles wrap
    assert r[2] == pytest.approx(5.0, abs=1e-9)
    limited = worlds.raycast(world, (0, 0), [-math.pi / 2, math.pi / 4], max_range_m=4.0)
    assert math.isinf(limited[0]) and limited[1] == pytest.approx(1.5 * math.sqrt(2), abs=1e-9)


def test_bad_input_named(world):
    with pytest.raises(ValueError, match="finite"):
        worlds.raycast(world, (0, np.nan), [0.0])
    with pytest.raises(ValueError, match="max_range_m"):
        worlds.raycast(world, (0, 0), [0.0], max_range_m=0.0)
    assert worlds.raycast(world, (0, 0), []).shape == (0,)


def _oracle(world, origin, angle):
    """Nearest intersection of a long segment with every boundary, by shapely."""
    boundary = shapely.union_all([o.geometry.boundary for o in world.obstacles]
                                 + [world.domain_polygon().boundary])
    far = np.asarray(origin) + 100.0 * np.array([math.cos(angle), math.sin(angle)])
    pts = shapely.get_coordinates(shapely.LineString([origin, far]).intersection(boundary))
    return float(np.min(np.hypot(*(pts - origin).T)))


@pytest.mark.parametrize("name", ["fig7", "fig4b", "fig4c", "platform"])
def test_matches_shapely_oracle(name):
    w = worlds.load_world(name)
    o = w.starts[0].xy
    angles = np.linspace(-math.pi, math.pi, 37, endpoint=False)
    got = worlds.raycast(w, o, angles)
    # circles are analytic in the caster and polygons in shapely: at most the 0.5 mm sagitta
    for a, r in zip(angles, got):
        assert r == pytest.approx(_oracle(w, o, a), abs=6e-4 if any(ob.circle for ob in w.obstacles) else 1e-9)


FIG7 = worlds.load_world("fig7")
FIG7_FREE = FIG7.free_space()
FIG7_BOUNDARY = shapely.union_all([o.geometry.boundary for o in FIG7.obstacles]
                                  + [FIG7.domain_polygon().boundary])


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-1.95, 1.95), y=st.floats(-1.95, 1.95),
       angles=st.lists(st.floats(-10.0, 10.0), min_size=1, max_size=16))
def test_hits_lie_on_a_boundary_and_nothing_is_crossed(x, y, angles):
    origin = np.array([x, y])
    if not FIG7_FREE.contains(shapely.Point(origin)):
        return
    r = worlds.raycast(FIG7, origin, angles)
    assert np.all(r >= 0) and np.all(np.isfinite(r))  # a closed domain always returns
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    hits = origin + r[:, None] * d
    assert float(np.max(shapely.distance(shapely.points(hits), FIG7_BOUNDARY))) < 1e-9
    # the open segment before the hit stays in free space
    for k in range(len(r)):
        inner = shapely.LineString([origin, origin + (r[k] - 1e-7) * d[k]]) if r[k] > 1e-7 else None
        if inner is not None:
            assert not inner.crosses(FIG7.obstacle_union()) and not FIG7.obstacle_union().contains(inner)


def test_cached_per_world():
    w = worlds.load_world("fig8")
    assert worlds.ray_caster(w) is worlds.ray_caster(w)
    assert worlds.ray_caster(w).n_edges == 4  # circles are analytic: only the walls are edges


def _all_pairs(world, origin, angles):
    """Plain reference: every ray against every polygon edge and wall, circles analytic."""
    caster = worlds.ray_caster(world)
    d = np.column_stack([np.cos(angles), np.sin(angles)])
    w, e = caster.p - origin, caster.d
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / den
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / den
    best = np.where((den != 0) & (t >= 0) & (u >= -1e-12) & (u <= 1 + 1e-12), t, np.inf).min(axis=1)
    for cx, cy, r in caster.circles:
        b = d[:, 0] * (cx - origin[0]) + d[:, 1] * (cy - origin[1])
        disc = b * b - ((cx - origin[0]) ** 2 + (cy - origin[1]) ** 2 - r * r)
        tc = np.where(disc >= 0, b - np.sqrt(np.maximum(disc, 0)), np.inf)
        best = np.minimum(best, np.where(tc >= 0, tc, np.inf))
    return best


@pytest.mark.parametrize("name", ["fig5", "fig4c", "fig11", "fig1"])
def test_interval_pairing_equals_all_pairs(name):
    """Pairing edges only with the rays in their angular interval loses no hit: equal to
    the all-pairs cast, including rays at exactly -pi and +pi and at edge endpoints."""
    w = worlds.load_world(name)
    rng = np.random.default_rng(5)
    free = w.free_space()
    angles = np.concatenate([np.linspace(-np.pi, np.pi, 1441), rng.uniform(-4, 4, 200)])
    origins = [s.xy for s in w.starts]
    while len(origins) < 6:
        p = rng.uniform(w.domain[:2], w.domain[2:])
        if free.contains(shapely.Point(p)):
            origins.append(p)
    for o in origins:
        # rays aimed exactly at polygon vertices too
        verts = worlds.ray_caster(w).p[::7]
        at_vertices = np.arctan2(verts[:, 1] - o[1], verts[:, 0] - o[0])
        a = np.concatenate([angles, at_vertices])
        np.testing.assert_allclose(worlds.raycast(w, o, a), _all_pairs(w, o, a), rtol=0, atol=1e-9)
