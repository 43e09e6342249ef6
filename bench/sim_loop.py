"""Benchmark: the testbed's physics loop against the bare pybullet work it needs.

Eight tanks drive between seeded waypoints under their :class:`sim.WaypointController`
at 240 Hz, each with a 1080-beam lidar (``rplidar`` noise) at 10 Hz, in the 15-obstacle
:func:`reference_world`. Three identical scenes run it. On the first, the twin, every
pybullet call that the loop must make - ``stepSimulation``, the one ray batch per scan
tick (its ``rayTestBatch`` calls) and the ``setJointMotorControlArray`` commands - is
logged with its tick (untimed). The second runs the same loop with nothing logged: the
testbed, timed. The third replays the twin's calls: the bare work, timed. They take turns
in one-second chunks (the two timed sides alternating which goes first), so that machine
load hits both timed sides alike, and all three end bit-identical (checked), so they did
the same physics.

The testbed is timed with no instrument in it. Timed with its calls logged, less the
logging's own measured time, the same loop ran 1.7 % slower than untouched (median of 20
chunks side by side): the copies the log keeps take caches, and its wrapper calls cost
time outside its own timer. (That was this script's method before the twin.)

Printed, last line, one JSON object:

``rtf``             simulated seconds per wall second of the testbed loop (one thread)
``bare_rtf``        the same for the replayed bare pybullet work
``overhead_ratio``  testbed wall time / bare wall time: the median over the chunks of
                    the per-chunk ratio (a burst of load from another job lands in one
                    chunk and moves a ratio of totals by several per cent)
``overhead_ratio_total``  the same as a ratio of the totals
``overhead_ratio_chunks``  the per-chunk ratios themselves
``*_cpu``           the same three from process CPU time, which a machine shared with
                    other jobs inflates less than wall time
``teleport_scan_ms``  one teleport plus one 1080-beam scan (scene work included), mean
``replay_identical``  whether the twin, the testbed and the replay ended with every tank
                    pose the same, bit for bit
``bare_ray_batch_ms_cpu``, ``bare_step_us_cpu``  one 8640-ray batch (all the calls it is
                    handed over in) and one physics step of the bare work (CPU time), to
                    show where the time goes
``ray_calls_per_scan``  pybullet calls one fleet scan is handed over in
``gc_passes_testbed``, ``gc_passes_bare``  cyclic-collector passes inside the timed
                    chunks of each side (0: the loop frees what it allocates). The twin's
                    kept calls count towards the collector's next pass (31 young and 3
                    middle passes in 10 sim s, about 4 ms, in the loop logged), so a
                    young-generation pass, untimed, precedes each pair of timed chunks

Run: ``python bench/sim_loop.py [--sim-s 10] [--threads 1]``.

What makes the scene cheap for pybullet
---------------------------------------
Each lever was timed alone, side by side with the scene before it in one process
(minimum over 25 alternating trials on the shared 2-core machine; medians agree within
about 0.1), on the 8640 rays of one fleet scan or on 24 physics steps of 8 driving tanks.
Ratio = time with the lever / time without it. All kept levers leave every ray result
bit-identical.

=================================================================  =======  ==========
lever                                                              ratio    kept
=================================================================  =======  ==========
rays: ground, walls, wheels out of Bullet's ray test (their masks  0.65     yes
  lack the ray callback's group; ``collisionFilterMask`` alone
  filters hits only after the full narrowphase test)
rays: one mesh body per obstacle instead of one merged mesh        0.88     yes
rays: 512 rays per ``rayTestBatch`` call instead of one call       0.79     yes
  (1080: 0.84, 2048: 0.97, 4096: 1.00; the per-ray result tuples
  outgrow the caches)
rays: the three together                                           0.52     yes
rays: circle tolerance 0.25 mm / 1 mm instead of 0.1 mm            ~1.0     no (noise)
rays: circle tolerance 5 mm                                        0.92     no: grazing
  beams then miss by metres
rays: prisms 0.2 m tall instead of 0.5 m                           1.01     no
rays: no body ray-tested at all (the floor: pybullet's per-ray     0.56     -
  plumbing and result tuples, out of reach from Python)
physics: contact points solved only when touching (contact         0.57     yes
  processing threshold 0 on the tank links; wheels alone 0.63)
physics: 5 solver iterations instead of 10 (after the above)       0.92     no: accuracy
physics: friction anchors off                                      0.99     no
physics: wheels collide with the ground only                       1.02     no
physics: walls as four boxes instead of one mesh                   0.97     no (noise)
physics: contact breaking threshold 5 mm (after the above)         0.99     no
physics: split impulse off, island size 1024, cone friction on     1.0      no
loop: the controller's safety check compiled (per control call     -        yes
  32 us -> 0.2 us) and the near-return filter (26 us -> 2 us)
loop: the scan's ray, fraction and range arrays reused scan after  -        yes
  scan (fresh 200 kB arrays cost about 40 us each in page faults)
loop: jittered beam directions by series instead of cos and sin    0.62     yes
  (the segment kernel; exact to rounding below 2 degrees)
loop: scan validation in one compiled pass (per scan 25 -> 15 us)  -        yes
loop: enum members the control loop tests as module names (3.11    -        yes
  looks each up for 0.2 us): 8 idle controller updates 6.2 -> 2.4
  us, one control step 12 -> 7.7 us; derived constants of the
  control law worked out once a config
loop: a scan's random numbers in one compiled call (numba's        -        yes
  Generator: numpy's algorithms, the same numbers): warm 203 ->
  85 us a scan, in the loop draw + kernels 400 -> 330 us
loop: dropouts as geometric gaps (one exponential a dropped beam   -        yes
  instead of a uniform a beam; still iid Bernoulli): the draw in
  the loop 157 -> 123 us a scan
loop: the sensors' parameters per lidar, not repeated per beam;    -        yes
  ranges sliced by bounds, not ``np.split``: range kernel 55 -> 47
  us, Scene.scan's own lines 80 -> 54 us a scan (segment kernel
  unchanged: its writes dominate)
loop: the control instant trimmed (pose read with ``yaw_of``       -        yes
  written out, clip by comparisons, stuck window tested before the
  call), ``status.active`` a member attribute (50 -> 22 ns): one
  control instant 7.2 -> 6.2 us, controllers 4.3 -> 3.7 ms a sim s
loop: the hit fractions read out of the result tuples by their     ~0.99    no: under
  memory, in compiled code (a reader of CPython's object layout),            10 %, removed
  not by ``np.fromiter`` over ``itemgetter(2)``: about 27 -> 8 ns a
  ray
=================================================================  =======  ==========

Before these levers (same command, same machine): ``rtf`` 2.2, ``bare_rtf`` 2.45,
``overhead_ratio`` 1.12, ``bare_ray_batch_ms_cpu`` 31.5, ``bare_step_us_cpu`` 364.
The loop levers together, the code before and after them run in turns (five runs each,
medians, one slow stretch of the machine): ``rtf`` 3.28 -> 3.38, overhead (ratio of
totals, logging included on both sides) 1.197 -> 1.166, and the reported
``overhead_ratio`` 1.151 (range 1.135-1.163) after them.

The four loop levers after those, the code before and after them run in turns on a busy
machine (medians of four 30-s runs each): ``overhead_ratio`` 1.170 -> 1.153, ``rtf``
7.8 -> 8.0; of six 10-s runs each, 1.179 -> 1.171 (range of either about 0.03).

The tuple reader (removed: kept only if worth more than 10 % of the loop; the 8-tank loop
with it and without it on two identical scenes in one process, 1-s chunks in turns, 30
pairs, CPU time: median ratio 1.01 on a loaded machine, no gain to measure). Earlier, the
code before and after it run in turns (medians of four 30-s runs each): timed as this
script did before the twin (the testbed logged, less the logging's time),
``overhead_ratio`` 1.163 -> 1.140 (runs 1.149-1.164 -> 1.130-1.153); timed as now, 1.152
-> 1.127 (runs 1.140-1.158 -> 1.121-1.131), ``rtf`` 7.7 -> 7.8. Of the fall from 1.163 to
1.127, about 0.025 is the reader (about 2 % of the loop) and 0.011 the instrument.

Where the testbed's own time goes, in the loop (timed around each piece, so caches as
the loop leaves them), per simulated second of 8 tanks (10 scans of 8 x 1080 beams, 240
ticks), against about 105 ms of bare work: reading the hit fractions out of pybullet's
result tuples 0.8 ms with the compiled reader (4.8 us a call of 512 rays; 2.3 ms with
``np.fromiter`` over ``itemgetter(2)``, as now, the fastest pure-Python way tried:
``array.array`` 1.8 x, a list comprehension 1.3 x, ``zip`` 2.5 x, a structured array 20 x), the random draws 1.2 ms
(17280 normals at about 4 ns warm: the floor of numpy's ziggurat), the segment kernel
1.1 ms, eight ``perception.Scan`` a scan 1.2 ms (15 us each in the loop, 6 us warm), each
controller's near returns 0.6 ms, the range kernel 0.5 ms, Scene.scan's own lines 0.5 ms;
the control instants 3 ms (480 at 6.2 us, the motor command's 1.5 us included, plus the
pose read, ``getBasePositionAndOrientation``, 1.8 us: 1 ms a sim s that the bare work
does not make); the loop itself, the due-lidar tests and idle controller updates of a
tick, 3 us warm (0.8 ms a sim s), though all that lies outside the pieces above comes to
about 3 ms timed in the loop (the timers' own calls included). pybullet itself runs a
little slower in the testbed than in the replay (sampled by ``perf``, each side on a
thread of its own: 96.3 against 94.9 ms a sim s), the caches the testbed's own work
takes. Freeing the result tuples (0.6 ms a scan) is part of the bare work on both sides.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

# Run as a script, this folder comes first on sys.path, and its perception.py (a sibling
# benchmark) would shadow the perception package: drop the folder, add the project root.
HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(HERE.parent))

import numpy as np  # noqa: E402
import shapely  # noqa: E402
import shapely.affinity  # noqa: E402
from shapely.geometry import Point, Polygon  # noqa: E402

import sim  # noqa: E402
import sim.raybatch  # noqa: E402
import sim.tank  # noqa: E402
from sim._quiet_import import import_pybullet  # noqa: E402
from sim import LidarConfig, Scene, SceneConfig, WaypointController  # noqa: E402
from worlds import Obstacle, ObstacleKind, Pose2, World  # noqa: E402

pybullet = import_pybullet()  # the module the scene uses, its banner dropped

N_TANKS = 8
N_BEAMS = 1080


def reference_world() -> World:
    """The benchmark scene: a 10 m x 10 m arena with 15 obstacles and 8 start poses.

    Seven cylinders, seven boxes (three rotated) and one non-convex U-shaped polygon, laid
    out by hand so that lanes stay open between them.
    """
    cylinders = [(-3.0, 3.2, 0.35), (-0.5, 3.6, 0.25), (2.2, 2.6, 0.5), (3.8, -0.2, 0.3),
                 (-3.6, -0.8, 0.45), (0.6, -1.2, 0.4), (-1.2, -3.8, 0.3)]
    obstacles = [Obstacle(f"cylinder{i}", ObstacleKind.CIRCLE, Point(x, y).buffer(r, 128),
                          circle=(x, y, r)) for i, (x, y, r) in enumerate(cylinders)]
    boxes = [(-1.8, 1.4, 0.8, 0.5, 0.0), (1.0, 1.0, 0.6, 0.6, 0.4), (3.5, 3.8, 1.0, 0.4, 0.0),
             (3.2, -2.8, 0.7, 1.0, -0.3), (-3.4, -3.4, 0.9, 0.5, 0.0), (2.0, -4.0, 1.2, 0.3, 0.0),
             (-4.2, 1.3, 0.4, 1.2, 0.2)]
    for i, (x, y, length, width, yaw) in enumerate(boxes):
        rect = shapely.affinity.rotate(shapely.box(-length / 2, -width / 2, length / 2, width / 2),
                                       yaw, use_radians=True, origin=(0, 0))
        obstacles.append(Obstacle(f"box{i}", ObstacleKind.BOX, shapely.affinity.translate(rect, x, y)))
    u_shape = Polygon([(-1.0, -0.2), (0.2, -0.2), (0.2, 0.0), (-0.8, 0.0), (-0.8, 1.0),
                       (0.2, 1.0), (0.2, 1.2), (-1.0, 1.2)])
    obstacles.append(Obstacle("u_bay", ObstacleKind.POLYGON, shapely.affinity.translate(u_shape, 0.0, -0.4)))
    starts = tuple(Pose2(x, y, yaw) for x, y, yaw in [
        (-4.3, 4.3, 0.0), (0.9, 4.3, math.pi), (4.3, 1.4, -math.pi / 2), (4.3, -4.3, math.pi / 2),
        (-0.2, -2.6, 0.0), (-4.3, -2.2, 0.0), (-2.4, 0.0, math.pi / 2), (1.8, -0.6, 0.0)])
    return World(name="bench_reference", domain=(-5.0, -5.0, 5.0, 5.0), obstacles=tuple(obstacles),
                 starts=starts, note="sim benchmark scene: 7 cylinders, 7 boxes, 1 U polygon")


def reference_lidar() -> LidarConfig:
    """1080 beams at 10 Hz with ``rplidar`` noise."""
    return LidarConfig.preset("rplidar", n_beams=N_BEAMS)


def free_points(world: World, rng: np.random.Generator, count: int, clearance_m: float) -> np.ndarray:
    """``(count, 2)`` seeded points at least ``clearance_m`` from obstacles and walls."""
    xmin, ymin, xmax, ymax = world.domain
    inner = shapely.box(xmin + clearance_m, ymin + clearance_m, xmax - clearance_m, ymax - clearance_m)
    blocked = world.obstacle_union().buffer(clearance_m)
    out: list[tuple[float, float]] = []
    while len(out) < count:
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        pt = Point(x, y)
        if inner.contains(pt) and not blocked.contains(pt):
            out.append((x, y))
    return np.array(out)


class CallLog:
    """pybullet calls of the loop, stamped with the tick they were made at.

    (A plain class: this file is also loaded by ``bench/perception.py`` without being
    registered as a module, where dataclasses cannot resolve their module.)
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.events: list[tuple[int, str, tuple, dict]] = []

    def clear(self) -> None:
        self.events.clear()

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        events = self.events

        def logged(*args: Any, **kwargs: Any) -> Any:
            # Array arguments are logged as copies: the scene reuses its ray buffers scan
            # after scan, so a logged view would replay the last scan's rays.
            kept = tuple(np.array(a) if isinstance(a, np.ndarray) else a for a in args)
            events.append((self.scene.tick, name, kept, kwargs))
            return fn(*args, **kwargs)

        return logged


