"""Benchmark: how well the edges (eq. 4) of noisy scans match those of exact ones.

Two settings, each a pybullet scene scanned from 12 seeded free points:

* ``reference``: the scene of ``bench/sim_loop.py`` (15 obstacles in a 4 m arena) with its
  1080-beam lidar, perception at the defaults (720 bins, eq. 4's length unit 1 m) and the
  lidar's noise figures;
* ``fig7``: the default world of ``fleet run`` with the ``rplidar`` preset and the
  perception settings a station uses there (``fleet.run.planners.visibility_config``:
  one bin per beam, eq. 4's length unit the world's metres per paper unit).

Each point is scanned ``--draws`` times by the lidar with its errors (range noise,
dropouts, quantisation, beam jitter) and once with every error switched off. The exact
scan goes through eq. 4 alone (TV weight 0: the paper's detector on exact data), the noisy
ones through the whole pipeline. An edge of one scan *matches* when the other has an edge
within ``TOL_BINS`` bins of it.

``edge_precision[_fig7]``
    Matched edges of the noisy scans over all their edges.
``edge_recall[_fig7]``
    Edges of the exact scans matched by the noisy ones, over all of them.
``edge_precision_tv_x3``, ``edge_recall_tv_x3``
    The reference setting with three times the rule's TV weight, on the same scans.
``horizons_per_scan[_fig7|_fig3]``, ``horizons_per_scan_exact[...]``
    Mean number of horizons per scan.
``horizon_precision[_fig7|_fig3]``, ``horizon_recall[...]``
    The same matching for horizons (the edges that bound a piece seen against something
    farther or nothing): matched horizons of the noisy scans over all of theirs, and
    horizons of the exact scans matched by the noisy ones over all of those.
``..._paper``
    The paper's method (``VisibilityConfig.paper()``: eq. 4 on the TV-denoised ranges)
    with the same settings on the same scans, beside ``VisibilityConfig.robust()`` (edges
    confirmed against the raw ranges and the noise), which the figures without the suffix
    are of.

A third setting, ``fig3``: the paper's Fig. 3 noise, Gaussian range errors of
``FIG3_SIGMA_UNITS`` paper units on ``fig8`` (720 beams, no other error).
``false_edge_slope_median_m_per_rad``
    Reference setting: the median of ``|rho_{i+1} - rho_i| / delta_theta`` of the exact
    scan at the bins of the unmatched noisy edges, against
    ``eq4_slope_threshold_m_per_rad``, the slope above which eq. 4 marks an edge
    (``sqrt(1 / threshold - 1)`` times the length unit); ``false_edges_on_steep_fraction``
    is the share of those bins whose exact slope exceeds half that threshold. Steep
    surfaces without an edge are where total variation turns a ramp into a staircase,
    whose steps can exceed the threshold.

Run: ``python bench/edges_noise.py [--draws 3] [--seed 0]``. The last line printed is one
JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
#: Two edges match when they lie at most this many bins apart.
TOL_BINS = 2


def _robust_fields() -> dict[str, Any]:
    from perception import VisibilityConfig

    r = VisibilityConfig.robust()
    return {"edge_test": r.edge_test, "curvature_method": r.curvature_method}


#: Range noise of the paper's Fig. 3, paper units.
FIG3_SIGMA_UNITS = 0.05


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


@dataclasses.dataclass
class Tally:
    """Edge counts of one setting (and one TV weight)."""

    noisy: int = 0
    noisy_matched: int = 0
    exact: int = 0
    exact_matched: int = 0
    horizons: list[int] = dataclasses.field(default_factory=list)
    horizons_exact: list[int] = dataclasses.field(default_factory=list)
    false_slopes: list[float] = dataclasses.field(default_factory=list)
    h_noisy: int = 0
    h_noisy_matched: int = 0
    h_exact: int = 0
    h_exact_matched: int = 0

    def add(self, vis: Any, ref: Any) -> np.ndarray:
        """Count ``vis`` against the exact ``ref``; returns the unmatched edge bins."""
        m = vis.n_bins
        edges, ref_edges = np.flatnonzero(vis.edges), np.flatnonzero(ref.edges)
        hit = matched(edges, ref_edges, m)
        self.noisy += edges.size
        self.noisy_matched += int(hit.sum())
        self.exact += ref_edges.size
        self.exact_matched += int(matched(ref_edges, edges, m).sum())
        self.horizons.append(len(vis.horizons))
        hz = np.array([h.index for h in vis.horizons], int)
        ref_hz = np.array([h.index for h in ref.horizons], int)
        self.h_noisy += hz.size
        self.h_noisy_matched += int(matched(hz, ref_hz, m).sum())
        self.h_exact += ref_hz.size
        self.h_exact_matched += int(matched(ref_hz, hz, m).sum())
        return edges[~hit]

    def figures(self, suffix: str) -> dict[str, float]:
        """Horizon precision and recall and mean counts, keys ending in ``suffix``."""
        return {
            "horizon_precision" + suffix: self.h_noisy_matched / max(self.h_noisy, 1),
            "horizon_recall" + suffix: self.h_exact_matched / max(self.h_exact, 1),
            "horizons_per_scan" + suffix: float(np.mean(self.horizons)),
            "horizons_per_scan_exact" + suffix: float(np.mean(self.horizons_exact)),
        }


def measure(scene: Any, tank: Any, lidar: Any, points: np.ndarray, config: Any, draws: int,
            rng: np.random.Generator, tv_factors: tuple[float, ...] = (1.0,),
            exact_lidar_config: Any = None) -> dict[Any, Tally]:
    """Tallies per TV weight factor over ``points`` (see the module docstring), and under
    the key ``"paper"`` those of ``VisibilityConfig.paper()`` with the same settings on
    the same scans. ``exact_lidar_config`` is the error-free sensor (default: the lidar's
    with every error switched off)."""
    import sim
    from perception import VisibilityConfig, visibility
    from worlds import Pose2

    if exact_lidar_config is None:
        exact_lidar_config = dataclasses.replace(lidar.config, sigma_m=0.0, sigma_rel=0.0, dropout=0.0,
                                                 quantum_m=0.0, jitter_rad=0.0)
    exact_lidar = sim.Lidar(tank, exact_lidar_config)
    paper = dataclasses.replace(config, edge_test=VisibilityConfig.paper().edge_test,
                                curvature_method=VisibilityConfig.paper().curvature_method)
    exact_config = dataclasses.replace(paper, tv_weight=0.0)
    width = 2.0 * math.pi / config.n_bins
    tallies: dict[Any, Tally] = {f: Tally() for f in tv_factors}
    tallies["paper"] = Tally()
    for x, y in points:
        tank.teleport(Pose2(float(x), float(y), float(rng.uniform(-math.pi, math.pi))))
        ref = visibility(scene.scan([exact_lidar], rng)[0], exact_config)
        for t in tallies.values():
            t.horizons_exact.append(len(ref.horizons))
        for _ in range(draws):
            scan = scene.scan([lidar], rng)[0]
            vis = visibility(scan, config)
            for f, t in tallies.items():
                if f == "paper":
                    t.add(visibility(scan, paper), ref)
                    continue
                v = vis if f == 1.0 else visibility(scan, dataclasses.replace(config, tv_weight=f * vis.tv_weight))
                missed = t.add(v, ref)
                if f == 1.0:  # reported for the rule's weight only
                    t.false_slopes.extend(np.abs(ref.rho[(missed + 1) % config.n_bins] - ref.rho[missed]) / width)
    return tallies


def fig3_setting(sim_loop: Any, draws: int, rng: np.random.Generator) -> dict[Any, Tally]:
    """The paper's Fig. 3 setting: ``fig8`` scanned from 12 free points by a 720-beam
    lidar with Gaussian range noise of ``FIG3_SIGMA_UNITS`` paper units and no other error,
    perceived with 720 bins, the noise's sigma and eq. 4's length unit one paper unit."""
    import sim
    from perception import VisibilityConfig
    from fleet.run.runner import resolve_world

    world = resolve_world("fig8")
    sigma = FIG3_SIGMA_UNITS * float(world.scale)
    exact = sim.LidarConfig(n_beams=720, min_range_m=0.0, max_range_m=12.0)
    scene = sim.Scene(world, sim.SceneConfig())
    try:
        tank = scene.add_tank(world.starts[0])
        lidar = sim.Lidar(tank, dataclasses.replace(exact, sigma_m=sigma))
        config = VisibilityConfig.robust(n_bins=720, noise_sigma_m=sigma, edge_length_scale_m=float(world.scale))
        return measure(scene, tank, lidar, sim_loop.free_points(world, rng, 12, 0.4), config, draws, rng,
                       exact_lidar_config=exact)
    finally:
        scene.close()


def main(argv: list[str] | None = None) -> dict[str, Any]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--draws", type=int, default=3, help="noisy scans per point")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    bp = _load_bench_perception()  # puts the project root on sys.path
    import sim
    from fleet.config import RunConfig
    from fleet.run.planners import visibility_config
    from fleet.run.runner import resolve_world
    from perception import VisibilityConfig

    sim_loop = bp._load_sim_loop()
    if sim_loop is None:
        raise SystemExit("bench/edges_noise.py needs bench/sim_loop.py and the sim package")
    rng = np.random.default_rng(args.seed)
    ref_scene = bp.ReferenceScene(sim_loop, rng)
    try:
        config = VisibilityConfig.robust(eno_order=3, noise_sigma_m=ref_scene.sigma_m, noise_sigma_rel=ref_scene.sigma_rel)
        reference = measure(ref_scene.scene, ref_scene.tank, ref_scene.lidar, ref_scene.points, config,
                            args.draws, rng, (1.0, 3.0))
        slope_threshold = math.sqrt(1.0 / config.resolved_edge_threshold() - 1.0) * config.edge_length_scale_m
    finally:
        ref_scene.close()
    world = resolve_world("fig7")
    scene = sim.Scene(world, sim.SceneConfig())
    try:
        tank = scene.add_tank(world.starts[0])
        lidar = sim.Lidar(tank, sim.LidarConfig.preset("rplidar"))
        fig7_config = dataclasses.replace(visibility_config(RunConfig(world="fig7"), world, lidar.config),
                                          **_robust_fields())
        fig7_all = measure(scene, tank, lidar, sim_loop.free_points(world, rng, 12, 0.4), fig7_config,
                           args.draws, rng)
    finally:
        scene.close()
    fig3 = fig3_setting(sim_loop, args.draws, rng)
    rule, x3, fig7 = reference[1.0], reference[3.0], fig7_all[1.0]
    fs = np.asarray(rule.false_slopes)
    return {
        **fig3[1.0].figures("_fig3"),
        **fig3["paper"].figures("_fig3_paper"),
        **fig7.figures("_fig7"),
        **fig7_all["paper"].figures("_fig7_paper"),
        **rule.figures(""),
        **reference["paper"].figures("_paper"),
        "edge_precision": rule.noisy_matched / rule.noisy,
        "edge_recall": rule.exact_matched / rule.exact,
        "edge_precision_tv_x3": x3.noisy_matched / x3.noisy,
        "edge_recall_tv_x3": x3.exact_matched / x3.exact,
        "false_edge_slope_median_m_per_rad": float(np.median(fs)) if fs.size else 0.0,
        "eq4_slope_threshold_m_per_rad": slope_threshold,
        "false_edges_on_steep_fraction": float(np.mean(fs > 0.5 * slope_threshold)) if fs.size else 0.0,
        "edge_precision_fig7": fig7.noisy_matched / max(fig7.noisy, 1),
        "edge_recall_fig7": fig7.exact_matched / max(fig7.exact, 1),
        "n_noisy_scans_per_setting": len(rule.horizons),
        "match_tolerance_bins": TOL_BINS,
    }


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from report import print_report

    print_report(main())
