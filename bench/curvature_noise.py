"""Benchmark: curvature under real range noise, the default estimator against the paper's.

Synthetic scans (the exact caster of ``tests/perception/scenes.py``) with the ``rplidar``
error model (``sim/lidar_config.py``: 2 mm + 1 % of range, 1 mm quantisation, 1 %
dropout, 0.1 degree beam jitter), one bin per beam as a station configures it
(``fleet.run.planners.visibility_config``), through ``perception.visibility`` twice: with
``VisibilityConfig.robust()`` (circle fits at the noise's scale, edges confirmed against
the noise; the figures without suffix) and with ``VisibilityConfig.paper()`` (the
default) (TV + ENO + eq. 28, eq. 4 alone). Each case is drawn
``--draws`` times with its own pose (random bearing and sensor yaw).

Discs: radius ``r`` in 0.3, 0.5, 0.75, 1.0 m seen from 1, 2 and 3 m (distance to the
nearest surface point), 720 and 1080 beams.

``disc_arc_within_20pct[_paper]``
    Share of the originators on the middle 80 % (by arc length) of the visible arc with
    ``|kappa r - 1| <= 0.2``, pooled; ``disc_arc_within_20pct_worst`` the worst case.
``disc_arc_sign_right[_paper]``
    Share of those originators with ``kappa > 0``.
``disc_tangent_within_20pct[_paper]``
    Share of the horizons within 3 bins of a tangent with ``|kappa r - 1| <= 0.2``.
``disc_tangent_within_5pct_exact[_paper]``
    The same without noise, within 5 %.
``disc_arc_median_err_by_noise``
    Median ``|kappa r - 1|`` on the arcs at 0.25, 0.5, 1 and 2 times the ``rplidar``
    noise (default estimator): the error follows the noise.
``wall_within_0p2[_paper]``, ``wall_abs_kappa_p99``
    Straight faces longer than 0.5 m (a 1.2 m square, turned at random, 1.5-3.5 m away,
    and a 4 m wall 1-3 m away): share of their originators with ``|kappa| <= 0.2 / m``,
    and the 99th percentile of ``|kappa|`` (1/m). ``wall_within_0p2_off_corners`` leaves
    out the originators within ``CORNER_MARGIN_M`` of a corner, where a window that fits
    to the noise cannot avoid the corner.
``ellipse_median_rel_err[_paper]``
    An ellipse of semi-axes 0.8 and 0.4 m seen from 2 m: median ``|kappa / kappa_true -
    1|`` on the middle 80 % of the visible samples (by count).
``fit_cost_ratio``
    Median time of ``visibility`` with the defaults over that with the paper's method on
    the same noisy disc scans, side by side (``bench/perception.py`` has the reference
    scene's figure).

Run: ``python bench/curvature_noise.py [--draws 3] [--seed 0]``. The last line printed is
one JSON object.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from perception import VisibilityConfig, visibility  # noqa: E402
from tests.perception.scenes import (  # noqa: E402
    Circle,
    Ellipse,
    LidarNoise,
    Wall,
    disc_arc_samples,
    lidar_scan,
    square,
    tangent_horizons,
)

RADII = (0.3, 0.5, 0.75, 1.0)
DISTANCES = (1.0, 2.0, 3.0)
BEAMS = (720, 1080)
NOISE_SCALES = (0.25, 0.5, 1.0, 2.0)
#: Originators nearer a corner than this are left out of ``wall_within_0p2_off_corners``.
CORNER_MARGIN_M = 0.1


def configs(n_beams: int, noise: LidarNoise | None) -> dict[str, VisibilityConfig]:
    """The two methods with the settings a station uses for this sensor."""
    s0 = 0.0 if noise is None else noise.sigma_m
    s1 = 0.0 if noise is None else noise.sigma_rel
    return {"default": VisibilityConfig.robust(n_bins=n_beams, noise_sigma_m=s0, noise_sigma_rel=s1),
            "paper": VisibilityConfig.paper(n_bins=n_beams, noise_sigma_m=s0, noise_sigma_rel=s1)}


def random_bearing_disc(r: float, d: float, rng: np.random.Generator) -> tuple[Circle, float]:
    a = rng.uniform(-math.pi, math.pi)
    return Circle(((r + d) * math.cos(a), (r + d) * math.sin(a)), r), float(rng.uniform(-math.pi, math.pi))


def discs(draws: int, noise: LidarNoise | None, rng: np.random.Generator, beams=BEAMS) -> dict[str, Any]:
    """Arc and tangent-horizon figures of both methods over the disc cases."""
    out: dict[str, Any] = {}
    for name in ("default", "paper"):
        out[name] = {"arc_ok": [], "arc_sign": [], "arc_err": [], "case_ok": [], "tan_err": []}
    for n_beams in beams:
        cfgs = configs(n_beams, noise)
        for r in RADII:
            for d in DISTANCES:
                for _ in range(draws):
                    disc, yaw = random_bearing_disc(r, d, rng)
                    scan = lidar_scan([disc], (0.0, 0.0), n_beams, noise, rng, yaw=yaw)
                    for name, cfg in cfgs.items():
                        vis = visibility(scan, cfg)
                        arc = disc_arc_samples(vis, disc.centre, r)
                        kr = vis.curvature[arc] * r
                        o = out[name]
                        o["arc_ok"].extend(np.abs(kr - 1) <= 0.2)
                        o["arc_sign"].extend(kr > 0)
                        o["arc_err"].extend(np.abs(kr - 1))
                        o["case_ok"].append(float(np.mean(np.abs(kr - 1) <= 0.2)) if kr.size else 0.0)
                        o["tan_err"].extend(abs(h.curvature * r - 1) for h in tangent_horizons(vis, disc.centre, r))
    return out


def walls(draws: int, rng: np.random.Generator) -> dict[str, Any]:
    """Straight faces longer than 0.5 m: squares and a long wall."""
    out: dict[str, Any] = {"default": {"k": [], "k_off": []}, "paper": {"k": [], "k_off": []}}
    noise = LidarNoise.rplidar()
    for n_beams in BEAMS:
        cfgs = configs(n_beams, noise)
        for case in range(4 * draws):
            yaw = float(rng.uniform(-math.pi, math.pi))
            if case % 2 == 0:
                a = rng.uniform(-math.pi, math.pi)
                dist = rng.uniform(1.5, 3.5)
                centre = (dist * math.cos(a), dist * math.sin(a))
                shapes = square(centre, 1.2, rng.uniform(0, math.pi / 2))
            else:
                a = rng.uniform(-math.pi, math.pi)
                dist = rng.uniform(1.0, 3.0)
                n = np.array([math.cos(a), math.sin(a)])
                t = np.array([-n[1], n[0]])
                shapes = [Wall(tuple(dist * n - 2.0 * t), tuple(dist * n + 2.0 * t))]
            scan = lidar_scan(shapes, (0.0, 0.0), n_beams, noise, rng, yaw=yaw)
            for name, cfg in cfgs.items():
                vis = visibility(scan, cfg)
                k, k_off = _face_curvatures(vis, shapes)
                out[name]["k"].extend(k)
                out[name]["k_off"].extend(k_off)
    return out


def _face_curvatures(vis, walls_: list[Wall]) -> tuple[np.ndarray, np.ndarray]:
    """``|kappa|`` of the originators on faces whose visible part is longer than 0.5 m, all
    and those farther than ``CORNER_MARGIN_M`` from the face's ends."""
    pts = vis.originators
    ok = np.isfinite(pts[:, 0])
    all_k: list[float] = []
    off_k: list[float] = []
    for w in walls_:
        a, b = np.asarray(w.a), np.asarray(w.b)
        e = b - a
        length = float(np.hypot(*e))
        u = ((pts - a) @ e) / length
        dist = np.abs((pts[:, 0] - a[0]) * e[1] - (pts[:, 1] - a[1]) * e[0]) / length
        on = ok & (dist < 0.2) & (u >= 0) & (u <= length)
        if not on.any() or np.ptp(u[on]) <= 0.5:
            continue
        k = np.abs(vis.curvature[on])
        all_k.extend(k)
        inner = (u[on] > CORNER_MARGIN_M) & (u[on] < length - CORNER_MARGIN_M)
        off_k.extend(k[inner])
    return np.asarray(all_k), np.asarray(off_k)


