"""Fig. 9: target finding in an unknown environment, against the optimal path on the known map.

Both configurations of the paper: (a)-(b) the ``fig9`` library world, (c)-(d) its second
observer-target configuration among the same disks (``fleet/experiments/worlds/fig9c.toml``).
Each is one fleet run with the target finder (Section 3.3.4: approach the edge nearest the
target until the target is visible), and the shortest path from the same start to a point
that sees the target on the *true* map (a 1 cm grid), for the body that made the run:
clearance equal to the robot's footprint radius for the tank (it cannot pass closer to an
obstacle than that), none for the paper's point observer; the optimum for a point,
clearance 0, is reported beside it in any case.
Lengths are in the paper's units (metres divided by the world's ``scale``); the run's length
is that of the path its robot drove.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import worlds
from fleet.config import PlannerKind
from fleet.experiments import plots
from fleet.experiments.base import Context, Outcome, paper_run, world_of
from fleet.experiments.claims import Claim, Rule, Check
from fleet.experiments.scenes import exact_scan, grid_axes, true_occupancy

WORLDS_DIR = Path(__file__).resolve().parent / "worlds"
#: (label, world, paper's path length, paper's optimal length), paper units.
CONFIGS = (("a", "fig9", 2.6215, 2.2033), ("c", str(WORLDS_DIR / "fig9c.toml"), 6.0557, 2.0349))
GRID_M = 0.01


def body_clearance_m(config: Any, world: worlds.World) -> float:
    """How near obstacles the run's body may pass: its footprint radius, nothing for the
    paper's point observer (the optimum of [4] is a point's)."""
    from fleet.run.bodies import body_plan

    return float(body_plan(config, world).footprint_radius_m)


def optimal(world: worlds.World, start: np.ndarray, clearance_m: float) -> Any:
    import planning

    occ, bounds = true_occupancy(world, GRID_M)
    return planning.optimal_sight_path(occ, bounds, GRID_M, start, np.asarray(world.target),
                                       clearance_m=clearance_m)


def length_rule(paper: float) -> Rule:
    """Lengths: within 5 % of the paper's (close 15 %), paper units."""
    return Rule(Check.ABOUT, round(0.05 * paper, 4), round(0.15 * paper, 4), "units")


def fig9(ctx: Context) -> dict[str, Any]:
    configs = [paper_run(world=w, robots=1, planner=PlannerKind.TARGET, seed=ctx.seed + i)
               for i, (_, w, _, _) in enumerate(CONFIGS)]
    outcomes = ctx.fan_out("target", configs)
    claims, details, panels = [], {}, []
    for (label, _, paper_path, paper_opt), o in zip(CONFIGS, outcomes):
        world = world_of(o.config)
        s = o.summary or {}
        seen = (s.get("target") or {}).get("seen")
        vp = np.asarray((s.get("vantage_points") or [[]])[0], dtype=float).reshape(-1, 3)
        start = vp[0, :2] if len(vp) else np.array([world.starts[0].x, world.starts[0].y])
        clearance = body_clearance_m(o.config, world)
        best = optimal(world, start, clearance)
        point = optimal(world, start, 0.0)
        k = world.scale
        found = (s.get("path_length_m") or {}).get("per_robot", [None])[0]
        found_u = None if found is None or not seen else found / k
        opt_u = best.length_m / k
        ratio = found_u / opt_u if found_u is not None and opt_u > 0 else None
        tag = "(a)-(b)" if label == "a" else "(c)-(d)"
        why_path = (f"the run ended {o.end} without seeing the target" if not seen else
                    f"{len(vp)} vantage points; the optimum for this body is {opt_u:.3f}, for a point "
                    f"{point.length_m / k:.3f}")
        claims += [
            Claim(f"fig9{label}.path", f"Fig. 9 {tag}: length of the target-finding path",
                  f"{paper_path}", paper_path, length_rule(paper_path), found_u,
                  "—" if found_u is None else f"{found_u:.4f} units ({found:.2f} m), {len(vp)} vantage points",
                  1, why=why_path),
            Claim(f"fig9{label}.optimal", f"Fig. 9 {tag}: optimal path to see the target, known map",
                  f"{paper_opt}", paper_opt, length_rule(paper_opt), opt_u,
                  f"{opt_u:.4f} units (error bound {best.error_bound_m / k:.4f}); point observer "
                  f"{point.length_m / k:.4f}", 1,
                  why=f"guessed world: the start sees the target after {opt_u:.3f} units for this body"),
            Claim(f"fig9{label}.ratio", f"Fig. 9 {tag}: target-finding path over the optimal path",
                  f"{paper_path} / {paper_opt} = {paper_path / paper_opt:.3f}",
                  round(paper_path / paper_opt, 4),
                  Rule(Check.ABOUT, round(0.05 * paper_path / paper_opt, 4),
                       round(0.15 * paper_path / paper_opt, 4)),
                  ratio, "—" if ratio is None else f"{ratio:.3f}", 1, why=why_path),
        ]
        details[label] = {"world": world.name, "ended": o.end, "target_seen": seen,
                          "path_units": found_u, "optimal_units": opt_u,
                          "optimal_point_units": point.length_m / k, "clearance_m": clearance,
                          "vantage_points": int(len(vp)), "ratio": ratio}
        panels.append((label, world, o, best))
    return {"claims": [c.as_dict() for c in claims], "figures": [_draw(ctx, panels)], "details": details}


