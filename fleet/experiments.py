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

from fleet.config import OutputConfig, PlannerKind, RunConfig
from fleet.run.ids import create_run_dir
from fleet.run.outputs import write_json

log = logging.getLogger(__name__)


@dataclass
class Context:
    """What an experiment may use: where to write, how many seeds, how many workers."""

    out_dir: Path
    runs: int = 50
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
    """Obstacles filled grey and the domain outlined, equal axes, metres."""
    xmin, ymin, xmax, ymax = world.domain
    ax.plot([xmin, xmax, xmax, xmin, xmin], [ymin, ymin, ymax, ymax, ymin], "k-", lw=1)
    for obstacle in world.obstacles:
        for poly in getattr(obstacle.geometry, "geoms", [obstacle.geometry]):
            x, y = poly.exterior.xy
            ax.fill(x, y, color="0.75", ec="0.35", lw=0.8)
            for ring in poly.interiors:
                xi, yi = ring.xy
                ax.fill(xi, yi, color="white", ec="0.35", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_paths(ax: Any, summary: dict[str, Any]) -> None:
    colors = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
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
    import concurrent.futures as cf
    import multiprocessing

    from fleet.config import config_to_toml
    from fleet.sweep import _run_one

    runs_dir = ctx.out_dir / f"runs-{base.planner.value}"
    runs_dir.mkdir(parents=True, exist_ok=True)
    texts = [config_to_toml(base.replace(world=f"fig5@{s}", seed=s)) for s in seeds]
    if ctx.jobs <= 1:
        return [_run_one(t, str(runs_dir), False) for t in texts]
    ctx_mp = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=ctx.jobs, mp_context=ctx_mp) as pool:
        return list(pool.map(_run_one, texts, [str(runs_dir)] * len(texts),
                             [False] * len(texts)))


def _mean(values: list[Any]) -> float | None:
    v = [float(x) for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    return sum(v) / len(v) if v else None


EXPERIMENTS: dict[str, Experiment] = {
    e.name: e for e in (
        Experiment("fig4a", "single observer, non-convex obstacles (7 steps)", fig4a),
        Experiment("fig5", "steps histogram over random worlds vs random walk", fig5),
        Experiment("fig6", "two observers, one obstacle (3 steps each)", fig6),
        Experiment("fig7", "two observers, three non-convex obstacles (4 steps)", fig7),
        Experiment("fig8", "three observers, four circles (3 steps)", fig8),
    )
}


def reproduce(name: str, out_dir: Path = Path("logs"), *, runs: int = 50, jobs: int = 1,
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
