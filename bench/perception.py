"""Benchmark: the per-scan perception pipeline against the ray test that produced the scan,
and the exact TV solver against scikit-image's Chambolle iteration.

``pipeline_over_raycast``
    Median wall time of the whole per-scan pipeline - ``perception.visibility``: binning
    with originators, exact TV, edges, ENO p = 3 with both derivatives and the curvature
    (eq. 28) at every originator, and the horizons with all their fields (as arrays; the
    ``Horizon`` objects are built on first access of ``vis.horizons`` and timed apart as
    ``horizon_objects_us``) - on a noisy 1080-beam scan, over the median wall time of one
    1080-beam ``rayTestBatch`` (``_min``: the same from the fastest runs of each scan,
    which a loaded machine disturbs least) in the reference scene of
    ``bench/sim_loop.py`` (15 obstacles: cylinders, boxes, one non-convex polygon). When
    the ``sim`` package or that script is not importable, an equivalent pybullet scene is
    built here (15 static obstacles in a 4 m arena, one of them a concave mesh).
``robust_over_paper``
    Median time of the pipeline with ``VisibilityConfig.robust()`` (circle fits at the
    noise's scale, edges confirmed against the noise: ``perception.arcfit``) over that with
    ``VisibilityConfig.paper()`` (TV + ENO + eq. 28, eq. 4 alone) on the same scans, side
    by side (``paper_pipeline_us`` the latter's time). The issue allows at most 2.
``tv_speedup_vs_skimage``
    Median time of ``skimage.restoration.denoise_tv_chambolle`` at its default tolerance
    over that of ``perception.tv_denoise_1d`` on the same signal with the same weight
    (both minimise ``1/2 |x - y|^2 + w TV(x)``; checked by running the Chambolle
    iteration to convergence), per scan, then the median over the scans (the
    ``_range`` is the spread over the scans: scikit-image's iteration count varies
    several-fold with the signal). The signal is each scan's 1080 beam ranges, no-return
    beams at the maximum range as the binning stores them: the issue asks for the
    speed-up "on the same signal" and sizes the direct solver's floor at 1080 samples,
    the scan's beams. ``tv_speedup_vs_skimage_binned`` is the same on each scan's binned
    ranges (the bins holding data, 720 at the default grid), the signal the pipeline
    itself denoises; both are printed. ``_min``: the same from the fastest runs, which
    a loaded machine disturbs least.
``tv_energy_ratio``
    ROF energy of our output over that of scikit-image's on the first scan's signal
    (``<= 1``: ours is the exact minimiser).

Every call runs on a new input: each round calls one side on every scan in turn, then
the other side on every scan (``rotate``), so that machine load hits both sides alike
and no call sees the input of the call before it, as in a run, where every scan is new.
Repeating one input flatters whatever branches on its data: the CPU's branch predictor
learns the input's branches over a few calls (on the reference scans the exact TV sweep
then runs 3.4 x faster, the whole pipeline 1.35 x; the ray test and scikit-image's
iteration, which branch little on the data, not at all). The ``_repeated`` figures time
one input at a time in alternating blocks of ten calls each way, as this script did
before: they are printed for comparison only. The pipeline figures take at least
``PIPELINE_ROUNDS`` rounds.

Levers measured (bit-identical outputs throughout; minima of many calls on the
reference scans, one shared 2-core machine whose speed drifts up to two-fold between
minutes, so compare within a run). The rows above the line "measured on new inputs"
were timed on one input repeated, the way this script timed until then; they
overstate what removing a branch the data decides is worth against keeping it:

=========================================================  ============================
lever                                                      effect
=========================================================  ============================
TV sweep: flat scratch (three 1-D knot tables, upper       ``open_tv_into`` 9.5 -> 6.4
bounds, lower bounds in the output), sentinel knots,       us (1080 samples), 59 -> 33
unsigned indices, no division-by-zero branch, finiteness   us (4320, oblique wall);
tested in the sweep; wrapper: 3-argument call, np.empty    ``tv_denoise_1d`` 11.4 -> 7.8
TV: end knots cached in registers                          13 % slower, dropped
TV: knot tables interleaved in one strided array           8 % slower, dropped
TV: branch-free backward clip (min/max)                    40 % slower, dropped
pipeline call: the scan's read-only arrays as they are     ``visibility`` 74 -> 67 us
(yaw added in the kernel), config as one (12,) array,      (-9 %)
horizons as one (k, 12) table (one array fewer to box)
node derivatives and curvature in one pass (no d1/d2)      about -1.5 us
per-piece ENO helpers inlined into eno_build_into          ``eno_build_into`` -6 %
binning: runs of beams in one bin merged from registers    no change, dropped
ENO stencils through row views                             no change, dropped
Horner inlined / by row index in the curvature loop        no change / 25 % slower
ENO: node-less rows set in the link pass, DATA rows once   no change, dropped
ENO build in three passes (one walk lists every piece's    ``eno_build`` 17.8 -> 16.0
nodes in one table; one divided-difference sweep)          us (kernel alone, boxing
                                                           included)
ENO stencils: unsigned indices, selects for the choice     16.0 -> 14.0 us
ENO: the default order 3 passed as a constant (its         about -1.5 us
level loop unrolls)
ENO choice by selects alone (signed indices)               no change
horizons written straight into the (k, 12) table           about -0.4 us (pipeline)
binning: the nearer return by selects, not a branch        +0.5 us, dropped
binning: unsigned bin index                                no change, dropped
Visibility fields as views made on first access            ``visibility`` -3.7 us,
                                                           but reading 8 fields then
                                                           costs 9 us more: dropped
the four kept rows above together, old and new package    ``visibility`` 52.5 -> 47.4
run in turns (this script, two runs each)                  us, ``pipeline_over_raycast``
                                                           0.073 -> 0.066 (repeated)
measured on new inputs (scans rotated):                    
TV: the first pop of each side and the backward clip by    ``tv_denoise_1d`` 18.9 ->
selects, not branches                                      17.2 us (repeated: 5.7 ->
                                                           7.2); in the pipeline no
                                                           change
TV: the second pop by selects too                          21.6 against 17.4 us, dropped
TV: the first two pops of each side by selects, a branch   ``tv_denoise_1d`` x 1.23-1.32
only for a third (25 % of samples pop two or more, 7 %     (bit-identical; the selects
three or more, on the reference scans)                     chain each sample to the
                                                           last), dropped
TV: the pop loop entered without testing the first pop     ``tv_denoise_1d`` x 1.25-1.28,
(it cannot pop then: the same comparison)                  dropped
TV: the first test of each side from the new knot's        ``tv_denoise_1d`` x 0.96-0.99,
numerator and slope, so that it does not wait for the      rounding-level changes to the
division that places the knot                              output: dropped
the three TV rows above: the old and new ``tv.py`` in one  new time / old time, medians
process, rounds alternating over new signals               of the 12 reference scans
binning: the nearer return by selects                      +2 us, dropped
TV: the end knots' lines kept in registers, the first two  ``tv_denoise_1d`` 18.4 against
pops of each side tested from them as products (no         18.5 us (repeated: 9.6 against
division waited for); the compiler turns the tests into    6.7), dropped
branches
TV: the same with the two pops by 0/1 factors (no branch   ``open_tv_into`` 17.8-25.0
but the test for a third pop)                              against 16.5-19.6 us (new),
                                                           16.5-21.1 against 4.2-8.8
                                                           (repeated): dropped
TV: two sweeps in one loop, each on half of the signal     17.0 against 16.5 us for one
(as a solver meeting in the middle would run them)         sweep over both halves (4.4
                                                           against 4.2 repeated): the
                                                           mispredicted pops bound the
                                                           sweep, not its dependency
                                                           chain: dropped
curvature at the nodes: Horner over all order + 1 levels   -0.5 to -3 us (within the
(the unused ones are zero: bit-identical), curvature by    noise); by selects no gain:
selects                                                    dropped
all kept levers, old and new package in one process        ``visibility`` x 0.91,
(alternating, minima per scan)                             ``tv_denoise_1d`` x 0.62
the same, instructions per call counted by valgrind        ``visibility`` 771k -> 671k,
(callgrind; independent of machine load)                   ``tv_denoise_1d`` 139k -> 92k
=========================================================  ============================

Where the pipeline's time goes (per 1080-beam scan, warm, medians): the fused kernel 58
us on new inputs (43 on one repeated) of ``visibility``'s 63 (48); each stage's kernel
called alone (its outputs boxed), new inputs (repeated): binning 9.8 (9.5), TV of the
720 bins 11.4 (6.7), edges 5.2 (4.9), ENO build 16.4 (14.8; stencils about 6, divided
differences 2.5, vectorised, the walk and the rows the rest), horizons 7.3 (7.2; four
trigonometric calls each); the curvature at the nodes and the kernel's other loops the
rest; Python around the call 5 (the dispatch of nine arguments 0.5, boxing five arrays
1.5, read-only flags and 17 views). The TV sweep is bound by the pops its data decide:
on a new 1080-sample signal it runs at about 16 ns a sample. Sampling the kernel
(``perf``, symbols from the compiled library) shows no other single hot spot.
Right after a block of ray tests the first pipeline call takes about twice as long as
a warm one and the next few 10-30 % longer (caches and branch predictors hold the ray
test's state), which the per-scan medians include, as a simulation loop would.
Run: ``python bench/perception.py [--repeats 200]``. The last line printed is one JSON
object.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# This script is named like the package it measures: keep its own folder off the path.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != HERE]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pybullet  # noqa: E402

import perception  # noqa: E402
from perception import Scan, VisibilityConfig, rof_energy, tv_denoise_1d, visibility  # noqa: E402

N_BEAMS = 1080
#: Least rounds (calls per scan, each side) for the pipeline-over-ray-test figures.
PIPELINE_ROUNDS = 50


def _load_sim_loop() -> Any | None:
    path = HERE / "sim_loop.py"
    if not path.exists():
        return None
    try:
        spec = importlib.util.spec_from_file_location("bench_sim_loop", path)
        module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
        sys.modules[spec.name] = module  # type: ignore[union-attr]
        spec.loader.exec_module(module)  # type: ignore[union-attr]
        return module
    except Exception:  # the sim side may be mid-change; fall back to our own scene
        sys.modules.pop("bench_sim_loop", None)
        return None


class ReferenceScene:
    """The reference scene of ``bench/sim_loop.py``: real scans from ``sim``."""

    name = "sim_loop.reference_world"

    def __init__(self, sim_loop: Any, rng: np.random.Generator) -> None:
        import sim
        from worlds import Pose2

        self.world = sim_loop.reference_world()
        self.scene = sim.Scene(self.world, sim.SceneConfig())
        self.tank = self.scene.add_tank(self.world.starts[0])
        self.lidar_config = sim_loop.reference_lidar()
        self.lidar = sim.Lidar(self.tank, self.lidar_config)
        self.rng = rng
        self.points = sim_loop.free_points(self.world, rng, 12, 0.4)
        self._pose2 = Pose2
        self.sigma_m = float(self.lidar_config.sigma_m)
        self.sigma_rel = float(self.lidar_config.sigma_rel)
        self.max_range_m = float(self.lidar_config.max_range_m)
        self.z = float(self.lidar_config.height_m)

    def scans(self) -> list[Scan]:
        out = []
        for x, y in self.points:
            self.tank.teleport(self._pose2(float(x), float(y), float(self.rng.uniform(-math.pi, math.pi))))
            out.extend(self.scene.scan([self.lidar], self.rng))
        return out

    def ray_call(self, origin: np.ndarray):
        import sim.raybatch as rb

        a = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
        starts = np.column_stack((np.full(N_BEAMS, origin[0]), np.full(N_BEAMS, origin[1]),
                                  np.full(N_BEAMS, self.z)))
        ends = starts + np.column_stack((self.max_range_m * np.cos(a), self.max_range_m * np.sin(a),
                                         np.zeros(N_BEAMS)))
        cid = self.scene.client_id
        return lambda: pybullet.rayTestBatch(starts, ends, numThreads=1,
                                             collisionFilterMask=rb.GROUP_SOLID, physicsClientId=cid)

    def close(self) -> None:
        self.scene.close()


class OwnScene:
    """15 static obstacles (cylinders, boxes, one concave mesh) in a 4 m arena."""

    name = "own_4m_arena"

    def __init__(self, rng: np.random.Generator) -> None:
        self.cid = pybullet.connect(pybullet.DIRECT)
        self.rng = rng
        self.sigma_m = 0.01
        self.sigma_rel = 0.0
        self.max_range_m = 8.0
        self.z = 0.2
        h = 0.25
        spots = [(-1.4, -1.3), (-0.3, -1.5), (0.9, -1.2), (1.5, -0.2), (1.3, 1.1), (0.3, 1.5),
                 (-0.9, 1.3), (-1.6, 0.3), (-0.6, -0.5), (0.6, 0.1), (-0.1, 0.8), (1.0, -0.6),
                 (-1.2, -0.4), (0.2, -0.9)]
        for i, (x, y) in enumerate(spots):
            if i % 2 == 0:
                shape = pybullet.createCollisionShape(pybullet.GEOM_CYLINDER, radius=0.15 + 0.02 * (i % 3),
                                                      height=2 * h, physicsClientId=self.cid)
            else:
                shape = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.18, 0.12, h],
                                                      physicsClientId=self.cid)
            pybullet.createMultiBody(0, shape, basePosition=[x, y, h], baseOrientation=
                                     pybullet.getQuaternionFromEuler([0, 0, 0.3 * i]), physicsClientId=self.cid)
        # A U-shaped prism as one static concave triangle mesh.
        u = [(-0.3, -0.3), (0.3, -0.3), (0.3, -0.2), (-0.2, -0.2), (-0.2, 0.2), (0.3, 0.2), (0.3, 0.3), (-0.3, 0.3)]
        verts = [(x, y, 0.0) for x, y in u] + [(x, y, 2 * h) for x, y in u]
        n = len(u)
        tris = []
        for k in range(n):  # side walls
            j = (k + 1) % n
            tris += [k, j, n + j, k, n + j, n + k]
        caps = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 7), (4, 5, 6), (4, 6, 7)]
        for a, b, c in caps:
            tris += [a, c, b, n + a, n + b, n + c]
        mesh = pybullet.createCollisionShape(pybullet.GEOM_MESH, vertices=verts, indices=tris,
                                             flags=pybullet.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=self.cid)
        pybullet.createMultiBody(0, mesh, basePosition=[-0.2, 0.3, 0.0], physicsClientId=self.cid)
        for x, y, hx, hy in [(0, 2.05, 2.1, 0.05), (0, -2.05, 2.1, 0.05), (2.05, 0, 0.05, 2.1), (-2.05, 0, 0.05, 2.1)]:
            wall = pybullet.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[hx, hy, h], physicsClientId=self.cid)
            pybullet.createMultiBody(0, wall, basePosition=[x, y, h], physicsClientId=self.cid)

    def _ranges(self, origin: np.ndarray) -> np.ndarray:
        a = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
        starts = np.column_stack((np.full(N_BEAMS, origin[0]), np.full(N_BEAMS, origin[1]), np.full(N_BEAMS, self.z)))
        ends = starts + np.column_stack((self.max_range_m * np.cos(a), self.max_range_m * np.sin(a), np.zeros(N_BEAMS)))
        res = pybullet.rayTestBatch(starts, ends, physicsClientId=self.cid)
        frac = np.array([r[2] for r in res])
        r = np.where(frac < 1.0, frac * self.max_range_m, np.inf)
        return r

    def scans(self) -> list[Scan]:
        out = []
        a = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
        for origin in ([0.0, -0.2], [-1.0, 0.9], [1.2, 0.5], [-1.7, -1.7]):
            r = self._ranges(np.array(origin))
            r = np.where(np.isfinite(r), np.abs(r + self.rng.normal(0.0, self.sigma_m, N_BEAMS)), r)
            out.append(Scan(angles=a, ranges=r, pose=np.array([origin[0], origin[1], 0.0]),
                            max_range_m=self.max_range_m))
        return out

    def ray_call(self, origin: np.ndarray):
        a = np.linspace(-math.pi, math.pi, N_BEAMS, endpoint=False)
        starts = np.column_stack((np.full(N_BEAMS, origin[0]), np.full(N_BEAMS, origin[1]), np.full(N_BEAMS, self.z)))
        ends = starts + np.column_stack((self.max_range_m * np.cos(a), self.max_range_m * np.sin(a), np.zeros(N_BEAMS)))
        return lambda: pybullet.rayTestBatch(starts, ends, physicsClientId=self.cid)

    def close(self) -> None:
        pybullet.disconnect(self.cid)


def pipeline(scan: Scan, config: VisibilityConfig) -> perception.Visibility:
    return visibility(scan, config)


def pipeline_with_objects(scan: Scan, config: VisibilityConfig) -> perception.Visibility:
    vis = visibility(scan, config)
    vis.horizons  # materialise the Horizon objects
    return vis


def rotate(a: list, b: list, rounds: int, stat=np.median) -> tuple[list[float], list[float]]:
    """Per-input wall times (s; ``stat`` of each input's calls) of ``a[i]()`` and
    ``b[i]()``. Each round calls every ``a[i]`` once in turn, then every ``b[i]``, so that
    no call runs on the input of the call before it, as in a run, where every scan is new,
    and machine load hits both sides alike."""
    ta: list[list[float]] = [[] for _ in a]
    tb: list[list[float]] = [[] for _ in b]
    clock = time.perf_counter
    for _ in range(rounds):
        for fs, ts in ((a, ta), (b, tb)):
            for f, t in zip(fs, ts):
                t0 = clock()
                f()
                t.append(clock() - t0)
    return [float(stat(t)) for t in ta], [float(stat(t)) for t in tb]


def repeat(a, b, calls: int, block: int = 10) -> tuple[float, float]:
    """Median per-call wall times (s) of ``a()`` and ``b()`` on one input each, in
    alternating blocks of ``block`` calls: the ``_repeated`` figures, for comparison."""
    ta, tb = [], []
    for _ in range(max(1, calls // block)):
        for f, t in ((a, ta), (b, tb)):
            for _ in range(block):
                t0 = time.perf_counter()
                f()
                t.append(time.perf_counter() - t0)
    return float(np.median(ta)), float(np.median(tb))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    from skimage.restoration import denoise_tv_chambolle

    rng = np.random.default_rng(args.seed)
    sim_loop = _load_sim_loop()
    scene: Any
    try:
        scene = ReferenceScene(sim_loop, rng) if sim_loop is not None else OwnScene(rng)
    except Exception:
        scene = OwnScene(rng)
    try:
        scans = scene.scans()
        config = VisibilityConfig(eno_order=3, noise_sigma_m=scene.sigma_m, noise_sigma_rel=scene.sigma_rel)
        for s in scans:  # compile / load the kernels outside the timing
            pipeline(s, config)
        ray_calls = [scene.ray_call(s.origin) for s in scans]
        pipes = [lambda s=s: pipeline(s, config) for s in scans]
        rounds = max(PIPELINE_ROUNDS, args.repeats // len(scans))
        t_pipes, t_rays = rotate(pipes, ray_calls, rounds)
        t_pipe, t_ray = float(np.median(t_pipes)), float(np.median(t_rays))
        t_pipes, t_rays = rotate(pipes, ray_calls, rounds, stat=np.min)
        t_pipe_min, t_ray_min = float(np.median(t_pipes)), float(np.median(t_rays))
        t_objs, t_plain = rotate([lambda s=s: pipeline_with_objects(s, config) for s in scans], pipes,
                                 max(10, args.repeats // len(scans)))
        t_obj = t_pipe + float(np.median(t_objs)) - float(np.median(t_plain))
        per_scan = [repeat(f, ray, rounds) for f, ray in zip(pipes, ray_calls)]
        t_pipe_rep = float(np.median([p for p, _ in per_scan]))
        # The robust estimators (circle fits, confirmed edges) against the paper's method
        # (TV + ENO + eq. 28, eq. 4 alone: the default) on the same scans, side by side.
        paper_config = VisibilityConfig.paper(eno_order=3, noise_sigma_m=scene.sigma_m,
                                              noise_sigma_rel=scene.sigma_rel)
        paper_pipes = [lambda s=s: pipeline(s, paper_config) for s in scans]
        for f in paper_pipes:
            f()
        robust_config = VisibilityConfig.robust(eno_order=3, noise_sigma_m=scene.sigma_m,
                                                noise_sigma_rel=scene.sigma_rel)
        robust_pipes = [lambda s=s: pipeline(s, robust_config) for s in scans]
        for f in robust_pipes:
            f()
        t_default, t_paper = rotate(robust_pipes, paper_pipes, rounds)
        t_ray_rep = float(np.median([r for _, r in per_scan]))

        # TV, on two signals per scan, each given to both solvers with the scan's weight:
        # the scan's own beams (1080 samples, the signal the issue names; no-return beams
        # at the maximum range M, as the binning stores them), and the scan's binned
        # ranges (the bins holding data, as one open chain: the signal the pipeline
        # denoises). Scikit-image's iteration count, and so its time, varies several-fold
        # from scan to scan, so the ratio is the median over every scan of the per-scan
        # ratio of medians (the spread is reported too).
        tv_rounds = max(args.repeats, 200)
        signals: dict[str, list[tuple[np.ndarray, float]]] = {"beams": [], "binned": []}
        for s in scans:
            vis = visibility(s, config)
            beams = np.where(np.isfinite(s.ranges), s.ranges, vis.max_range_m)
            signals["beams"].append((np.ascontiguousarray(beams), vis.tv_weight))
            signals["binned"].append((np.ascontiguousarray(vis.rho[vis.has_data]), vis.tv_weight))
        tv: dict[str, Any] = {}
        for name, sigs in signals.items():
            ours = [lambda y=y, w=w: tv_denoise_1d(y, weight=w) for y, w in sigs]
            theirs = [lambda y=y, w=w: denoise_tv_chambolle(y, weight=w) for y, w in sigs]
            t_ours, t_theirs = rotate(ours, theirs, tv_rounds)
            t_ours_min, t_theirs_min = rotate(ours, theirs, tv_rounds // 2, stat=np.min)
            ratios = [th / o for o, th in zip(t_ours, t_theirs)]
            rep = [repeat(o, th, tv_rounds) for o, th in zip(ours, theirs)]
            y, w = sigs[0]
            x_ours = tv_denoise_1d(y, weight=w)
            x_theirs = denoise_tv_chambolle(y, weight=w)
            converged = denoise_tv_chambolle(y, weight=w, eps=1e-12, max_num_iter=100000)
            tv[name] = {
                "speedup": float(np.median(ratios)),
                "speedup_min": float(np.median([th / o for o, th in zip(t_ours_min, t_theirs_min)])),
                "speedup_range": [float(np.min(ratios)), float(np.max(ratios))],
                "speedup_repeated": float(np.median([th / o for o, th in rep])),
                "us": float(np.median(t_ours)) * 1e6,
                "us_repeated": float(np.median([o for o, _ in rep])) * 1e6,
                "skimage_us": float(np.median(t_theirs)) * 1e6,
                "samples": int(np.median([y.size for y, _ in sigs])),
                "energy_ratio": rof_energy(x_ours, y, w) / rof_energy(x_theirs, y, w),
                "max_diff_to_converged": float(np.max(np.abs(x_ours - converged))),
            }
        b, g = tv["beams"], tv["binned"]
        result = {
            "pipeline_over_raycast": t_pipe / t_ray,
            "pipeline_over_raycast_min": t_pipe_min / t_ray_min,
            "pipeline_us": t_pipe * 1e6,
            "raycast_us": t_ray * 1e6,
            "pipeline_over_raycast_repeated": t_pipe_rep / t_ray_rep,
            "pipeline_us_repeated": t_pipe_rep * 1e6,
            "pipeline_with_horizon_objects_over_raycast": t_obj / t_ray,
            "robust_over_paper": float(np.median(t_default)) / float(np.median(t_paper)),
            "paper_pipeline_us": float(np.median(t_paper)) * 1e6,
            "horizon_objects_us": (t_obj - t_pipe) * 1e6,
            "tv_signal": "each scan's 1080 beam ranges (no return at M), the signal the issue names; "
                         "tv_*_binned: each scan's binned ranges (the bins with data), the signal "
                         "the pipeline denoises; median over the scans of per-scan ratios",
            "tv_speedup_vs_skimage": b["speedup"],
            "tv_speedup_vs_skimage_min": b["speedup_min"],
            "tv_speedup_vs_skimage_range": b["speedup_range"],
            "tv_speedup_vs_skimage_repeated": b["speedup_repeated"],
            "tv_us": b["us"],
            "tv_us_repeated": b["us_repeated"],
            "skimage_tv_us": b["skimage_us"],
            "tv_samples": b["samples"],
            "tv_energy_ratio": b["energy_ratio"],
            "tv_max_diff_to_converged_chambolle": b["max_diff_to_converged"],
            "tv_speedup_vs_skimage_binned": g["speedup"],
            "tv_speedup_vs_skimage_binned_min": g["speedup_min"],
            "tv_speedup_vs_skimage_binned_range": g["speedup_range"],
            "tv_speedup_vs_skimage_binned_repeated": g["speedup_repeated"],
            "tv_us_binned": g["us"],
            "skimage_tv_us_binned": g["skimage_us"],
            "tv_samples_binned": g["samples"],
            "tv_energy_ratio_binned": g["energy_ratio"],
            "tv_max_diff_to_converged_chambolle_binned": g["max_diff_to_converged"],
            "tv_weight": signals["beams"][0][1],
            "n_beams": N_BEAMS,
            "n_scans": len(scans),
            "mean_horizons": float(np.mean([len(visibility(s, config).horizons) for s in scans])),
            "scene": scene.name,
            "cpu_count": os.cpu_count(),
        }
    finally:
        scene.close()
    return result


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from report import print_report

    print_report(main())
