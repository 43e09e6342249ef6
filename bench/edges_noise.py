"""Benchmark: how well the edges (eq. 4) of noisy scans match those of noise-free ones.

Each pose of the reference scene of ``bench/perception.py`` (the scene of
``bench/sim_loop.py``, 12 seeded free points) is scanned by the reference lidar
(``rplidar`` noise, dropouts, quantisation, beam jitter) ``--draws`` times, and once by the
same lidar with every error switched off. Both go through ``perception.visibility`` with
the same configuration (the noise-following TV weight of the reference lidar), so that
the noise is the only difference. An edge of one scan *matches* when the other has an
edge within ``TOL_BINS`` bins of it.

``edge_precision``
    Matched edges of the noisy scans over all their edges.
``edge_recall``
    Edges of the noise-free scans matched by the noisy ones, over all of them.
``edge_precision_tv_x3``, ``edge_recall_tv_x3``
    The same with three times the rule's TV weight (side by side, on the same scans).
``horizons_per_scan``, ``horizons_per_scan_noise_free``
    Mean number of horizons per scan.
``false_edge_slope_median_m_per_rad``
    Median of ``|rho_{i+1} - rho_i| / delta_theta`` of the noise-free scan at the bins
    of the unmatched noisy edges, against ``eq4_slope_threshold_m_per_rad``, the slope
    above which eq. 4 marks an edge (``sqrt(1 / threshold - 1)`` at unit length scale);
    ``false_edges_on_steep_fraction`` is the share of those bins whose noise-free slope
    exceeds half that threshold. Steep but edge-free surfaces are where total variation
    turns a ramp into a staircase, whose steps can exceed the threshold.

Run: ``python bench/edges_noise.py [--draws 3] [--seed 0]``. The last line printed is one
JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
#: Two edges match when they lie at most this many bins apart.
TOL_BINS = 2


def _load_bench_perception() -> Any:
    spec = importlib.util.spec_from_file_location("bench_perception", HERE / "perception.py")
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules[spec.name] = module  # type: ignore[union-attr]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def matched(a: np.ndarray, b: np.ndarray, m: int) -> np.ndarray:
    """``(len(a),) bool``: each bin index of ``a`` has one of ``b`` within
    :data:`TOL_BINS` bins on the circle of ``m`` bins."""
    if a.size == 0 or b.size == 0:
        return np.zeros(a.size, bool)
    gap = np.abs(a[:, None] - b[None, :])
    return np.minimum(gap, m - gap).min(axis=1) <= TOL_BINS


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--draws", type=int, default=3, help="noisy scans per pose")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    bp = _load_bench_perception()  # puts the project root on sys.path
    import sim
    from perception import VisibilityConfig, visibility
    from worlds import Pose2

    sim_loop = bp._load_sim_loop()
    if sim_loop is None:
        raise SystemExit("bench/edges_noise.py needs bench/sim_loop.py and the sim package")
    rng = np.random.default_rng(args.seed)
    scene = bp.ReferenceScene(sim_loop, rng)
    try:
        exact = dataclasses.replace(scene.lidar_config, sigma_m=0.0, sigma_rel=0.0, dropout=0.0,
                                    quantum_m=0.0, jitter_rad=0.0)
        exact_lidar = sim.Lidar(scene.tank, exact)
        config = VisibilityConfig(eno_order=3, noise_sigma_m=scene.sigma_m, noise_sigma_rel=scene.sigma_rel)
        m = config.n_bins
        width = 2.0 * math.pi / m
        slope_threshold = math.sqrt(1.0 / config.resolved_edge_threshold() - 1.0) * config.edge_length_scale_m
        counts = {key: [0, 0, 0, 0] for key in ("rule", "x3")}  # noisy, noisy matched, exact, exact matched
        horizons = {"noisy": [], "exact": []}
        false_slopes: list[float] = []
        for x, y in scene.points:
            scene.tank.teleport(Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
            ref = visibility(scene.scene.scan([exact_lidar], rng)[0], config)
            ref_edges = np.flatnonzero(ref.edges)
            horizons["exact"].append(len(ref.horizons))
            for _ in range(args.draws):
                scan = scene.scene.scan([scene.lidar], rng)[0]
                vis = visibility(scan, config)
                horizons["noisy"].append(len(vis.horizons))
                x3 = visibility(scan, dataclasses.replace(config, tv_weight=3.0 * vis.tv_weight))
                for key, v in (("rule", vis), ("x3", x3)):
                    edges = np.flatnonzero(v.edges)
                    hit = matched(edges, ref_edges, m)
                    c = counts[key]
                    c[0] += edges.size
                    c[1] += int(hit.sum())
                    c[2] += ref_edges.size
                    c[3] += int(matched(ref_edges, edges, m).sum())
                    if key == "rule":
                        nxt = (edges[~hit] + 1) % m
                        false_slopes.extend(np.abs(ref.rho[nxt] - ref.rho[edges[~hit]]) / width)
    finally:
        scene.close()
    fs = np.asarray(false_slopes)
    rule, x3 = counts["rule"], counts["x3"]
    return {
        "edge_precision": rule[1] / rule[0],
        "edge_recall": rule[3] / rule[2],
        "edge_precision_tv_x3": x3[1] / x3[0],
        "edge_recall_tv_x3": x3[3] / x3[2],
        "horizons_per_scan": float(np.mean(horizons["noisy"])),
        "horizons_per_scan_noise_free": float(np.mean(horizons["exact"])),
        "false_edge_slope_median_m_per_rad": float(np.median(fs)) if fs.size else 0.0,
        "eq4_slope_threshold_m_per_rad": slope_threshold,
        "false_edges_on_steep_fraction": float(np.mean(fs > 0.5 * slope_threshold)) if fs.size else 0.0,
        "n_noisy_scans": len(horizons["noisy"]),
        "match_tolerance_bins": TOL_BINS,
        "scene": scene.name,
    }


if __name__ == "__main__":
    out = main()
    for key, value in out.items():
        print(f"{key:36s} {value}")
    print(json.dumps(out))