def ellipse(draws: int, rng: np.random.Generator) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {"default": [], "paper": []}
    noise = LidarNoise.rplidar()
    for n_beams in BEAMS:
        cfgs = configs(n_beams, noise)
        for _ in range(4 * draws):
            a = rng.uniform(-math.pi, math.pi)
            el = Ellipse((2.8 * math.cos(a), 2.8 * math.sin(a)), 0.8, 0.4, float(rng.uniform(0, math.pi)))
            scan = lidar_scan([el], (0.0, 0.0), n_beams, noise, rng, yaw=float(rng.uniform(-math.pi, math.pi)))
            for name, cfg in cfgs.items():
                vis = visibility(scan, cfg)
                pts = vis.originators
                on = np.flatnonzero(np.isfinite(pts[:, 0]) & (np.hypot(pts[:, 0], pts[:, 1]) < 4.0))
                if on.size < 10:
                    continue
                mid = on[int(0.1 * on.size): int(0.9 * on.size)]
                truth = el.curvature_at(_nearest_on_ellipse(el, pts[mid]))
                out[name].extend(np.abs(vis.curvature[mid] / truth - 1))
    return out


def _nearest_on_ellipse(el: Ellipse, pts: np.ndarray) -> np.ndarray:
    """The points of the ellipse nearest ``pts (k, 2)`` (dense sampling; noise-level
    accurate)."""
    t = np.linspace(-math.pi, math.pi, 20001)
    c, s = math.cos(el.angle), math.sin(el.angle)
    u, v = el.a * np.cos(t), el.b * np.sin(t)
    curve = np.column_stack((u * c - v * s + el.centre[0], u * s + v * c + el.centre[1]))
    near = np.empty_like(pts)
    for i, p in enumerate(pts):
        near[i] = curve[np.argmin(np.sum((curve - p) ** 2, axis=1))]
    return near


