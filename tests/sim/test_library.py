"""Every library world: pybullet beams agree with the exact 2-D ray caster of ``worlds``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point

import sim
import worlds
from sim import LidarConfig, TeleportError
from worlds import Pose2

AGREE_M = 5e-3
#: Beams are compared where the exact range is a smooth function of the angle with slope
#: |d rho / d theta| / rho = tan(incidence) below this (incidence under 87 degrees) and no
#: range jump within +-1 mrad: elsewhere a sub-millimetre change of geometry moves the
#: range by centimetres, and no two casters can be compared.
MAX_TAN_INCIDENCE = 20.0
DELTA_RAD = 1e-3


def comparable(world, origin, angles, max_range_m):
    exact = worlds.raycast(world, origin, angles, max_range_m)
    lo = worlds.raycast(world, origin, angles - DELTA_RAD, max_range_m)
    hi = worlds.raycast(world, origin, angles + DELTA_RAD, max_range_m)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(exact) & np.isfinite(lo) & np.isfinite(hi)
        ok &= np.abs(hi - lo) < 2 * DELTA_RAD * exact * MAX_TAN_INCIDENCE
    return ok, exact


def vantage_points(world, rng, count=5):
    pts = [s.xy for s in world.starts]
    free = world.free_space()
    xmin, ymin, xmax, ymax = world.domain
    while len(pts) < count:
        p = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)])
        if free.contains(Point(p).buffer(0.05)):
            pts.append(p)
    return pts


@pytest.mark.parametrize("name", worlds.library_names())
def test_scene_rays_match_worlds_raycast(name):
    world = worlds.load_world(name)
    rng = np.random.default_rng(5)
    angles = np.linspace(-math.pi, math.pi, 1440, endpoint=False) + 1e-4
    with sim.Scene(world) as scene:
        for origin in vantage_points(world, rng):
            ok, exact = comparable(world, origin, angles, 30.0)
            got = scene.raycast(origin, angles, 30.0)
            assert ok.mean() > 0.9
            err = np.abs(got[ok] - exact[ok])
            assert err.max() <= AGREE_M, f"{name} from {origin}: {err.max() * 1e3:.2f} mm"


@pytest.mark.parametrize("name", worlds.library_names())
def test_lidar_on_a_tank_matches_worlds_raycast(name):
    world = worlds.load_world(name)
    rng = np.random.default_rng(6)
    cfg = LidarConfig.preset("ideal", n_beams=1080, max_range_m=30.0)
    placed = 0
    with sim.Scene(world) as scene:
        tank = None
        for origin in vantage_points(world, rng, count=8):
            pose = Pose2(float(origin[0]), float(origin[1]), float(rng.uniform(-math.pi, math.pi)))
            try:
                if tank is None:
                    tank = scene.add_tank(pose)
                else:
                    tank.teleport(pose)
            except TeleportError:
                continue
            placed += 1
            s = scene.scan([sim.Lidar(tank, cfg)], rng)[0]
            ok, exact = comparable(world, s.origin, s.world_angles(), cfg.max_range_m)
            err = np.abs(s.ranges[ok] - exact[ok])
            assert err.max() <= AGREE_M, f"{name} at {pose}: {err.max() * 1e3:.2f} mm"
    assert placed >= 2
