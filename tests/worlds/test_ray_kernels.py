"""The compiled fan cast: the ranges of the numpy cast it replaced, bit for bit, and its
options (rotated fans, jittered rays, ray starts off the apex, range limits, edge masks)
against an all-pairs reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

import worlds
from tests.worlds.raycast_numpy import numpy_cast
from worlds.ray_kernels import _position, fan_cast

LIBRARY = [worlds.load_world(n) for n in worlds.library_names()] + [worlds.fig5_world(k) for k in (0, 1)]


def _origins(world, rng, count):
    """``count`` origins: half in free space, half anywhere (inside obstacles too)."""
    free = world.free_space()
    out = []
    while len(out) < count:
        o = rng.uniform(world.domain[:2], world.domain[2:])
        if len(out) % 2 or free.contains(shapely.Point(o)):
            out.append(o)
    return out


@pytest.mark.parametrize("world", LIBRARY, ids=lambda w: w.name + str(len(w.obstacles)))
def test_cast_equals_the_numpy_cast_bit_for_bit(world):
    caster = worlds.ray_caster(world)
    rng = np.random.default_rng(3)
    for o in _origins(world, rng, 4):
        at_vertices = np.arctan2(caster.p[:, 1] - o[1], caster.p[:, 0] - o[0])
        angles = np.concatenate([np.linspace(-np.pi, np.pi, 1081), rng.uniform(-7, 7, 200),
                                 at_vertices])
        for max_range in (math.inf, 0.8):
            got = caster.cast(o, angles, max_range)
            want = numpy_cast(caster, o, angles, max_range)
            np.testing.assert_array_equal(got, want)


def test_position_is_searchsorted():
    rng = np.random.default_rng(0)
    keys = [np.linspace(-np.pi, np.pi, 720, endpoint=False), np.sort(rng.uniform(-3, 3, 300)),
            np.array([0.0]), np.array([-1.0, -1.0, 0.5, 0.5, 0.5, 2.0]),
            np.sort(np.concatenate([rng.uniform(-3, -2.9, 200), rng.uniform(2.9, 3, 5)]))]
    for key in keys:
        m = len(key)
        k0 = key[0]
        inv = (m - 1) / (key[-1] - k0) if m > 1 and key[-1] > k0 else 0.0
        xs = np.concatenate([key, rng.uniform(-4, 4, 200), [-1e300, 1e300]])
        for x in xs:
            for right in (False, True):
                want = np.searchsorted(key, x, side="right" if right else "left")
                assert _position.py_func(key, x, right, k0, inv) == want, (x, right)


def _all_pairs(s, u, tmax, caster, on):
    """Every ray against every edge that is on, and every circle: ``(n, e)`` arrays."""
    p, d = caster.p[on], caster.d[on]
    w = p[None, :, :] - s[:, None, :2]
    den = u[:, None, 0] * d[None, :, 1] - u[:, None, 1] * d[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * d[None, :, 1] - w[..., 1] * d[None, :, 0]) / den
        v = (w[..., 0] * u[:, None, 1] - w[..., 1] * u[:, None, 0]) / den
    ok = (den != 0) & (t >= 0) & (v >= -1e-12) & (v <= 1 + 1e-12) & (t <= tmax[:, None])
    best = np.where(ok, t, np.inf).min(axis=1)
    for cx, cy, rad in caster.circles:
        c = np.array([cx, cy])[None, :] - s[:, :2]
        b = np.sum(u * c, axis=1)
        cc = np.sum(c * c, axis=1) - rad * rad
        disc = b * b - cc
        root = np.sqrt(np.maximum(disc, 0.0))
        tc = np.where(cc >= 0, b - root, b + root)
        hit = (disc >= 0) & (tc >= 0) & (tc <= tmax)
        best = np.minimum(best, np.where(hit, tc, np.inf))
    return best


@pytest.mark.parametrize("name", ["fig8", "fig11", "platform"])
def test_jittered_rotated_fan_with_starts_off_the_apex(name):
    """A lidar's fan: nominal angles in the sensor frame (rot = yaw), true directions off
    them by up to ``reach``, rays starting 0.05-0.2 m out from the apex and ending at
    ``tmax``, some edges masked off; compiled and plain twins agree with all pairs."""
    world = worlds.load_world(name)
    caster = worlds.ray_caster(world)
    rng = np.random.default_rng(11)
    n, reach = 240, 0.01
    key = -np.pi + np.arange(n) * (2 * np.pi / n)
    on = rng.uniform(size=caster.n_edges) < 0.8
    for apex in _origins(world, rng, 2):
        yaw = float(rng.uniform(-4, 4))
        theta = key + yaw + rng.uniform(-reach, reach, n)
        u = np.column_stack([np.cos(theta), np.sin(theta)])
        start = rng.uniform(0.05, 0.2, n)
        s = np.column_stack([apex + start[:, None] * u, np.full(n, 0.1)])
        tmax = rng.uniform(0.5, 3.0, n)
        want = _all_pairs(s, u, tmax, caster, on)
        order = np.arange(n)
        for kernel in (fan_cast, fan_cast.py_func):
            best = np.full(n, np.inf)
            kernel(apex[0], apex[1], yaw, key, order, reach, 3.0 + 0.2, s, u, tmax, caster.p,
                   caster.q, caster.d, caster.chained, on, False, caster.circles, best)
            np.testing.assert_allclose(best, want, rtol=0, atol=1e-12)
        assert np.isfinite(want).mean() > 0.3
