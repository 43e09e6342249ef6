"""Fig. 5: steps to explore twelve random non-convex obstacles, Algorithm 1 against the
random walk (Section 3.3.2).

``--runs N`` seeded worlds ``fig5@<seed>`` (:func:`worlds.fig5_world`: obstacles and start
drawn together from the seed, as in the paper's 1000 runs with random starts and random
non-overlapping obstacles), each explored once by Algorithm 1 (nearest edge) and once by
the random walk (the next position drawn from the visible region), the walk capped at 400
steps as in the paper (``--walk-cap``), Algorithm 1 at 100. Both batches fan out through the
sweep backend.

Every run is classified by how it ended (:func:`fleet.experiments.base.end_class`); only
runs that ended ``finished`` count as having explored their world, and the step statistics
the paper gives (most often 19 or 20, at most 26, at least 11) are taken over those. The
histograms stack the runs by how they ended, so that runs that stopped early are seen, not
hidden; a second figure gives the distribution of the boundary coverage (ground truth).

``fig5robust`` (beyond the paper) reruns Fig. 5's Algorithm 1 batch with the testbed's
``robust`` estimators (:meth:`perception.VisibilityConfig.robust`: edges confirmed against
the raw ranges, curvature from circle fits) in place of the paper's, on the same worlds and
seeds, and states the same claims. Why: the paper's ENO curvature reads a disc's tangent
horizon with the wrong sign or near zero (issue 17's measurements), and the overshoot past
a horizon, ``min(rho - r1, 2 tan(pi/3) / kappa)``, goes astray with it; the two batches
side by side measure how much of the step counts' distance from the paper's that accounts
for.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from fleet.config import Perception, PlannerKind
from fleet.experiments import plots
from fleet.experiments.base import END_CLASSES, Context, Outcome, paper_run, world_of
from fleet.experiments.claims import Claim, Rule, Check, bound_rule, share_rule

#: Step cap of Algorithm 1 (the paper's maximum is 26).
HORIZON_CAP = 100
END_COLOURS = {"finished": "tab:blue", "unreachable": "tab:orange", "work left": "gold", "step cap": "tab:red",
               "time cap": "tab:purple", "failed": "black", "other": "tab:gray"}


def runs_of(ctx: Context, planner: PlannerKind, cap: int, perception: Perception = Perception.PAPER,
            batch: str | None = None) -> list[Outcome]:
    seeds = range(ctx.seed, ctx.seed + ctx.runs)
    return ctx.fan_out(batch or planner.value, [paper_run(world=f"fig5@{s}", robots=1, planner=planner,
                                                          max_steps=cap, seed=s, perception=perception)
                                                for s in seeds])


def summarise(outcomes: list[Outcome]) -> dict[str, Any]:
    ends = Counter(o.end for o in outcomes)
    fin = [o for o in outcomes if o.end == "finished"]
    steps = [int(o.row["steps_total"]) for o in fin if o.row.get("steps_total") is not None]
    cov = [float(o.coverage) for o in outcomes if o.coverage is not None]
    fin_cov = [float(o.coverage) for o in fin if o.coverage is not None]
    return {
        "runs": len(outcomes), "ends": {e: ends.get(e, 0) for e in END_CLASSES if ends.get(e)},
        "finished": len(fin), "steps_finished": steps,
        "steps_min": min(steps, default=None), "steps_max": max(steps, default=None),
        "steps_median": float(np.median(steps)) if steps else None,
        "steps_mode": Counter(steps).most_common(1)[0][0] if steps else None,
        "coverage_mean": float(np.mean(cov)) if cov else None,
        "coverage_min": min(cov, default=None),
        "coverage_quartiles": np.percentile(cov, [25, 50, 75]).tolist() if cov else None,
        "finished_below_0.99": sum(c < 0.99 for c in fin_cov),
    }


#: What the step counts of Fig. 5's own batch depend on (the paper's estimators through the link).
LINK_ROUNDING_WHY = ("the paper's estimators read ranges the link rounds to whole centimetres; their ENO "
                     "curvature at tangent horizons reads the rounding, and the overshoots past them go astray "
                     "(measured against the exact ranges by bench/link_rounding.py; fig5robust counts the "
                     "rounding as noise)")


def horizon_claims(key: str, label: str, h: dict[str, Any], n: int, setting: str = "") -> list[Claim]:
    """The claims on a batch of Algorithm 1 runs (:func:`summarise`'s ``h`` of ``n`` runs),
    keyed ``<key>.finished`` ... and titled after ``label``; ``setting`` (optional) is added
    to the reasons given for the step counts."""
    ends = ", ".join(f"{v} {k}" for k, v in h["ends"].items())
    not_fin = n - h["finished"]
    cov_words = (f"mean coverage {h['coverage_mean']:.3f}, lowest {h['coverage_min']:.3f}"
                 if h["coverage_mean"] is not None else "no coverage")
    why_steps = (f"over {h['finished']} finished runs of {n} ({ends})" if h["finished"]
                 else f"no run ended finished ({ends})") + (f"; {setting}" if setting else "")
    return [
        Claim(f"{key}.finished", f"{label}: Algorithm 1 runs that explored their world (ended finished)",
              "every run explores the environment", 1.0, share_rule(0.1), h["finished"] / n if n else None,
              f"{h['finished']} of {n} ({ends})", n, why=f"{not_fin} of {n} did not end finished; {cov_words}"),
        Claim(f"{key}.honest", f"{label}: finished Algorithm 1 runs that saw ≥ 99 % of the boundary",
              "qualitative: 'explored' means the whole boundary seen", 1.0, share_rule(0.1),
              (1 - h["finished_below_0.99"] / h["finished"]) if h["finished"] else None,
              f"{h['finished'] - h['finished_below_0.99']} of {h['finished']}", h["finished"],
              why=f"{h['finished_below_0.99']} finished runs saw less than 99 %"),
        Claim(f"{key}.typical", f"{label} (b, d): typical steps of Algorithm 1 (median of finished runs)",
              "most often 19 or 20", 19.5, Rule(Check.ABOUT, 1.0, 3.0, "steps"), h["steps_median"],
              "—" if h["steps_median"] is None else f"median {h['steps_median']:g}, mode {h['steps_mode']}",
              h["finished"], why=why_steps),
        Claim(f"{key}.max", f"{label} (d): most steps Algorithm 1 needed", "at most 26", 26,
              bound_rule("steps", 4), h["steps_max"], "—" if h["steps_max"] is None else str(h["steps_max"]),
              h["finished"], why=why_steps),
        Claim(f"{key}.min", f"{label} (d): fewest steps Algorithm 1 needed", "at least 11 (the minimum for "
              "this type of environment)", 11, Rule(Check.ABOUT, 1.0, 3.0, "steps"), h["steps_min"],
              "—" if h["steps_min"] is None else str(h["steps_min"]), h["finished"], why=why_steps),
    ]


def fig5(ctx: Context) -> dict[str, Any]:
    walk_cap = int(ctx.options.get("walk_cap", 400))
    horizon = runs_of(ctx, PlannerKind.HORIZON, HORIZON_CAP)
    walk = runs_of(ctx, PlannerKind.RANDOM, walk_cap)
    h, r = summarise(horizon), summarise(walk)
    claims = horizon_claims("fig5", "Fig. 5", h, len(horizon), LINK_ROUNDING_WHY) + [
        Claim("fig5.walk", f"Fig. 5 (c): random walks not done after {walk_cap} steps",
              "about a quarter of the runs (cap 400)", 0.25, Rule(Check.ABOUT, 0.05, 0.15),
              1 - r["finished"] / len(walk) if walk else None,
              f"{len(walk) - r['finished']} of {len(walk)} ({', '.join(f'{v} {k}' for k, v in r['ends'].items())})",
              len(walk), why=f"mean coverage of the walks {r['coverage_mean']:.3f}"
              + (f"; cap {walk_cap}, not the paper's 400" if walk_cap != 400 else "")
              if r["coverage_mean"] is not None else "no walk ran"),
    ]
    files = [_draw_histograms(ctx, horizon, walk, walk_cap),
             _draw_coverage(ctx, [(horizon, "Algorithm 1"), (walk, "random walk")], "fig5_coverage.png")]
    return {"claims": [c.as_dict() for c in claims], "figures": files,
            "details": {"walk_cap": walk_cap, "horizon_cap": HORIZON_CAP, "horizon": h, "random": r,
                        "seeds": [ctx.seed, ctx.seed + ctx.runs - 1]}}


def fig5_robust(ctx: Context) -> dict[str, Any]:
    """Fig. 5's Algorithm 1 batch with the ``robust`` estimators (the module docstring)."""
    horizon = runs_of(ctx, PlannerKind.HORIZON, HORIZON_CAP, Perception.ROBUST, batch="horizon_robust")
    h = summarise(horizon)
    label = "Fig. 5, robust estimators (beyond the paper)"
    claims = horizon_claims("fig5robust", label, h, len(horizon))
    fig, axes = plots.figure(1, 2, size=(5.6, 3.8))
    fin = [int(o.row["steps_total"]) for o in horizon if o.end == "finished" and o.row.get("steps_total") is not None]
    lo, hi = (min(fin), max(fin)) if fin else (0, HORIZON_CAP)
    _stacked(axes[0], [o for o in horizon if o.end == "finished"], np.arange(lo - 1, hi + 2) - 0.5)
    axes[0].set_title(f"Algorithm 1, robust estimators: steps of the {len(fin)} finished runs", fontsize=9)
    _coverage_panel(axes[1], horizon, "robust estimators")
    files = [plots.save(fig, ctx.out_dir / "fig5robust.png")]
    return {"claims": [c.as_dict() for c in claims], "figures": files,
            "details": {"horizon_cap": HORIZON_CAP, "perception": Perception.ROBUST.value, "horizon": h,
                        "seeds": [ctx.seed, ctx.seed + ctx.runs - 1]}}


def _stacked(ax: Any, outcomes: list[Outcome], bins: np.ndarray) -> None:
    data, colours, labels = [], [], []
    for e in END_CLASSES:
        vals = [int(o.row["steps_total"]) for o in outcomes if o.end == e and o.row.get("steps_total") is not None]
        if vals:
            data.append(vals)
            colours.append(END_COLOURS[e])
            labels.append(f"{e} ({len(vals)})")
    from matplotlib.ticker import MaxNLocator

    if data:
        ax.hist(data, bins=bins, stacked=True, color=colours, label=labels, edgecolor="white", linewidth=0.3)
        plots.marker_legend(ax, loc="upper right", title="ended", title_fontsize=7)
    else:
        ax.text(0.5, 0.5, "no run in this panel", ha="center", va="center", transform=ax.transAxes)
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # steps are whole numbers
    ax.set_xlabel("number of steps (vantage points, start included)")
    ax.set_ylabel("runs")


def _draw_histograms(ctx: Context, horizon: list[Outcome], walk: list[Outcome], walk_cap: int) -> str:
    fig, axes = plots.figure(2, 2, size=(5.2, 4.4))
    ax = axes[0]
    world = world_of(horizon[0].config)
    plots.draw_obstacles(ax, world)
    if horizon[0].summary:
        plots.draw_paths(ax, world, horizon[0].summary["vantage_points"])
        plots.marker_legend(ax, loc="upper right")
    ax.set_title(f"(a) sample environment fig5@{ctx.seed}, Algorithm 1 ({horizon[0].end})", fontsize=9)
    steps_h = [int(o.row["steps_total"]) for o in horizon if o.row.get("steps_total") is not None]
    top = max(steps_h, default=1) + 2
    _stacked(axes[1], horizon, np.arange(0, top + 1) - 0.5)
    axes[1].set_title(f"(b) Algorithm 1, nearest edge: {len(horizon)} runs", fontsize=9)
    _stacked(axes[2], walk, np.linspace(0, walk_cap + 1, 41))
    axes[2].set_title(f"(c) random walk, cap {walk_cap} steps: {len(walk)} runs", fontsize=9)
    fin = [int(o.row["steps_total"]) for o in horizon if o.end == "finished" and o.row.get("steps_total") is not None]
    lo, hi = (min(fin), max(fin)) if fin else (0, top)
    _stacked(axes[3], [o for o in horizon if o.end == "finished"], np.arange(lo - 1, hi + 2) - 0.5)
    axes[3].set_title(f"(d) close-up of (b), finished runs only ({len(fin)})", fontsize=9)
    return plots.save(fig, ctx.out_dir / "fig5.png")


def coverage_bins(values: list[float]) -> np.ndarray:
    """Histogram edges for coverages ``values``: from just below the lowest to 1, in steps
    of 0.25 % when every run saw at least 90 % (else 1 %), so that 0.99 is an edge and the
    runs either side of the 99 % line fall in different bars."""
    low = min(values, default=1.0)
    step = 0.0025 if low >= 0.9 else 0.01
    lo = max(0.0, math.floor(min(low, 0.99) / step) * step - step)
    return np.round(np.linspace(lo, 1.0, int(round((1.0 - lo) / step)) + 1), 6)


def _coverage_panel(ax: Any, outs: list[Outcome], name: str) -> None:
    """The runs' boundary coverage, stacked by how they ended, with the 99 % line."""
    data, colours, labels = [], [], []
    for e in END_CLASSES:
        vals = [float(o.coverage) for o in outs if o.end == e and o.coverage is not None]
        if vals:
            data.append(vals)
            colours.append(END_COLOURS[e])
            labels.append(f"{e} ({len(vals)})")
    if data:
        ax.hist(data, bins=coverage_bins([v for vals in data for v in vals]), stacked=True,
                color=colours, label=labels, edgecolor="white", linewidth=0.3)
    ax.axvline(0.99, color="k", ls=":", lw=0.8, label="99 %")
    # log counts: the few runs below 99 % would be invisible beside the hundreds near 100 %
    ax.set_yscale("log")
    ax.set_xlabel("boundary coverage (share of the true obstacle boundary seen)")
    ax.set_ylabel("runs (log scale)")
    ax.set_title(f"{name}: coverage of {len(outs)} runs, by how they ended", fontsize=9)
    plots.marker_legend(ax, loc="upper left")


def _draw_coverage(ctx: Context, batches: list[tuple[list[Outcome], str]], name: str) -> str:
    fig, axes = plots.figure(1, len(batches), size=(2.5 * len(batches), 3.8))
    for ax, (outs, label) in zip(axes, batches):
        _coverage_panel(ax, outs, label)
    return plots.save(fig, ctx.out_dir / name)