LOGGED_MODULES = (sim.tank, sim.raybatch)


def logging_proxy(log: CallLog) -> types.ModuleType:
    """A stand-in for ``pybullet`` that routes the motor and ray calls through ``log``
    (given to :data:`LOGGED_MODULES` as their ``p`` by :func:`use`)."""
    proxy = types.ModuleType("pybullet_logged")
    proxy.__dict__.update(pybullet.__dict__)
    proxy.setJointMotorControlArray = log.wrap("setJointMotorControlArray", pybullet.setJointMotorControlArray)
    proxy.rayTestBatch = log.wrap("rayTestBatch", pybullet.rayTestBatch)
    return proxy


def use(proxy: types.ModuleType | None) -> None:
    """Give :data:`LOGGED_MODULES` this ``pybullet`` stand-in (``None``: pybullet again)."""
    for module in LOGGED_MODULES:
        module.p = pybullet if proxy is None else proxy  # type: ignore[attr-defined]


def build(world: World, config: SceneConfig) -> tuple[Scene, list[sim.Tank]]:
    scene = Scene(world, config)
    tanks = [scene.add_tank(pose) for pose in world.starts[:N_TANKS]]
    return scene, tanks


def testbed_chunk(scene: Scene, lidars: list[sim.Lidar], ctls: list[WaypointController],
                  goals: list[np.ndarray], cursor: list[int], rng: np.random.Generator, ticks: int) -> None:
    """The testbed loop: scans when due, controllers every tick, new goal on arrival."""
    n = len(lidars)
    for _ in range(ticks):
        t = scene.time_s
        scans: list[Any] = [None] * n
        due = [i for i in range(n) if lidars[i].due(t)]
        if due:
            for i, scan in zip(due, scene.scan([lidars[i] for i in due], rng)):
                scans[i] = scan
        for i, ctl in enumerate(ctls):
            if not ctl.update(scans[i]).active:
                cursor[i] += 1
                ctl.set_target(goals[i][cursor[i] % len(goals[i])])
        scene.step()