def _draw(ctx: Context, panels: list[tuple[str, worlds.World, Outcome, Any]]) -> str:
    import perception

    fig, axes = plots.figure(len(panels), 2, size=(4.6, 4.4))
    for row, (label, world, o, best) in enumerate(panels):
        k, _ = plots.unit_of(world)
        ax, ax2 = axes[2 * row], axes[2 * row + 1]
        s = o.summary or {}
        vp = np.asarray((s.get("vantage_points") or [[]])[0], dtype=float).reshape(-1, 3)
        if len(vp):
            vis = perception.visibility(exact_scan(world, vp[-1]), perception.VisibilityConfig(
                edge_length_scale_m=float(world.scale)))
            xs, ys = grid_axes(world, 161)
            X, Y = np.meshgrid(xs, ys)
            seen = vis.xi(np.column_stack((X.ravel(), Y.ravel()))).reshape(X.shape) >= 0
            ax.contourf(xs / k, ys / k, seen.astype(float), levels=[0.5, 1.5], colors=["#b7e4c7"], zorder=0)
            ax.plot([], [], "s", color="#b7e4c7", ms=9, label="visible from the final position")
        plots.draw_obstacles(ax, world)
        if len(vp):
            ax.plot(vp[:, 0] / k, vp[:, 1] / k, "-o", color="tab:red", mfc="none", ms=6, lw=1.2,
                    label=f"observer's positions ({len(vp)})")
            ax.plot(vp[0, 0] / k, vp[0, 1] / k, "s", color="tab:red", ms=9, label="initial position")
            ax.plot(vp[-1, 0] / k, vp[-1, 1] / k, "*", color="tab:red", ms=15, mec="k", mew=0.5,
                    label="final position")
        ax.plot(world.target[0] / k, world.target[1] / k, "D", color="gold", mec="k", ms=9, label="target")
        length = (s.get("path_length_m") or {}).get("per_robot", [0.0])[0] / k
        ax.set_title(f"({label}) target finding: {length:.3f} units", fontsize=9)
        plots.marker_legend(ax, loc="lower right")
        plots.draw_obstacles(ax2, world)
        ax2.plot(best.path[:, 0] / k, best.path[:, 1] / k, "-", color="tab:red", lw=1.6,
                 label="optimal path (known map)")
        ax2.plot(best.path[0, 0] / k, best.path[0, 1] / k, "s", color="tab:red", ms=9, label="initial position")
        ax2.plot(best.path[-1, 0] / k, best.path[-1, 1] / k, "*", color="tab:red", ms=15, mec="k", mew=0.5,
                 label="first point that sees the target")
        ax2.plot(world.target[0] / k, world.target[1] / k, "D", color="gold", mec="k", ms=9, label="target")
        nxt = chr(ord(label) + 1)
        ax2.set_title(f"({nxt}) optimal path: {best.length_m / k:.3f} units", fontsize=9)
        plots.marker_legend(ax2, loc="lower right")
    return plots.save(fig, ctx.out_dir / "fig9.png")
