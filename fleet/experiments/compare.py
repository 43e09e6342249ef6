"""``compare``: horizon chasing, frontier and the random walk side by side (beyond the paper).

The three planners on the same generated worlds (``fig5@<seed>``) and the same seeds, in six
settings, each changing one thing from the first: one robot in teleport motion with the
ideal sensor and a perfect link; two robots, concurrent; two robots, sequential; physics
motion; the noisy ``rplidar`` sensor; a lossy link (20 % loss, 0.2 s latency, 1 %
corruption). Every planner gets the same budget of :data:`STEP_CAP` vantage points per
robot. At ``--runs N`` each setting has ``ceil(N / 50)`` worlds (at least 2, at most 20).

Reported per setting and planner: how the runs ended, the boundary coverage (ground
truth), steps, distance travelled and simulated time, and the coverage against distance
travelled (:mod:`fleet.experiments.curves`). The claims are the testbed's own promises,
not the paper's: horizon chasing explores (coverage of at least 0.97 on average, the bar
the planning work sets), and a run that ends ``finished`` has seen at least 99 % of the
boundary.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fleet.config import LinkFaults, Mode, Motion, PlannerKind, RunConfig
from fleet.experiments import plots
from fleet.experiments.base import END_CLASSES, Context, Outcome, world_of
from fleet.experiments.registry import COMPARE_WORLDS
from fleet.experiments.claims import Claim, Rule, Check, share_rule
from fleet.experiments.curves import coverage_curve
from fleet.experiments.tables import cell

STEP_CAP = 50
PLANNERS = (PlannerKind.HORIZON, PlannerKind.FRONTIER, PlannerKind.RANDOM)
PLANNER_COLOURS = {"horizon": "tab:blue", "frontier": "tab:green", "random": "tab:gray"}


@dataclass(frozen=True)
class Setting:
    name: str
    changes: dict[str, Any] = field(default_factory=dict)


SETTINGS = (
    Setting("1 robot, teleport, ideal, perfect link"),
    Setting("2 robots, concurrent", {"robots": 2}),
    Setting("2 robots, sequential", {"robots": 2, "mode": Mode.SEQUENTIAL}),
    Setting("physics motion", {"motion": Motion.PHYSICS}),
    Setting("rplidar (noisy) sensor", {"lidar": "rplidar"}),
    Setting("lossy link", {"link": LinkFaults(loss=0.2, latency_s=0.2, corrupt=0.01)}),
)


def table(rows: list[dict[str, Any]]) -> str:
    head = ("setting", "planner", "runs", "how they ended", "coverage mean (min)", "steps mean",
            "distance mean (m)", "sim time mean (s)")
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        out.append("| " + " | ".join(cell(x) for x in (
            r["setting"], r["planner"], r["runs"], r["ends"],
            "—" if r["coverage_mean"] is None else f"{r['coverage_mean']:.3f} ({r['coverage_min']:.3f})",
            "—" if r["steps_mean"] is None else f"{r['steps_mean']:.1f}",
            "—" if r["distance_mean"] is None else f"{r['distance_mean']:.1f}",
            "—" if r["sim_time_mean"] is None else f"{r['sim_time_mean']:.1f}")) + " |")
    return "\n".join(out) + "\n"


def row_of(setting: Setting, planner: PlannerKind, outs: list[Outcome]) -> dict[str, Any]:
    def mean(key: str) -> float | None:
        v = [float(o.row[key]) for o in outs if o.row.get(key) is not None]
        return float(np.mean(v)) if v else None

    cov = [float(o.coverage) for o in outs if o.coverage is not None]
    ends = [o.end for o in outs]
    return {"setting": setting.name, "planner": planner.value, "runs": len(outs),
            "ends": ", ".join(f"{ends.count(e)} {e}" for e in END_CLASSES if ends.count(e)),
            "finished": ends.count("finished"),
            "finished_below_0.99": sum(1 for o in outs if o.end == "finished" and (o.coverage or 0) < 0.99),
            "coverage_mean": float(np.mean(cov)) if cov else None, "coverage_min": min(cov, default=None),
            "steps_mean": mean("steps_total"), "distance_mean": mean("path_length_m"),
            "sim_time_mean": mean("sim_time_s")}


def compare(ctx: Context) -> dict[str, Any]:
    n = COMPARE_WORLDS(ctx.runs)
    seeds = list(range(ctx.seed, ctx.seed + n))
    rows, curves = [], {}
    for si, setting in enumerate(SETTINGS):
        for planner in PLANNERS:
            configs = [RunConfig(world=f"fig5@{s}", robots=1, planner=planner, max_steps=STEP_CAP, seed=s)
                       .replace(**setting.changes) for s in seeds]
            outs = ctx.fan_out(f"{si}-{planner.value}", configs)
            rows.append(row_of(setting, planner, outs))
            curves[(setting.name, planner.value)] = [
                coverage_curve(world_of(o.config), o.summary) for o in outs if o.summary]
    horizon = [r for r in rows if r["planner"] == "horizon"]
    cov = [r["coverage_mean"] for r in horizon if r["coverage_mean"] is not None]
    fin = sum(r["finished"] for r in horizon)
    below = sum(r["finished_below_0.99"] for r in horizon)
    worst = min(horizon, key=lambda r: r["coverage_mean"] if r["coverage_mean"] is not None else 2.0)
    claims = [
        Claim("compare.coverage", "Beyond the paper: horizon chasing's mean boundary coverage over the "
              "six settings", "— (the testbed's own bar: ≥ 0.97)", 0.97, Rule(Check.AT_LEAST, 0.0, 0.07),
              float(np.mean(cov)) if cov else None, f"{np.mean(cov):.3f}" if cov else "—",
              n * len(SETTINGS), why=f"lowest in '{worst['setting']}': {worst['coverage_mean']:.3f}"
              if worst["coverage_mean"] is not None else "no coverage"),
        Claim("compare.honest", "Beyond the paper: horizon-chasing runs ending finished that saw ≥ 99 % "
              "of the boundary", "— (the testbed's promise: all)", 1.0, share_rule(0.1),
              1 - below / fin if fin else None, f"{fin - below} of {fin}", fin,
              why=f"{below} finished runs saw less than 99 %"),
    ]
    return {"claims": [c.as_dict() for c in claims], "figures": [_draw(ctx, curves)],
            "tables": [{"title": "Planners side by side", "markdown": table(rows)}],
            "details": {"worlds": [f"fig5@{s}" for s in seeds], "step_cap": STEP_CAP, "rows": rows}}


def _draw(ctx: Context, curves: dict) -> str:
    fig, axes = plots.figure(2, 3, size=(4.6, 3.8))
    for ax, setting in zip(axes, SETTINGS):
        for planner in PLANNERS:
            c = PLANNER_COLOURS[planner.value]
            runs = curves.get((setting.name, planner.value), [])
            for i, (d, cov) in enumerate(runs):
                ax.plot(d, cov, "-", color=c, lw=1.0, alpha=0.8,
                        label=f"{planner.value} ({len(runs)} runs)" if i == 0 else None)
        ax.set_xlabel("distance travelled by the fleet (m)")
        ax.set_ylabel("boundary coverage")
        ax.set_ylim(0, 1.02)
        ax.grid(True, lw=0.3)
        ax.set_title(setting.name, fontsize=9)
        plots.marker_legend(ax, loc="lower right")
    return plots.save(fig, ctx.out_dir / "compare.png")