def bare_chunk(client: int, per_tick: list[list[tuple[Callable[..., Any], tuple, dict]]]) -> None:
    """Replay of the logged pybullet work: motor commands, ray batches, steps."""
    step = pybullet.stepSimulation
    for calls in per_tick:
        for fn, args, kwargs in calls:
            fn(*args, **kwargs)
        step(physicsClientId=client)


def group_events(events: list[tuple[int, str, tuple, dict]], t0: int, t1: int, client: int) -> list[list]:
    per_tick: list[list] = [[] for _ in range(t1 - t0)]
    for tick, name, args, kwargs in events:
        if t0 <= tick < t1:
            kw = dict(kwargs)
            kw["physicsClientId"] = client
            per_tick[tick - t0].append((getattr(pybullet, name), args, kw))
    return per_tick


def teleport_scan_ms(world: World, config: SceneConfig, rng: np.random.Generator, n: int = 40) -> float:
    """Mean wall time of one teleport plus one 1080-beam scan at a fresh vantage point."""
    with Scene(world, config) as scene:
        tank = scene.add_tank(world.starts[0])
        lidar = sim.Lidar(tank, reference_lidar())
        points = free_points(world, rng, n, 0.3)
        yaws = rng.uniform(-math.pi, math.pi, n)
        scene.scan([lidar], rng)  # warm-up: compiles or loads the scan kernels
        t0 = time.perf_counter()
        for (x, y), yaw in zip(points, yaws):
            tank.teleport(Pose2(float(x), float(y), float(yaw)))
            scene.scan([lidar], rng)
        return (time.perf_counter() - t0) / n * 1e3


