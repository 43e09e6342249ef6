"""Benchmark: the cost of a robot and of its scan as the fleet grows, beside PyBulletFleet.

Our loop (the simulator's side of a run: scene, motion, LIDAR) at N = 1, 8, 16, 32, 64
and 100 tanks, in physics motion (pybullet dynamics, :class:`sim.WaypointController` on
every tank, the run loop's per-body tick) and in kinematic motion (the planar scene and
:class:`sim.KinematicFleet`, advanced by the run loop's own
:class:`fleet.run.kinematic_loop.KinematicTicks`), each with a 1080-beam ``rplidar``
LIDAR at 10 Hz on every tank and without; in the reference arena of ``bench/sim_loop.py``
(10 m x 10 m, 15 obstacles) and *tiled*: ``kx x ky`` copies of it side by side with 8
tanks a tile, so that the density of tanks and obstacles stays that of the reference
arena with 8 tanks (N = 16: 2 x 1, 32: 2 x 2, 64: 4 x 2, 100: 4 x 3). The tanks start at
the world's starts then at free lattice sites (:mod:`fleet.run.placement`) and drive to
seeded goals within 2 m of their start, a new one whenever they stop (arrived or stopped
short), as the vehicles do at 60 Hz. Cost: process CPU time (the machine is shared; wall
time is in the JSON too), milliseconds per tank per simulated second.

The cost of a scan per tank (both scenes, the same tanks at the same poses, scans of the
whole fleet in turns, medians) at N = 8 and 64, tiled (constant density) and in the
reference arena (density x 8).

PyBulletFleet's own batch demo (``examples/scale/batch_controller_scale_demo.py``,
differential drive, kinematic, no sensors, its 10 Hz step) at 10, 50 and 100 robots, run
by ``bench/peer_batch_demo.py`` in the interpreter given by ``--peer-python`` (default:
this one, if it can import ``pybullet_fleet``); if none can, its published figures are
printed instead, labelled as such, and the ratio to it is ``null``.

Where a pybullet scan's cost per tank grows with the fleet
----------------------------------------------------------
Measured with this scene (thread CPU time, medians of 11 turns, 1080 beams a tank), ms
per tank-scan:

=================================  =====  =====  ============================================
                                   N = 8  N = 64  what it shows
=================================  =====  =====  ============================================
scan, same arena                   1.72   4.67   density x 8: 2.7 x
scan, tiled (constant density)     1.56   3.38   2.2 x
its ray batch only, tiled          1.43   3.10   our code around it is flat (0.1-0.3 ms)
tanks kept out of the ray test,    1.24   2.56   the tanks' narrowphase is a fifth of it
  tiled (still in the broadphase)
no tanks at all, tiled             1.23   2.30   the static world alone: 1.9 x
the first 8 tanks' 8640 rays,      1.52   2.88   the same rays cost 1.9 x more in the
  in the 8- and the 64-tank scene                 larger world: not batch size
no tanks, rays cut at their first  1.40   1.71   1.2 x: what is left of the growth once a
  hit (against full length: 1.78,                 ray stops at its first hit
  3.01)
=================================  =====  =====  ============================================

So: the batch size (fixed at 512 rays a call, :data:`sim.raybatch.RAYS_PER_CALL`) and
our handling of the results (flat, about 0.1 ms a tank) are not where it grows. Bullet's
ray test walks the broadphase tree along the whole segment and narrowphase-tests every
body whose box the segment crosses, even past the first hit (the closest-hit callback
does not shorten the walk). In the tiled arena the tiles' walls are gone, so the segments
run to the sensor's 12 m range (mean 8.6 m against 4.5 m in one tile) through more
obstacles; in the same arena, more tanks lie along each ray. Casting in stretches (1.5,
3, 6 m, then the rest, only the rays not yet hit) was tried: 1.6 x slower at 8 tanks and
1.4 x at 64 (more calls, more result tuples), and not exact at the joins. The planar
scene's cast (:mod:`sim.planar_kernels`) walks each edge's angular interval only, and its
cost per tank-scan stays flat (1.03 to 1.14 x from 8 to 64 tiled, 1.18 to 1.22 x in the
same arena, in three runs of this script; pybullet 1.73 to 1.86 x and 2.5 to 2.7 x): it
is the backend that meets the 1.3 x target, and the default scene of kinematic motion.

Printed: the table, then, last line, one JSON object:

``scan_cost_64_over_8``          planar scene, tiled: per tank-scan cost at 64 / at 8
``scan_cost_64_over_8_bullet``   the same for pybullet (and ``*_same_arena`` for both)
``kinematic_100_lidar_rtf``      100 tanks, kinematic, 1080-beam LIDAR at 10 Hz: simulated
                                 seconds per CPU second, one thread (the lower of the two
                                 arenas)
``per_robot_ms_over_peer``       ours, kinematic, no LIDAR, 100 tanks, tiled / PyBulletFleet's
                                 batch demo at 100 robots, CPU ms per robot per sim s: the
                                 ratio of the medians of ``--pairs`` runs of each, side by
                                 side in turns, the same simulated seconds (``--peer-s``)
``per_robot_ms_over_peer_wall``  the same from wall time
``per_robot_ms_over_peer_pairs`` each pair's own ratio
``peer``                         the peer's rows (or its published figures, ``measured: false``)
``rows``                         every row of ours (N, motion, lidar, arena, ms, rtf, ...)

Run: ``python bench/fleet_scale.py [--quick] [--peer-python PATH]``. PyBulletFleet pins
``numpy<2``: give it a virtual environment of its own
(``python -m venv .venv-peer && .venv-peer/bin/pip install pybullet-fleet``) and pass
``--peer-python .venv-peer/bin/python``. It is a benchmark's reference only, never a
dependency of horizon-fleet.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import shapely  # noqa: E402
import shapely.affinity  # noqa: E402

import sim  # noqa: E402
from fleet.run.kinematic_loop import KinematicTicks  # noqa: E402
from fleet.run.placement import start_poses  # noqa: E402
from fleet.sim_body import SimBody  # noqa: E402
from sim import KinematicFleet, LidarConfig, Motion, TankConfig, WaypointController  # noqa: E402
from worlds import Obstacle, Pose2, World  # noqa: E402

SIZES = (1, 8, 16, 32, 64, 100)
TILES = {1: (1, 1), 8: (1, 1), 16: (2, 1), 32: (2, 2), 64: (4, 2), 100: (4, 3)}
PEER_SIZES = (10, 50, 100)
#: PyBulletFleet's figures as the issue measured them on this machine (batch demo,
#: kinematic, no sensors; wall ms per robot per simulated second), for when it cannot run.
PEER_PUBLISHED = {10: (0.4, 0.6), 50: (0.25, 0.35), 100: (0.24, 0.28)}
TANK = TankConfig()
SPEED_MPS = 0.5
COMMS_EVERY = 4  # vehicles look at their bodies at 60 Hz: every 4th tick at 240 Hz


def reference_world() -> World:
    spec = importlib.util.spec_from_file_location("_sim_loop_bench", HERE / "sim_loop.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module.reference_world()


def tiled(world: World, kx: int, ky: int) -> World:
    """``kx x ky`` copies of ``world`` side by side (no walls between), starts included."""
    x0, y0, x1, y1 = world.domain
    w, h = x1 - x0, y1 - y0
    obstacles, starts = [], []
    for i in range(kx):
        for j in range(ky):
            dx, dy = i * w, j * h
            for o in world.obstacles:
                c = None if o.circle is None else (o.circle[0] + dx, o.circle[1] + dy, o.circle[2])
                obstacles.append(Obstacle(f"{o.name}@{i},{j}", o.kind,
                                          shapely.affinity.translate(o.geometry, dx, dy), circle=c))
            starts += [Pose2(s.x + dx, s.y + dy, s.yaw) for s in world.starts]
    return World(name=f"{world.name}_{kx}x{ky}", domain=(x0, y0, x0 + kx * w, y0 + ky * h),
                 obstacles=tuple(obstacles), starts=tuple(starts))


def arena(ref: World, kind: str, n: int) -> World:
    return ref if kind == "reference" else tiled(ref, *TILES[n])


def goals_near(world: World, poses: list[Pose2], rng: np.random.Generator, k: int = 12) -> list[np.ndarray]:
    """``k`` seeded goals within 2 m of each start, 0.35 m clear of obstacles and walls."""
    free = world.free_space().buffer(-0.35)
    shapely.prepare(free)
    out = []
    for p in poses:
        g: list[tuple[float, float]] = []
        while len(g) < k:
            x, y = p.x + rng.uniform(-2, 2), p.y + rng.uniform(-2, 2)
            if shapely.contains_xy(free, x, y):
                g.append((x, y))
        out.append(np.array(g))
    return out


def lidar_config() -> LidarConfig:
    return LidarConfig.preset("rplidar", n_beams=1080)


def our_loop(world: World, n: int, motion: str, lidar: bool, sim_s: float, seed: int) -> dict[str, Any]:
    """Run our loop for ``sim_s`` simulated seconds; return its cost."""
    rng = np.random.default_rng(seed)
    poses = start_poses(world, n, TANK.footprint_radius_m, rng, body=TANK)
    goals = goals_near(world, poses, rng)
    kinematic = motion == "kinematic"
    scene = sim.PlanarScene(world) if kinematic else sim.Scene(world)
    with scene:
        tanks = [scene.add_tank(p, TANK) for p in poses]
        lidars = [sim.Lidar(t, lidar_config()) for t in tanks] if lidar else []
        noise = np.random.default_rng(seed + 1)
        if kinematic:
            fleet = KinematicFleet(scene, tanks)
            bodies = [SimBody(t, motion=Motion.KINEMATIC, drive=fleet.drive(i)) for i, t in enumerate(tanks)]
            ticks = KinematicTicks(fleet, scene, lidars, noise)
        else:
            bodies = [SimBody(t, controller=WaypointController(t)) for t in tanks]
        cursor = [0] * n
        for b, g in zip(bodies, goals):
            b.go_to(g[0], SPEED_MPS)
        total = round(sim_s / scene.dt_s)
        scans = legs = 0
        w0, c0 = time.perf_counter(), time.process_time()
        for tick in range(1, total + 1):
            scene.step(1)
            t = scene.time_s
            if kinematic:
                for i, scan in ticks.tick(t):  # the run loop's own kinematic tick
                    bodies[i].tick(scan)
                    scans += 1
            else:  # FleetLoop's per-body tick
                due = [i for i in range(len(lidars)) if lidars[i].due(t)]
                got = dict(zip(due, scene.scan([lidars[i] for i in due], noise))) if due else {}
                scans += len(got)
                for i, body in enumerate(bodies):
                    body.tick(got.get(i))
            if tick % COMMS_EVERY:
                continue
            stopped = (np.flatnonzero(fleet.phase == 0).tolist() if kinematic
                       else [i for i, b in enumerate(bodies) if not b.status.active])
            for i in stopped:
                cursor[i] += 1
                bodies[i].go_to(goals[i][cursor[i] % len(goals[i])], SPEED_MPS)
                legs += 1
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    sim_done = total * scene.dt_s
    return {"n": n, "motion": motion, "lidar": lidar, "arena": world.name, "sim_s": sim_done,
            "ms_per_tank_sim_s": 1e3 * cpu / (n * sim_done), "ms_per_tank_sim_s_wall": 1e3 * wall / (n * sim_done),
            "rtf": sim_done / cpu, "rtf_wall": sim_done / wall, "scans": scans, "legs": legs}


def scan_costs(ref: World, trials: int, seed: int) -> dict[tuple[str, str, int], float]:
    """Median ms per tank-scan, both scenes, N = 8 and 64, tiled and in the same arena."""
    built = []
    for kind in ("tiled", "reference"):
        for n in (8, 64):
            world = arena(ref, kind, n)
            poses = start_poses(world, n, TANK.footprint_radius_m, np.random.default_rng(seed), body=TANK)
            for backend in ("bullet", "planar"):
                scene = sim.Scene(world) if backend == "bullet" else sim.PlanarScene(world)
                lidars = [sim.Lidar(scene.add_tank(p, TANK), lidar_config()) for p in poses]
                scene.scan(lidars, np.random.default_rng(0))  # warm: compiled kernels, plans
                built.append(((kind, backend, n), scene, lidars))
    times: dict[tuple[str, str, int], list[float]] = {key: [] for key, _, _ in built}
    rng = np.random.default_rng(seed + 7)
    try:
        for _ in range(trials):
            for key, scene, lidars in built:
                c0 = time.thread_time()
                scene.scan(lidars, rng)
                times[key].append((time.thread_time() - c0) * 1e3 / len(lidars))
    finally:
        for _, scene, _ in built:
            scene.close()
    return {key: float(np.median(v)) for key, v in times.items()}


def peer_python(given: str | None) -> str | None:
    if given:
        return given
    if importlib.util.find_spec("pybullet_fleet") is not None:
        return sys.executable
    local = ROOT / ".venv-peer" / "bin" / "python"
    return str(local) if local.exists() else None


def run_peer(python: str, n: int, duration_s: float) -> dict[str, Any]:
    out = subprocess.run([python, str(HERE / "peer_batch_demo.py"), "--robots", str(n),
                          "--duration", str(duration_s), "--mode", "diff"],
                         capture_output=True, text=True, timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def side_by_side(ref: World, python: str, args: argparse.Namespace) -> list[tuple[dict, dict]]:
    """``args.pairs`` alternating runs of ours (kinematic, no LIDAR, 100 tanks, tiled) and
    of the peer's demo at 100 robots, the same simulated seconds, each pair in turns which
    goes first, so that the machine's load falls on both alike; ``(ours, peer)`` rows."""
    out = []
    world = arena(ref, "tiled", 100)
    for k in range(args.pairs):
        if k % 2:
            q = run_peer(python, 100, args.peer_s)
            o = our_loop(world, 100, "kinematic", False, args.peer_s, args.seed)
        else:
            o = our_loop(world, 100, "kinematic", False, args.peer_s, args.seed)
            q = run_peer(python, 100, args.peer_s)
        print(f"pair {k}: ours {o['ms_per_tank_sim_s']:.3f}, peer {q['ms_per_robot_sim_s_cpu']:.3f} "
              f"CPU ms a robot a sim s", file=sys.stderr, flush=True)
        out.append((o, q))
    return out


