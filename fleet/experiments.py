"""The paper's experiments (Landa & Tsai, section 3.3 and 4), rerun on the testbed.

Each experiment is a function ``(ctx) -> dict`` that carries out ordinary runs (or a sweep),
compares what it measured with what the paper reports, and draws one figure. The report is
written to ``<out>/reproduce-<fig>-<time>/report.json`` beside ``<fig>.png``.

=========  ==========================================================================
fig4a      one observer, four non-convex obstacles: the paper needs 7 steps
fig5       step-count histograms over seeded random worlds (12 non-convex obstacles),
           Algorithm 1 (nearest edge) against the random walk (cap 400 steps)
fig6       two observers, one obstacle: 3 steps each
fig7       two observers, three non-convex obstacles: 4 steps
fig8       three observers, four circles: 3 steps
fig9       target finding among disks: path length against the optimal path that
           sees the target on the known map (paper: 2.6215 against 2.2033)
fig10      illumination post-processing of an Algorithm 1 path, two circles: about 1 %
           more exposure
fig11      the same on terrain with circular holes: about 23 % more exposure
=========  ==========================================================================

The paper's numbers are quoted as ``paper``; they are what the figure shows, not targets
the code is tuned to.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import worlds

from fleet.config import OutputConfig, PlannerKind, RunConfig
from fleet.run.ids import create_run_dir
from fleet.run.outputs import write_json

log = logging.getLogger(__name__)


@dataclass
class Context:
    """What an experiment may use: where to write, how many seeds, how many workers."""

    out_dir: Path
    runs: int = 20
    jobs: int = 1
    seed: int = 0
    record: bool = False
    notes: list[str] = field(default_factory=list)

    def run(self, config: RunConfig, run_id: str) -> dict[str, Any]:
        from fleet.run import run

        result = run(config, OutputConfig(out_dir=self.out_dir / "runs", run_id=run_id,
                                          no_record=not self.record, progress=False))
        return result.summary


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    func: Callable[[Context], dict[str, Any]]


# ------------------------------------------------------------------------ plotting

def _figure(ncols: int = 1):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, ncols, figsize=(5.2 * ncols, 5.0), squeeze=False)
    return fig, list(axes[0])


def draw_world(ax: Any, world: Any) -> None:
    """The world as ``fleet worlds show`` draws it, without its title."""
    from worlds.draw import draw_world as draw

    draw(world, ax, labels=False)


def draw_paths(ax: Any, summary: dict[str, Any]) -> None:
    from worlds.palette import ROBOT_HEX as colors  # each robot's colour in every output

    for i, path in enumerate(summary["vantage_points"]):
        p = np.asarray(path, dtype=float).reshape(-1, 3)
        if not p.size:
            continue
        c = colors[i % len(colors)]
        ax.plot(p[:, 0], p[:, 1], "-o", color=c, ms=4, lw=1.2, label=f"robot {i}")
        ax.plot(p[0, 0], p[0, 1], "s", color=c, ms=8)
        ax.plot(p[-1, 0], p[-1, 1], "*", color=c, ms=12)


def _save(fig: Any, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)


# ------------------------------------------------------------------------ experiments

def _single(ctx: Context, world: str, robots: int, paper_steps: int, title: str,
            png: Path) -> dict[str, Any]:
    from fleet.run import resolve_world

    config = RunConfig(world=world, robots=robots, seed=ctx.seed)
    s = ctx.run(config, world)
    fig, (ax,) = _figure()
    draw_world(ax, resolve_world(world))
    draw_paths(ax, s)
    cov = (s.get("coverage") or {}).get("boundary")
    ax.set_title(f"{title}: {s['steps']['per_robot']} steps (paper {paper_steps})"
                 + ("" if cov is None else f", coverage {100 * cov:.1f}%"), fontsize=9)
    if robots > 1:
        ax.legend(fontsize=8, loc="upper right")
    _save(fig, png)
    return {
        "world": world, "robots": robots, "ended": s["ended"],
        "steps_per_robot": s["steps"]["per_robot"], "steps_max": max(s["steps"]["per_robot"]),
        "paper_steps_per_robot": paper_steps, "boundary_coverage": cov,
        "path_length_m": s["path_length_m"]["per_robot"],
        "free_iou": (s.get("map_error") or {}).get("free_iou"),
    }


def fig4a(ctx: Context) -> dict[str, Any]:
    return _single(ctx, "fig4a", 1, 7, "Fig. 4a, Algorithm 1", ctx.out_dir / "fig4a.png")


def fig6(ctx: Context) -> dict[str, Any]:
    return _single(ctx, "fig6", 2, 3, "Fig. 6, two observers", ctx.out_dir / "fig6.png")


def fig7(ctx: Context) -> dict[str, Any]:
    return _single(ctx, "fig7", 2, 4, "Fig. 7, two observers", ctx.out_dir / "fig7.png")


def fig8(ctx: Context) -> dict[str, Any]:
    return _single(ctx, "fig8", 3, 3, "Fig. 8, three observers", ctx.out_dir / "fig8.png")


def fig5(ctx: Context) -> dict[str, Any]:
    """Algorithm 1 against the random walk over ``ctx.runs`` seeded random worlds.

    Each seed ``s`` draws its own world ``fig5@s`` and its own start (the world's start is
    random for that seed), so obstacles and starts vary together as in the paper.
    """
    seeds = list(range(ctx.seed, ctx.seed + ctx.runs))
    out: dict[str, Any] = {"runs": ctx.runs}
    steps: dict[str, list[int]] = {}
    for kind, cap in ((PlannerKind.HORIZON, 100), (PlannerKind.RANDOM, 400)):
        base = RunConfig(world="fig5@0", robots=1, planner=kind, max_steps=cap)
        results = _sweep_worlds(ctx, base, seeds)
        counts = [r["steps_total"] for r in results if isinstance(r.get("steps_total"), int)]
        completed = [r for r in results if r.get("ended") == "completed"]
        steps[kind.value] = counts
        out[kind.value] = {
            "completed": len(completed), "capped": sum(r.get("ended") == "step_cap"
                                                       for r in results),
            "failed": sum(str(r.get("ended", "")).startswith("failed") for r in results),
            "steps_min": min(counts, default=None), "steps_max": max(counts, default=None),
            "steps_median": float(np.median(counts)) if counts else None,
            "steps_mode": int(np.bincount(counts).argmax()) if counts else None,
            "coverage_mean": _mean([r.get("boundary_coverage") for r in results]),
        }
    out["paper"] = {"horizon": "at most 26 steps, most often 19 or 20, at least 11",
                    "random": "about a quarter of 1000 runs not done after 400 steps"}
    fig, axes = _figure(2)
    for ax, kind in zip(axes, ("horizon", "random")):
        counts = steps[kind]
        if counts:
            ax.hist(counts, bins=range(0, max(counts) + 2), color="tab:blue" if kind ==
                    "horizon" else "tab:gray")
        ax.set_xlabel("steps to explore")
        ax.set_ylabel("runs")
        ax.set_title(f"{kind} ({len(counts)} runs)", fontsize=9)
    _save(fig, ctx.out_dir / "fig5.png")
    return out


def _sweep_worlds(ctx: Context, base: RunConfig, seeds: list[int]) -> list[dict]:
    """One run per seed on world ``fig5@<seed>``, fanned out over ``ctx.jobs`` workers."""
    from fleet.config import config_to_toml
    from fleet.sweep import LocalBackend

    runs_dir = ctx.out_dir / f"runs-{base.planner.value}"
    runs_dir.mkdir(parents=True, exist_ok=True)
    texts = {s: config_to_toml(base.replace(world=f"fig5@{s}", seed=s)) for s in seeds}
    rows: dict[int, dict] = {}
    LocalBackend(max(1, ctx.jobs)).run(texts, runs_dir, False, rows.__setitem__)
    return [rows[s] for s in seeds]


def _mean(values: list[Any]) -> float | None:
    v = [float(x) for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    return sum(v) / len(v) if v else None


def true_occupancy(world: Any, resolution_m: float) -> tuple[np.ndarray, tuple[float, ...]]:
    """``(ny, nx)`` bool grid of the true obstacles (:func:`worlds.occupancy_grid`), and its
    bounds, with the outermost ring of cells marked occupied too, so that clearance from
    the domain walls counts like clearance from obstacles."""
    occ, bounds = worlds.occupancy_grid(world, resolution_m)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return occ, bounds


def fig9(ctx: Context) -> dict[str, Any]:
    """Target finding: the run's path against the shortest path that sees the target.

    The optimal path is computed on the *true* map (a 1 cm grid) with the robot's footprint
    as clearance, since the robot cannot pass closer to an obstacle than that.
    """
    import planning
    import sim
    from fleet.run import resolve_world

    world = resolve_world("fig9")
    s = ctx.run(RunConfig(world="fig9", robots=1, planner=PlannerKind.TARGET, seed=ctx.seed),
                "fig9")
    start = np.asarray(s["vantage_points"][0][0][:2])
    res = 0.01
    occ, bounds = true_occupancy(world, res)
    clearance = sim.TankConfig().footprint_radius_m
    best = planning.optimal_sight_path(occ, bounds, res, start, np.asarray(world.target),
                                       clearance_m=clearance)
    found = s["path_length_m"]["per_robot"][0]
    fig, (ax,) = _figure()
    draw_world(ax, world)
    draw_paths(ax, s)
    ax.plot(best.path[:, 0], best.path[:, 1], "--", color="tab:green", label="optimal")
    ax.plot(*world.target, "D", color="gold", ms=10, mec="k")
    ax.set_title(f"Fig. 9: path {found:.2f} m, optimal {best.length_m:.2f} m "
                 f"(ratio {found / max(best.length_m, 1e-9):.2f}; paper 1.19)", fontsize=9)
    ax.legend(fontsize=8)
    _save(fig, ctx.out_dir / "fig9.png")
    return {
        "ended": s["ended"], "target_seen": (s.get("target") or {}).get("seen"),
        "path_length_m": found, "optimal_length_m": best.length_m,
        "optimal_error_bound_m": best.error_bound_m,
        "ratio": found / best.length_m if best.length_m > 0 else None,
        "paper": {"path": 2.6215, "optimal": 2.2033, "ratio": round(2.6215 / 2.2033, 4),
                  "units": "paper units (1 unit = 2 m here)"},
        "steps": s["steps"]["per_robot"][0],
    }


def _illumination(ctx: Context, world_name: str, c_level: float, paper_gain: float,
                  title: str) -> dict[str, Any]:
    """Explore with Algorithm 1, then run the exposure flow (11) on the vantage points."""
    import planning
    from fleet.run import resolve_world, run

    world = resolve_world(world_name)
    result = run(RunConfig(world=world_name, robots=1, seed=ctx.seed),
                 OutputConfig(out_dir=ctx.out_dir / "runs", run_id=world_name,
                              no_record=not ctx.record, progress=False))
    s = result.summary
    emap = result.explored_map
    path = np.asarray(s["vantage_points"][0], dtype=float)[:, :2]
    cfg = planning.IlluminationConfig(C=c_level, lam=0.1, mu=1.0, length_scale_m=world.scale)
    out = planning.optimise_path(path, np.asarray(emap.occupied_mask), emap.bounds,
                                 emap.resolution_m, cfg, free_mask=np.asarray(emap.free_mask))
    ratio = np.asarray(out.exposure_ratio, dtype=float)
    fig, (ax, ax2) = _figure(2)
    draw_world(ax, world)
    ax.plot(out.initial[:, 0], out.initial[:, 1], "--o", color="tab:green", ms=4,
            label="Algorithm 1 path")
    ax.plot(out.path[:, 0], out.path[:, 1], "-o", color="tab:red", ms=4, label="optimised")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    ax2.plot(out.times, ratio, "-", color="tab:red")
    ax2.set_xlabel("flow time t (paper units)")
    ax2.set_ylabel("total exposure / initial")
    ax2.set_title(f"gain {100 * (ratio[-1] - 1):.1f} % (paper about {100 * paper_gain:.0f} %)",
                  fontsize=9)
    _save(fig, ctx.out_dir / f"{world_name}.png")
    return {
        "ended": s["ended"], "vantage_points": int(path.shape[0]),
        "exposure_gain": float(ratio[-1] - 1.0), "exposure_gain_max": float(ratio.max() - 1.0),
        "paper_gain": paper_gain, "C": c_level, "iterations": int(ratio.shape[0] - 1),
        "rejected_updates": int(out.rejected),
        "path_length_initial_m": float(np.hypot(*np.diff(out.initial, axis=0).T).sum()),
        "path_length_optimised_m": float(np.hypot(*np.diff(out.path, axis=0).T).sum()),
    }


def fig10(ctx: Context) -> dict[str, Any]:
    return _illumination(ctx, "fig10", 15.0, 0.01, "Fig. 10: two circles, C = 15")


def fig11(ctx: Context) -> dict[str, Any]:
    return _illumination(ctx, "fig11", 20.0, 0.23, "Fig. 11: terrain with holes, C = 20")


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e for e in (
        Experiment("fig4a", "single observer, non-convex obstacles (7 steps)", fig4a),
        Experiment("fig5", "steps histogram over random worlds vs random walk", fig5),
        Experiment("fig6", "two observers, one obstacle (3 steps each)", fig6),
        Experiment("fig7", "two observers, three non-convex obstacles (4 steps)", fig7),
        Experiment("fig8", "three observers, four circles (3 steps)", fig8),
        Experiment("fig9", "target finding: path length against the optimal path", fig9),
        Experiment("fig10", "exposure post-processing, two circles (about 1 % gain)", fig10),
        Experiment("fig11", "exposure post-processing, terrain with holes (about 23 %)",
                   fig11),
    )
}


def reproduce(name: str, out_dir: Path = Path("logs"), *, runs: int = 20, jobs: int = 1,
              seed: int = 0, record: bool = False) -> tuple[Path, dict[str, Any]]:
    """Run experiment ``name``; return its folder and report (also written as JSON)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}; known: {', '.join(EXPERIMENTS)}")
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    folder = create_run_dir(Path(out_dir), None, f"reproduce-{name}", seed)
    ctx = Context(folder, runs=runs, jobs=jobs, seed=seed, record=record)
    exp = EXPERIMENTS[name]
    report = {"experiment": name, "title": exp.title, **exp.func(ctx)}
    report["figure"] = f"{name}.png"
    write_json(folder / "report.json", report)
    return folder, report