def drive(world: World, tanks: list[sim.Tank], seed: int) -> tuple[list[sim.Lidar], list[WaypointController],
                                                               list[np.ndarray], list[int]]:
    """A lidar and a controller on each tank, its seeded goals, and the first one set."""
    lidars = [sim.Lidar(t, reference_lidar()) for t in tanks]
    ctls = [WaypointController(t) for t in tanks]
    goal_rng = np.random.default_rng(seed)
    goals = [free_points(world, goal_rng, 12, 0.35) for _ in tanks]
    for ctl, g in zip(ctls, goals):
        ctl.set_target(g[0])
    return lidars, ctls, goals, [0] * len(tanks)


def collections() -> int:
    """Cyclic-collector passes so far, all generations."""
    return sum(g["collections"] for g in gc.get_stats())


def timed(fn: Callable[[], None]) -> tuple[float, float, int]:
    """Wall time (s), process CPU time (s) and collector passes of ``fn()``."""
    g0 = collections()
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0, collections() - g0


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=10.0, help="simulated seconds to run")
    ap.add_argument("--chunk-s", type=float, default=1.0, help="interleaving chunk, simulated seconds")
    ap.add_argument("--threads", type=int, default=1, help="rayTestBatch numThreads")
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)

    world = reference_world()
    config = SceneConfig(ray_threads=args.threads)
    # First, and also the warm-up: the scan kernels are compiled (or loaded) on first use.
    tele_ms = teleport_scan_ms(world, config, np.random.default_rng(args.seed + 2))
    # Three identical scenes: the twin runs the loop with its pybullet calls logged
    # (untimed), the scene runs it again untouched (timed: the testbed), the replica
    # replays the twin's calls (timed: the bare work).
    (twin, twin_tanks), (scene, tanks), (replica, replica_tanks) = (build(world, config) for _ in range(3))
    try:
        log = CallLog(twin)
        proxy = logging_proxy(log)
        twin_fleet = drive(world, twin_tanks, args.seed)
        lidars, ctls, goals, cursor = drive(world, tanks, args.seed)
        twin_rng = np.random.default_rng(args.seed + 1)
        noise_rng = np.random.default_rng(args.seed + 1)

        chunk = max(1, round(args.chunk_s / scene.dt_s))
        total = max(1, round(args.sim_s / scene.dt_s))
        walls = {"testbed": 0.0, "bare": 0.0}
        cpus = {"testbed": 0.0, "bare": 0.0}
        gc_passes = {"testbed": 0, "bare": 0}
        chunk_ratios: list[float] = []
        chunk_ratios_cpu: list[float] = []
        done = 0
        while done < total:
            n = min(chunk, total - done)
            log.clear()
            use(proxy)
            try:
                testbed_chunk(twin, *twin_fleet, twin_rng, n)
            finally:
                use(None)
            per_tick = group_events(log.events, done, done + n, replica.client_id)
            # The twin's kept calls count towards the collector's next pass: start the
            # timed chunks from none, so that any pass in them is their own. A young
            # pass only: a full one also empties the free lists of tuples and floats,
            # and the loop's refilling of them then runs two passes a chunk.
            gc.collect(0)
            sides = {
                "testbed": lambda: testbed_chunk(scene, lidars, ctls, goals, cursor, noise_rng, n),
                "bare": lambda: bare_chunk(replica.client_id, per_tick),
            }
            # The two timed sides take turns going first.
            order = ("testbed", "bare") if len(chunk_ratios) % 2 == 0 else ("bare", "testbed")
            wall: dict[str, float] = {}
            cpu: dict[str, float] = {}
            for side in order:
                wall[side], cpu[side], passes = timed(sides[side])
                walls[side] += wall[side]
                cpus[side] += cpu[side]
                gc_passes[side] += passes
            chunk_ratios.append(wall["testbed"] / wall["bare"])
            chunk_ratios_cpu.append(cpu["testbed"] / cpu["bare"])
            done += n
        arrivals = sum(cursor)
        identical = all(
            pybullet.getBasePositionAndOrientation(a.body_id, physicsClientId=twin.client_id)
            == pybullet.getBasePositionAndOrientation(b.body_id, physicsClientId=scene.client_id)
            == pybullet.getBasePositionAndOrientation(c.body_id, physicsClientId=replica.client_id)
            for a, b, c in zip(twin_tanks, tanks, replica_tanks)
        )
        statuses = [c.status.value for c in ctls]
        # Where the bare time goes: the last scan tick's ray batch (all its calls) and plain
        # steps, timed on the replica.
        last = max(tick for tick, name, _, _ in log.events if name == "rayTestBatch")
        ray_calls = [(a, dict(kw, physicsClientId=replica.client_id))
                     for tick, name, a, kw in log.events if name == "rayTestBatch" and tick == last]
        c0 = time.process_time()
        for _ in range(10):
            for a, kw in ray_calls:
                pybullet.rayTestBatch(*a, **kw)
        ray_ms = (time.process_time() - c0) / 10 * 1e3
        c0 = time.process_time()
        for _ in range(240):
            pybullet.stepSimulation(physicsClientId=replica.client_id)
        step_us = (time.process_time() - c0) / 240 * 1e6
    finally:
        for sc in (twin, scene, replica):
            sc.close()
    sim_s = total * scene.dt_s
    wall_testbed, wall_bare = walls["testbed"], walls["bare"]
    result = {
        "bench": "sim_loop",
        "tanks": len(tanks),
        "beams": N_BEAMS,
        "physics_hz": 1.0 / scene.dt_s,
        "lidar_hz": reference_lidar().rate_hz,
        "obstacles": len(world.obstacles),
        "ray_threads": args.threads,
        "sim_s": sim_s,
        "testbed_wall_s": round(wall_testbed, 4),
        "bare_wall_s": round(wall_bare, 4),
        "rtf": round(sim_s / wall_testbed, 3),
        "bare_rtf": round(sim_s / wall_bare, 3),
        "overhead_ratio": round(float(np.median(chunk_ratios)), 4),
        "overhead_ratio_total": round(wall_testbed / wall_bare, 4),
        "overhead_ratio_chunks": [round(r, 3) for r in chunk_ratios],
        "rtf_cpu": round(sim_s / cpus["testbed"], 3),
        "bare_rtf_cpu": round(sim_s / cpus["bare"], 3),
        "overhead_ratio_cpu": round(float(np.median(chunk_ratios_cpu)), 4),
        "teleport_scan_ms": round(tele_ms, 3),
        "bare_ray_batch_ms_cpu": round(ray_ms, 2),
        "bare_step_us_cpu": round(step_us, 1),
        "ray_calls_per_scan": len(ray_calls),
        "gc_passes_testbed": gc_passes["testbed"],
        "gc_passes_bare": gc_passes["bare"],
        "replay_identical": bool(identical),
        "goals_reached_or_replaced": arrivals,
        "final_status": statuses,
    }
    return result


if __name__ == "__main__":
    out = main()
    print(f"testbed {out['testbed_wall_s']} s, bare {out['bare_wall_s']} s for {out['sim_s']} sim s", file=sys.stderr)
    print(json.dumps(out))
