"""The planar scene scans what the pybullet scene scans: every library world and two fig5
worlds, tanks at several poses (each other's chassis in the beams), a point observer, the
three lidar presets with the same seeded draws."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import Point

import sim
import worlds
from sim import LidarConfig, TeleportError
from sim.beam_kernels import JITTER_CLIP
from worlds import Obstacle, ObstacleKind, Pose2, World

AGREE_M = 5e-3  # the tolerance of tests/sim/test_library.py
MAX_TAN_INCIDENCE = 20.0  # the comparable beams of tests/sim/test_library.py
DELTA_RAD = 1e-3
#: pybullet's ray test of a box (a tank's chassis) is off by up to about 1 mm normal to the
#: face (measured: within 1.0 mm at normal incidence anywhere on the face, corners included),
#: so along a beam by 1 mm x tan(incidence): 15 mm at 86 degrees. Beams that meet another
#: robot's chassis are compared only below this tan(incidence) (72 degrees).
MAX_TAN_INCIDENCE_ON_CHASSIS = 3.0

WORLDS = [worlds.load_world(n) for n in worlds.library_names()] + [worlds.fig5_world(k) for k in (0, 1)]


def _with_robots(world: World, bodies, own) -> World:
    """``world`` with the chassis of every tank but ``own`` as box obstacles."""
    boxes = tuple(Obstacle(f"robot {b.index}", ObstacleKind.BOX, b.footprint())
                  for b in bodies if b.half_extents is not None and b is not own)
    return World(name=world.name, domain=world.domain, obstacles=world.obstacles + boxes, starts=())


def _comparable(world: World, scan, delta: float, bare: World) -> np.ndarray:
    """Beams whose exact range in ``world`` is a smooth function of the angle within
    +-``delta``, with a stricter incidence limit where the beam ends on a robot (where the
    range is shorter than in the ``bare`` world)."""
    o, a, r = scan.origin, scan.world_angles(), scan.max_range_m
    exact = worlds.raycast(world, o, a, r)
    lo = worlds.raycast(world, o, a - delta, r)
    hi = worlds.raycast(world, o, a + delta, r)
    on_robot = exact < worlds.raycast(bare, o, a, r) - 1e-9
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(exact) & np.isfinite(lo) & np.isfinite(hi)
        tan = np.abs(hi - lo) / (2 * delta * exact)
        ok &= tan < np.where(on_robot, MAX_TAN_INCIDENCE_ON_CHASSIS, MAX_TAN_INCIDENCE)
    return ok


def _free_pose(world: World, rng: np.random.Generator, clearance: float) -> Pose2:
    free = world.free_space()
    xmin, ymin, xmax, ymax = world.domain
    while True:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if free.contains(Point(x, y).buffer(clearance)):
            return Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))


def _place(scenes, world, rng, count):
    """The same ``count`` tanks and one point body in every scene; [bodies per scene]."""
    poses = list(world.starts[:count])
    bodies: list[list] = [[] for _ in scenes]
    while len(bodies[0]) < count + 1:
        tank = len(bodies[0]) < count
        pose = poses[len(bodies[0])] if len(bodies[0]) < len(poses) else _free_pose(world, rng, 0.2)
        try:
            made = [s.add_tank(pose) if tank else s.add_point(pose) for s in scenes]
        except TeleportError:
            continue
        for acc, body in zip(bodies, made):
            acc.append(body)
    return bodies


def _move(bodies_per_scene, world, rng):
    """Teleport every body (the same pose in every scene) to a new free pose."""
    for k in range(len(bodies_per_scene[0])):
        for _ in range(50):
            pose = _free_pose(world, rng, 0.2)
            try:
                for bodies in bodies_per_scene:
                    bodies[k].teleport(pose)
                break
            except TeleportError:
                continue


@pytest.mark.parametrize("world", WORLDS, ids=lambda w: f"{w.name}-{len(w.obstacles)}")
def test_planar_scans_match_pybullet_scans(world):
    """Ideal 1080-beam lidars on 3 tanks and a point, at the starts and at two sets of random
    poses: on every comparable beam the two scenes agree within 5 mm and agree on whether
    there is a return; the ranges differ only where pybullet tessellates a circle or its
    ray test rounds at a box corner."""
    rng = np.random.default_rng(17)
    cfg = LidarConfig.preset("ideal", n_beams=1080, max_range_m=30.0)
    with sim.Scene(world) as bullet, sim.PlanarScene(world) as planar:
        per_scene = _place([bullet, planar], world, rng, 3)
        lidars = [[sim.Lidar(b, cfg) for b in bodies] for bodies in per_scene]
        worst, checked = 0.0, 0
        for round_ in range(3):
            if round_:
                _move(per_scene, world, rng)
            got_b = bullet.scan(lidars[0], np.random.default_rng(round_))
            got_p = planar.scan(lidars[1], np.random.default_rng(round_))
            for body, sb, sp in zip(per_scene[1], got_b, got_p):
                np.testing.assert_allclose(sb.pose, sp.pose, rtol=0, atol=1e-9)
                ok = _comparable(_with_robots(world, per_scene[1], body), sp, DELTA_RAD, world)
                assert ok.mean() > 0.5, f"{world.name}: only {ok.mean():.2f} of the beams comparable"
                np.testing.assert_array_equal(np.isinf(sb.ranges[ok]), np.isinf(sp.ranges[ok]))
                both = ok & np.isfinite(sb.ranges)
                err = np.abs(sb.ranges[both] - sp.ranges[both])
                worst = max(worst, float(err.max(initial=0.0)))
                checked += int(both.sum())
        assert worst <= AGREE_M, f"{world.name}: {worst * 1e3:.2f} mm"
        assert checked > 3 * 4 * 400


@pytest.mark.parametrize("preset", ["rplidar", "limited"])
@pytest.mark.parametrize("name", ["fig7", "fig11", "platform"])
def test_noisy_scans_make_the_same_draws_in_both_scenes(name, preset):
    """The same seeded draws in the same order: after each scan the two generators are in
    the same state, the same beams drop out, and comparable beams (the jitter's reach
    included) agree within 5 mm plus the sensor's range quantum."""
    world = worlds.load_world(name)
    rng = np.random.default_rng(23)
    cfg = LidarConfig.preset(preset)
    delta = DELTA_RAD + JITTER_CLIP * cfg.jitter_rad
    with sim.Scene(world) as bullet, sim.PlanarScene(world) as planar:
        per_scene = _place([bullet, planar], world, rng, 2)
        lidars = [[sim.Lidar(b, cfg) for b in bodies] for bodies in per_scene]
        rb, rp = np.random.default_rng(5), np.random.default_rng(5)
        compared = 0
        for round_ in range(3):
            if round_:
                _move(per_scene, world, rng)
            got_b, got_p = bullet.scan(lidars[0], rb), planar.scan(lidars[1], rp)
            assert rb.bit_generator.state == rp.bit_generator.state
            for body, sb, sp in zip(per_scene[1], got_b, got_p):
                ok = _comparable(_with_robots(world, per_scene[1], body), sp, delta, world)
                np.testing.assert_array_equal(np.isinf(sb.ranges[ok]), np.isinf(sp.ranges[ok]))
                both = ok & np.isfinite(sb.ranges)
                err = np.abs(sb.ranges[both] - sp.ranges[both])
                assert err.max(initial=0.0) <= AGREE_M + cfg.quantum_m + 1e-12
                compared += int(both.sum())
        assert compared > 3 * 3 * cfg.n_beams * 0.3