def cost_ratio(draws: int, rng: np.random.Generator) -> float:
    noise = LidarNoise.rplidar()
    scans = []
    for _ in range(max(4, draws)):
        disc, yaw = random_bearing_disc(rng.uniform(0.3, 1.0), rng.uniform(1.0, 3.0), rng)
        scans.append(lidar_scan([disc, Wall((-4.0, -4.0), (4.0, -4.0))], (0.0, 0.0), 1080, noise, rng, yaw=yaw))
    cfgs = configs(1080, noise)
    times: dict[str, list[float]] = {"default": [], "paper": []}
    for s in scans:
        for cfg in cfgs.values():
            visibility(s, cfg)
    for _ in range(40):
        for name, cfg in cfgs.items():
            for s in scans:
                t0 = time.perf_counter()
                visibility(s, cfg)
                times[name].append(time.perf_counter() - t0)
    return float(np.median(times["default"]) / np.median(times["paper"]))


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--draws", type=int, default=3, help="poses per case")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    noisy = discs(args.draws, LidarNoise.rplidar(), rng)
    exact = discs(args.draws, None, rng)
    by_noise = [float(np.median(discs(1, LidarNoise.rplidar(k), rng)["default"]["arc_err"])) for k in NOISE_SCALES]
    w = walls(args.draws, rng)
    el = ellipse(args.draws, rng)
    res: dict[str, Any] = {}
    for name, suffix in (("default", ""), ("paper", "_paper")):
        o, x = noisy[name], exact[name]
        res["disc_arc_within_20pct" + suffix] = float(np.mean(o["arc_ok"]))
        res["disc_arc_within_20pct_worst" + suffix] = float(np.min(o["case_ok"]))
        res["disc_arc_sign_right" + suffix] = float(np.mean(o["arc_sign"]))
        res["disc_arc_median_err" + suffix] = float(np.median(o["arc_err"]))
        res["disc_tangent_within_20pct" + suffix] = float(np.mean(np.asarray(o["tan_err"]) <= 0.2))
        res["disc_tangent_within_5pct_exact" + suffix] = float(np.mean(np.asarray(x["tan_err"]) <= 0.05))
        res["wall_within_0p2" + suffix] = float(np.mean(np.asarray(w[name]["k"]) <= 0.2))
        res["wall_within_0p2_off_corners" + suffix] = float(np.mean(np.asarray(w[name]["k_off"]) <= 0.2))
        res["wall_abs_kappa_p99" + suffix] = float(np.quantile(w[name]["k"], 0.99))
        res["ellipse_median_rel_err" + suffix] = float(np.median(el[name]))
    res["disc_tangent_horizons"] = len(noisy["default"]["tan_err"])
    res["disc_tangent_horizons_exact"] = len(exact["default"]["tan_err"])
    res["disc_arc_median_err_by_noise"] = dict(zip((f"x{k:g}" for k in NOISE_SCALES), by_noise))
    res["fit_cost_ratio"] = cost_ratio(args.draws, rng)
    res["cases_per_setting"] = len(RADII) * len(DISTANCES) * len(BEAMS) * args.draws
    return res


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from report import print_report

    print_report(main())
