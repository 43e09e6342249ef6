"""Benchmark: the planar scene's scan and step against the pybullet scene's, side by side.

Both scenes hold the same world and the same bodies at the same poses; each timed trial
runs one scene's piece of work and then the other's (which goes first alternates), so that
machine load hits both alike. Ratios are of medians over the trials.

Printed, last line, one JSON object:

``planar_scan_over_bullet_scan``   one 1080-beam ideal scan from a tank in ``fig5@1``
                                   (planar / pybullet), at a fresh random pose each trial
``scan_ms_planar``, ``scan_ms_bullet``   the same scans' medians, ms
``scan_over_<world>``              the same ratio in ``fig11`` (terrain, 1247 edges),
                                   ``platform`` and the sim benchmark's arena
``fleet8_scan_over_bullet``        one scan of 8 tanks x 1080 ``rplidar`` beams in the sim
                                   benchmark's arena (``bench/sim_loop.py``), each other's
                                   chassis in the beams
``fleet8_scan_ms_planar``, ``fleet8_scan_ms_bullet``
``step_us_planar``, ``step_us_bullet``  one ``step()`` with those 8 tanks at rest (teleport
                                   motion's steps), microseconds
``raycast_over_numpy_<world>``     :func:`worlds.raycast` (compiled loop) over the numpy
                                   cast it replaced (``tests/worlds/raycast_numpy.py``),
                                   1080 rays from a start, ``fig5``, ``fig11``, ``fig4c``
``raycast_identical``              whether the two gave the same ranges, bit for bit

Run: ``python bench/planar_scene.py [--trials 200]`` from the repository root.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

# Run as a script, this folder comes first on sys.path (and its perception.py would shadow
# the package): drop it, add the project root.
HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from shapely.geometry import Point  # noqa: E402

import sim  # noqa: E402
import worlds  # noqa: E402
from sim import LidarConfig  # noqa: E402
from tests.worlds.raycast_numpy import numpy_cast  # noqa: E402
from worlds import Pose2, World  # noqa: E402

N_BEAMS = 1080


def reference_world() -> World:
    """The 15-obstacle arena of ``bench/sim_loop.py`` (loaded from that file)."""
    spec = importlib.util.spec_from_file_location("_sim_loop_bench", HERE / "sim_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module.reference_world()


def free_poses(world: World, rng: np.random.Generator, count: int, clearance: float = 0.25) -> list[Pose2]:
    free = world.free_space()
    xmin, ymin, xmax, ymax = world.domain
    out: list[Pose2] = []
    while len(out) < count:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        if free.contains(Point(x, y).buffer(clearance)):
            out.append(Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
    return out


def side_by_side(a: Callable[[int], None], b: Callable[[int], None], trials: int) -> tuple[float, float]:
    """Median seconds of ``a(k)`` and ``b(k)`` over ``trials``, run in turns."""
    ta, tb = [], []
    for k in range(trials):
        first, second = (a, b) if k % 2 == 0 else (b, a)
        t0 = time.perf_counter()
        first(k)
        t1 = time.perf_counter()
        second(k)
        t2 = time.perf_counter()
        da, db = (t1 - t0, t2 - t1) if k % 2 == 0 else (t2 - t1, t1 - t0)
        ta.append(da)
        tb.append(db)
    return float(np.median(ta)), float(np.median(tb))


def single_scan(world: World, trials: int) -> tuple[float, float]:
    """Median seconds of one 1080-beam scan from a tank teleported to a fresh pose before
    each trial (the teleport untimed): (planar, pybullet)."""
    cfg = LidarConfig.preset("ideal", n_beams=N_BEAMS)
    poses = free_poses(world, np.random.default_rng(1), trials)
    with sim.PlanarScene(world) as planar, sim.Scene(world) as bullet:
        sides = []
        for scene in (planar, bullet):
            tank = scene.add_tank(poses[0])
            lidar = sim.Lidar(tank, cfg)
            rng = np.random.default_rng(2)
            scene.scan([lidar], rng)  # warm-up: loads the compiled kernels
            sides.append((scene, tank, lidar, rng, []))
        for k in range(trials):
            for _, tank, _, _, _ in sides:
                tank.teleport(poses[k])
            for scene, _, lidar, rng, times in (sides if k % 2 == 0 else sides[::-1]):
                t0 = time.perf_counter()
                scene.scan([lidar], rng)
                times.append(time.perf_counter() - t0)
        return float(np.median(sides[0][4])), float(np.median(sides[1][4]))


def fleet_scan_and_step(world: World, trials: int) -> tuple[float, float, float, float]:
    """Medians (s) of one scan of 8 tanks and of one step: planar, pybullet, each."""
    cfg = LidarConfig.preset("rplidar", n_beams=N_BEAMS)
    with sim.PlanarScene(world) as planar, sim.Scene(world) as bullet:
        lidars = []
        for scene in (planar, bullet):
            tanks = [scene.add_tank(p) for p in world.starts[:8]]
            lidars.append([sim.Lidar(t, cfg) for t in tanks])
        rngs = [np.random.default_rng(3), np.random.default_rng(3)]
        for scene, lid, rng in zip((planar, bullet), lidars, rngs):
            scene.scan(lid, rng)
        scan_p, scan_b = side_by_side(lambda k: planar.scan(lidars[0], rngs[0]),
                                      lambda k: bullet.scan(lidars[1], rngs[1]), trials)
        step_p, step_b = side_by_side(lambda k: planar.step(1), lambda k: bullet.step(1), trials)
        return scan_p, scan_b, step_p, step_b


def raycast_vs_numpy(world: World, trials: int) -> tuple[float, bool]:
    """Median time ratio of :func:`worlds.raycast` over the numpy cast, and equality."""
    caster = worlds.ray_caster(world)
    origin = world.starts[0].xy
    angles = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
    same = bool(np.array_equal(caster.cast(origin, angles), numpy_cast(caster, origin, angles)))
    t_new, t_old = side_by_side(lambda k: caster.cast(origin, angles),
                                lambda k: numpy_cast(caster, origin, angles), trials)
    return t_new / t_old, same


def main(argv: list[str] | None = None) -> dict[str, float | bool]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200)
    args = parser.parse_args(argv)
    out: dict[str, float | bool] = {}
    arena = reference_world()
    print(f"{'one 1080-beam scan from a tank':40s} {'planar ms':>10s} {'pybullet ms':>12s} {'ratio':>7s}")
    for name, world in (("fig5@1", worlds.fig5_world(1)), ("fig11", worlds.load_world("fig11")),
                        ("platform", worlds.load_world("platform")), ("arena", arena)):
        tp, tb = single_scan(world, args.trials)
        print(f"  {name:38s} {1e3 * tp:10.3f} {1e3 * tb:12.3f} {tp / tb:7.3f}")
        if name == "fig5@1":
            out["planar_scan_over_bullet_scan"] = round(tp / tb, 4)
            out["scan_ms_planar"], out["scan_ms_bullet"] = round(1e3 * tp, 4), round(1e3 * tb, 4)
        else:
            out[f"scan_over_{name}"] = round(tp / tb, 4)
    sp, sb, stp, stb = fleet_scan_and_step(arena, args.trials)
    print(f"  {'8 tanks x 1080 rplidar beams, arena':38s} {1e3 * sp:10.3f} {1e3 * sb:12.3f} {sp / sb:7.3f}")
    print(f"{'one step, 8 tanks at rest':40s} {1e6 * stp:9.2f}us {1e6 * stb:11.2f}us {stp / stb:7.4f}")
    out["fleet8_scan_over_bullet"] = round(sp / sb, 4)
    out["fleet8_scan_ms_planar"], out["fleet8_scan_ms_bullet"] = round(1e3 * sp, 4), round(1e3 * sb, 4)
    out["step_us_planar"], out["step_us_bullet"] = round(1e6 * stp, 3), round(1e6 * stb, 2)
    print(f"{'worlds.raycast, 1080 rays':40s} {'compiled / numpy':>23s}")
    identical = True
    for name in ("fig5", "fig11", "fig4c"):
        ratio, same = raycast_vs_numpy(worlds.load_world(name), args.trials)
        identical &= same
        print(f"  {name:38s} {ratio:23.3f}  {'identical' if same else 'DIFFERENT'}")
        out[f"raycast_over_numpy_{name}"] = round(ratio, 4)
    out["raycast_identical"] = identical
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