def table(rows: list[dict[str, Any]], scans: dict, peer: list[dict[str, Any]], measured: bool) -> str:
    head = "| | " + " | ".join(f"N = {n}" for n in SIZES) + " |"
    lines = [head, "|---" * (len(SIZES) + 1) + "|"]
    for motion in ("physics", "kinematic"):
        for kind in ("reference", "tiled"):
            for lidar in (False, True):
                cells = []
                for n in SIZES:
                    hit = [r for r in rows if r["n"] == n and r["motion"] == motion and r["lidar"] == lidar
                           and r["kind"] == kind]
                    cells.append(f"{hit[0]['ms_per_tank_sim_s']:.2f}" if hit else "")
                what = f"{'1080-beam LIDAR at 10 Hz' if lidar else 'no LIDAR'}"
                lines.append(f"| ours, {motion}, {what}, {kind}: CPU ms per tank per sim s | "
                             + " | ".join(cells) + " |")
    for kind in ("tiled", "reference"):
        for backend in ("bullet", "planar"):
            a, b = scans[(kind, backend, 8)], scans[(kind, backend, 64)]
            cells = ["", f"{a:.3f}", "", "", f"{b:.3f} ({b / a:.2f} x)", ""]
            lines.append(f"| ours, cost per tank-scan (ms), {backend} scene, {kind} | " + " | ".join(cells) + " |")
    label = ("PyBulletFleet batch demo (measured here), kinematic, no sensors: CPU (wall) ms per "
             "robot per sim s" if measured else
             "PyBulletFleet batch demo, NOT RUN HERE, the issue's figures: wall ms per robot per sim s")
    cells = []
    for n in SIZES:
        hit = [p for p in peer if p["robots"] == n]
        if not hit and n == 8:
            hit = [p for p in peer if p["robots"] == 10]
        if not hit and n == 64:
            hit = [p for p in peer if p["robots"] == 50]
        if not hit:
            cells.append("")
        elif measured:
            h = hit[0]
            cells.append(f"{h['ms_per_robot_sim_s_cpu']:.3f} ({h['ms_per_robot_sim_s']:.3f}) (N = {h['robots']})")
        else:
            lo, hi = hit[0]["published_ms_per_robot_sim_s"]
            cells.append(f"{lo}-{hi} (N = {hit[0]['robots']})")
    lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--physics-s", type=float, default=1.5, help="simulated seconds a physics row")
    ap.add_argument("--kinematic-s", type=float, default=10.0, help="simulated seconds a kinematic row")
    ap.add_argument("--scan-trials", type=int, default=11)
    ap.add_argument("--peer-s", type=float, default=20.0, help="simulated seconds a peer row")
    ap.add_argument("--peer-python", default=None, help="interpreter with pybullet-fleet installed")
    ap.add_argument("--pairs", type=int, default=5,
                    help="side-by-side repeats of ours and the peer at 100 robots for the ratio")
    ap.add_argument("--quick", action="store_true", help="shorter rows (a smoke test)")
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)
    if args.quick:
        args.physics_s, args.kinematic_s, args.scan_trials, args.peer_s = 0.25, 2.0, 3, 5.0
        args.pairs = 1

    ref = reference_world()
    # warm-up: compile or load every kernel before anything is timed
    our_loop(arena(ref, "tiled", 8), 8, "kinematic", True, 0.3, args.seed)
    our_loop(arena(ref, "tiled", 8), 8, "physics", True, 0.2, args.seed)
    rows = []
    for motion in ("kinematic", "physics"):
        for kind in ("reference", "tiled"):
            for lidar in (False, True):
                for n in SIZES:
                    if kind == "tiled" and n in (1, 8):  # one tile: the reference arena
                        row = dict(next(r for r in rows if r["n"] == n and r["motion"] == motion
                                        and r["lidar"] == lidar and r["kind"] == "reference"))
                    else:
                        sim_s = args.kinematic_s if motion == "kinematic" else args.physics_s
                        row = our_loop(arena(ref, kind, n), n, motion, lidar, sim_s, args.seed)
                    row["kind"] = kind
                    rows.append(row)
                    print(f"{motion:9s} {kind:9s} lidar={lidar!s:5s} N={n:3d}: "
                          f"{row['ms_per_tank_sim_s']:.3f} CPU ms a tank a sim s, rtf {row['rtf']:.2f}",
                          file=sys.stderr, flush=True)
    scans = scan_costs(ref, args.scan_trials, args.seed)

    python = peer_python(args.peer_python)
    peer: list[dict[str, Any]] = []
    measured = False
    why = ""
    if python is not None:
        try:
            peer = [run_peer(python, n, args.peer_s) for n in PEER_SIZES]
            measured = True
        except (subprocess.SubprocessError, OSError, ValueError) as exc:
            why = f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"
            peer = []
    else:
        why = "pybullet_fleet is not importable here and no --peer-python was given"
    if not measured:
        peer = [{"robots": n, "published_ms_per_robot_sim_s": PEER_PUBLISHED[n], "measured": False}
                for n in PEER_SIZES]
        print(f"PyBulletFleet not run ({why}): its figures from the issue are shown, labelled",
              file=sys.stderr)

    pairs = side_by_side(ref, python, args) if measured else []
    print(table(rows, scans, peer, measured))

    def pick(n: int, motion: str, lidar: bool, kind: str) -> dict[str, Any]:
        return next(r for r in rows if (r["n"], r["motion"], r["lidar"], r["kind"]) == (n, motion, lidar, kind))

    def median_ratio(key_ours: str, key_peer: str) -> float | None:
        if not pairs:
            return None
        return round(float(np.median([o[key_ours] for o, _ in pairs])
                           / np.median([q[key_peer] for _, q in pairs])), 3)

    result = {
        "bench": "fleet_scale",
        "scan_cost_64_over_8": round(scans[("tiled", "planar", 64)] / scans[("tiled", "planar", 8)], 3),
        "scan_cost_64_over_8_bullet": round(scans[("tiled", "bullet", 64)] / scans[("tiled", "bullet", 8)], 3),
        "scan_cost_64_over_8_same_arena": round(scans[("reference", "planar", 64)]
                                                / scans[("reference", "planar", 8)], 3),
        "scan_cost_64_over_8_bullet_same_arena": round(scans[("reference", "bullet", 64)]
                                                       / scans[("reference", "bullet", 8)], 3),
        "scan_ms": {f"{k[1]}_{k[0]}_{k[2]}": round(v, 4) for k, v in scans.items()},
        "kinematic_100_lidar_rtf": round(min(pick(100, "kinematic", True, kind)["rtf"]
                                             for kind in ("reference", "tiled")), 3),
        "kinematic_100_lidar_rtf_by_arena": {kind: round(pick(100, "kinematic", True, kind)["rtf"], 3)
                                             for kind in ("reference", "tiled")},
        "per_robot_ms_over_peer": median_ratio("ms_per_tank_sim_s", "ms_per_robot_sim_s_cpu"),
        "per_robot_ms_over_peer_wall": median_ratio("ms_per_tank_sim_s_wall", "ms_per_robot_sim_s"),
        "per_robot_ms_over_peer_pairs": [round(o["ms_per_tank_sim_s"] / q["ms_per_robot_sim_s_cpu"], 3)
                                         for o, q in pairs],
        "peer_measured": measured,
        "peer_not_run_because": why or None,
        "peer": peer,
        "rows": [{k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()} for r in rows],
    }
    return result


if __name__ == "__main__":
    print(json.dumps(main()))
