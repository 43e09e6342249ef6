"""``platform``: the tank experiments of the paper's ref. [9] (Landa et al., ACC 2007).

Two tanks in the ``platform`` arena (the UCLA testbed's 5 ft x 8 ft floor), physics motion,
commands and telemetry over a radio-like link, with both sensors of the testbed's kind
(``limited``: 60 beams to 3 m with 1 cm + 2 % noise, the "limited sensor data" of the title;
``rplidar``: a low-cost spinning LIDAR), in concurrent and sequential mode, with the
right-most edge policy of [9] (its sensors favoured going round objects counter-clockwise)
and the paper's nearest edge: eight configurations, ``ceil(N / 200)`` seeds each at
``--runs N`` (at least 1, at most 5).

The radio (choice): [9] ran its two-way radio at 30 Hz; here a packet waits for the next
30 Hz frame (uniform 0-33 ms, ``jitter``) after 33 ms of transit (``latency``), on a
57600-baud channel, with 5 % of packets lost and 0.5 % corrupted.

The paper reports the platform's results in words only ("satisfactory results ... where
noise is an issue"), so the claims are the testbed's own bar: the runs end ``finished``,
and they see at least 97 % of the boundary on average.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from fleet.config import LinkFaults, Mode, Motion, Policy, RunConfig
from fleet.experiments import plots
from fleet.experiments.base import Context, Outcome
from fleet.experiments.registry import PLATFORM_SEEDS
from fleet.experiments.claims import Claim, Rule, Check, share_rule
from fleet.experiments.compare import table
from fleet.experiments.curves import coverage_curve

RADIO = LinkFaults(loss=0.05, latency_s=1 / 30, jitter_s=1 / 30, corrupt=0.005, bandwidth_bps=57600)
SENSORS = ("limited", "rplidar")
MODES = (Mode.CONCURRENT, Mode.SEQUENTIAL)
POLICIES = (Policy.RIGHTMOST, Policy.NEAREST)


def platform(ctx: Context) -> dict[str, Any]:
    from fleet.experiments.compare import row_of, Setting
    from fleet.run import resolve_world

    world = resolve_world("platform")
    seeds = list(range(ctx.seed, ctx.seed + PLATFORM_SEEDS(ctx.runs)))
    rows, all_outs, examples = [], [], {}
    for sensor, mode, policy in itertools.product(SENSORS, MODES, POLICIES):
        name = f"{sensor}, {mode.value}, {policy.value}"
        configs = [RunConfig(world="platform", robots=2, motion=Motion.PHYSICS, lidar=sensor, mode=mode,
                             policy=policy, link=RADIO, seed=s) for s in seeds]
        outs = ctx.fan_out(f"{sensor}-{mode.value}-{policy.value}", configs)
        row = row_of(Setting(name), configs[0].planner, outs)
        row["planner"] = f"horizon ({policy.value})"
        rows.append(row)
        all_outs += outs
        examples[name] = outs[0]
    n = len(all_outs)
    fin = sum(o.end == "finished" for o in all_outs)
    cov = [o.coverage for o in all_outs if o.coverage is not None]
    worst = min(rows, key=lambda r: r["coverage_mean"] if r["coverage_mean"] is not None else 2.0)
    claims = [
        Claim("platform.finished", "Ref. [9]: two tanks, physics, lossy 30 Hz radio: runs that ended finished",
              "qualitative: the arena mapped by two tanks", 1.0, share_rule(0.25), fin / n if n else None,
              f"{fin} of {n}", n, why=", ".join(f"{r['setting']}: {r['ends']}" for r in rows if r["finished"] < r["runs"])),
        Claim("platform.coverage", "Ref. [9]: mean boundary coverage over the eight configurations",
              "qualitative: \"satisfactory results ... where noise is an issue\"", 0.97,
              Rule(Check.AT_LEAST, 0.0, 0.07), float(np.mean(cov)) if cov else None,
              f"{np.mean(cov):.3f} (lowest run {min(cov):.3f})" if cov else "—", n,
              why=f"lowest configuration {worst['setting']}: {worst['coverage_mean']:.3f}"
              if worst["coverage_mean"] is not None else "no coverage"),
    ]
    return {"claims": [c.as_dict() for c in claims], "figures": [_draw(ctx, world, examples)],
            "tables": [{"title": "Configurations", "markdown": table(rows)}],
            "details": {"radio": {"loss": RADIO.loss, "latency_s": RADIO.latency_s, "jitter_s": RADIO.jitter_s,
                                  "corrupt": RADIO.corrupt, "bandwidth_bps": RADIO.bandwidth_bps},
                        "seeds": seeds, "rows": rows,
                        "curves": {k: [c.tolist() for c in coverage_curve(world, o.summary)]
                                   for k, o in examples.items() if o.summary}}}


def _draw(ctx: Context, world: Any, examples: dict[str, Outcome]) -> str:
    fig, axes = plots.figure(2, 4, size=(4.0, 3.5))
    for ax, (name, o) in zip(axes, examples.items()):
        plots.draw_obstacles(ax, world)
        if o.summary:
            plots.draw_paths(ax, world, o.summary["vantage_points"], labels=False)
        cov = "—" if o.coverage is None else f"{o.coverage:.2f}"
        ax.set_title(f"{name}\n{o.end}, coverage {cov}", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].plot([], [], "-o", color=plots.ROBOT_COLOURS[0], ms=3, label="tank 0")
    axes[0].plot([], [], "-o", color=plots.ROBOT_COLOURS[1], ms=3, label="tank 1")
    axes[0].plot([], [], "o", mfc="none", mec="k", ms=8, label="start")
    axes[0].plot([], [], "*", color="0.5", mec="k", ms=10, label="last vantage point")
    return plots.save(fig, ctx.out_dir / "platform.png", legend_from=axes[0], ncol=4)