def test_the_scans_see_the_other_robots_and_never_the_own_hull_or_a_point():
    """Two tanks face each other 1 m apart, centre to centre, with a point observer midway
    on the line between them: in both scenes each tank's forward beam passes the point and
    stops at the other's front face, 0.85 m from its sensor, and the point's beams along
    the line stop at the faces 0.35 m away; its other beams read the world alone."""
    world = worlds.load_world("fig8")
    x0, y0 = -1.5, -1.6
    assert world.free_space().contains(shapely.box(x0 - 0.3, y0 - 0.4, x0 + 1.3, y0 + 0.4))
    cfg = LidarConfig.preset("ideal", n_beams=720)
    for scene_type in (sim.Scene, sim.PlanarScene):
        with scene_type(world) as scene:
            a = scene.add_tank(Pose2(x0, y0, 0.0))
            b = scene.add_tank(Pose2(x0 + 1.0, y0, math.pi))
            eye = scene.add_point(Pose2(x0 + 0.5, y0, 0.0))
            sa, sb, se = scene.scan([sim.Lidar(a, cfg), sim.Lidar(b, cfg), sim.Lidar(eye, cfg)],
                                    np.random.default_rng(0))
            ahead = int(np.argmin(np.abs(sa.angles)))
            behind = 0  # sensor-frame -pi
            assert sa.ranges[ahead] == pytest.approx(0.85, abs=2e-3)
            assert sb.ranges[ahead] == pytest.approx(0.85, abs=2e-3)
            assert se.ranges[ahead] == pytest.approx(0.35, abs=2e-3)
            assert se.ranges[behind] == pytest.approx(0.35, abs=2e-3)
            np.testing.assert_array_equal(se.origin, [x0 + 0.5, y0])
            # beams of the point clear of the tanks (more than 30 degrees off the line)
            off = np.abs(np.sin(se.angles)) > 0.5
            exact = worlds.raycast(world, se.origin, se.world_angles(), cfg.max_range_m)
            np.testing.assert_allclose(se.ranges[off], exact[off], atol=AGREE_M)
