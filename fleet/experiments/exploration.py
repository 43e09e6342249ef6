"""Figs. 4 and 6-8: exploration with one observer (Algorithm 1) and several (Algorithm 2).

Each is one ordinary fleet run in its library world in the paper's setting
(:func:`fleet.experiments.base.paper_run`: the point observer, teleport, ideal sensor, the world's
starts; concurrent mode for several observers, as the paper's figures). What is measured:

- steps: vantage points of the busiest robot, the start included (the summary's own count);
- whether the run explored its world: it ended ``finished`` (:func:`fleet.experiments.base.explored`),
  and the share of the true obstacle boundary its vantage points saw (ground truth);
- for Figs. 4d-f, the level-set reconstruction: the map ``phi = max_j Xi_j`` (eq. 7) rebuilt
  from the run's vantage points (:func:`fleet.experiments.scenes.rebuilt_map`), drawn with
  its zero level set, and the mean distance from the planner's reconstructed boundary points
  to the true boundary (the summary's ``map_error``).

Fig. 4c is the paper's own example of an incomplete exploration (narrow inlets a constant
buffer cannot enter), so no coverage is claimed for it; its run still says how it ended and
what it saw (in the reconstruction row, as Figs. 4a and 4b do).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import worlds
from fleet.experiments import plots
from fleet.experiments.base import Context, Outcome, explored, paper_run
from fleet.experiments.claims import Claim, Rule, Check, share_rule, steps_rule
from fleet.experiments.scenes import rebuilt_map

#: Figure -> (robots, paper's steps per observer or None, the paper's words on the steps).
PAPER = {
    "fig4a": (1, 7, "7 steps, no backtracking"),
    "fig4b": (1, None, "backtracks once, from one spiral into the other"),
    "fig4c": (1, None, "narrow inlets left unexplored (constant λ)"),
    "fig6": (2, 3, "3 steps by each observer"),
    "fig7": (2, 4, "4 steps"),
    "fig8": (3, 3, "3 steps"),
}


def explore_one(ctx: Context, name: str) -> Outcome:
    robots = PAPER[name][0]
    return ctx.fan_out_one(name, paper_run(world=name, robots=robots, seed=ctx.seed))


def path_shape(world: worlds.World, summary: dict[str, Any]) -> str:
    """What the steps were, measured on the vantage points: returns to an earlier vantage
    point (within 5 cm: Algorithm 1's backtracks) and steps shorter than 0.1 units."""
    back = short = 0
    for path in summary.get("vantage_points") or []:
        p = np.asarray(path, dtype=float).reshape(-1, 3)[:, :2]
        for j in range(1, len(p)):
            earlier = p[: j - 1]  # not the point it came from
            if len(earlier) and np.min(np.hypot(*(earlier - p[j]).T)) < 0.05:
                back += 1
            if np.hypot(*(p[j] - p[j - 1])) < 0.1 * world.scale:
                short += 1
    return f"{back} returns to an earlier vantage point, {short} steps shorter than 0.1 units"


def exploration_claims(name: str, o: Outcome, world: worlds.World) -> list[Claim]:
    robots, paper_steps, words = PAPER[name]
    s = o.summary or {}
    per = (s.get("steps") or {}).get("per_robot") or []
    steps = max(per) if per else None
    cov = o.coverage
    fig = f"Fig. {name[3:]}"
    end_words = end_text(o)
    claims = []
    if paper_steps is not None:
        claims.append(Claim(
            f"{name}.steps", f"{fig}: steps per observer to explore ({robots} observer{'s' * (robots > 1)})",
            words, paper_steps, steps_rule(paper_steps), steps,
            f"{per} ({end_words})" if per else "no run", 1,
            why=f"{end_words}, {o.coverage_text()}; {path_shape(world, s)}" if cov is not None
            else end_words))
    if name != "fig4c":
        ok = explored(o.row if o.summary is None else o.summary)
        claims.append(Claim(
            f"{name}.explored", f"{fig}: boundary seen by a run that ended finished",
            "the entire environment explored", 1.0, share_rule(0.05), cov if ok else None,
            f"{cov:.3f} ({end_words})" if cov is not None else end_words, 1,
            why=(f"{end_words}: a run counts only when it ended finished" if not ok or cov is None
                 else f"{100 * (1 - cov):.1f} % of the boundary unseen")))
    return claims


def reconstruction_claim(name: str, o: Outcome, world: worlds.World) -> Claim:
    err = ((o.summary or {}).get("map_error") or {}).get("mean_m")
    fig = {"fig4a": "4d", "fig4b": "4e", "fig4c": "4f"}[name]
    cell = 0.05 / world.scale
    ours = None if err is None else err / world.scale
    return Claim(f"{name}.reconstruction", f"Fig. {fig}: mean distance of the reconstructed "
                 f"boundary to the true one (paper units)",
                 "qualitative: the zero level set lies on the objects' boundaries", round(cell, 4),
                 Rule(Check.AT_MOST, 0.0, round(cell, 4), "units"), ours,
                 ("—" if ours is None else f"{ours:.4f} units ({1000 * err:.1f} mm)")
                 + f"; the run {end_text(o)}" + (f", {o.coverage_text()}" if o.coverage is not None else ""), 1,
                 why="" if ours is None else f"{ours / cell:.2f} map cells")


def fig4(ctx: Context, name: str) -> dict[str, Any]:
    from fleet.run import resolve_world

    world = resolve_world(name)
    o = explore_one(ctx, name)
    claims = exploration_claims(name, o, world) + [reconstruction_claim(name, o, world)]
    files = [_draw_fig4(ctx, name, world, o)] if o.summary else []
    return {"claims": [c.as_dict() for c in claims], "figures": files, "details": details(o)}


def end_text(o: Outcome) -> str:
    """``ended finished`` or ``ended unreachable (<what is left>)``, in the run's own words."""
    from fleet.station import describe_end

    end = (o.summary or {}).get("planner_end") or {}
    why = describe_end(end) if end else ""
    more = why.partition(": ")[2]
    return f"ended {o.end}" + (f" ({more})" if more else "")


def details(o: Outcome) -> dict[str, Any]:
    s = o.summary or {}
    return {"ended": s.get("ended", o.row.get("ended")), "end": o.end, "planner_end": s.get("planner_end"),
            "steps_per_robot": (s.get("steps") or {}).get("per_robot"),
            "boundary_coverage": o.coverage, "path_length_m": (s.get("path_length_m") or {}).get("per_robot"),
            "map_error": s.get("map_error"), "vantage_points": s.get("vantage_points")}


def _phi_panel(ax: Any, world: worlds.World, emap: Any) -> None:
    """The explored region as a level-set function, redistanced: the signed distance to the
    boundary of ``{phi >= 0}`` (the map's ``phi = max_j Xi_j`` is a radial distance, whose
    rays would hide the picture; the paper redistances too, Section 2.2.2 [3]), positive
    inside, with its zero level set."""
    from scipy import ndimage

    k, unit = plots.unit_of(world)
    c = emap.cell_centres()
    xs, ys = c[0, :, 0] / k, c[:, 0, 1] / k
    inside = np.asarray(emap.phi) >= 0
    h = float(xs[1] - xs[0])
    sd = (ndimage.distance_transform_edt(inside) - ndimage.distance_transform_edt(~inside)) * h
    lim = float(np.max(np.abs(sd)))
    im = ax.imshow(sd, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                   extent=(xs[0] - h / 2, xs[-1] + h / 2, ys[0] - h / 2, ys[-1] + h / 2),
                   interpolation="nearest")
    ax.contour(xs, ys, sd, levels=[0.0], colors="k", linewidths=0.9)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    ax.figure.colorbar(im, ax=ax, shrink=0.75, label="φ, signed distance; > 0 explored")


def _explored_background(ax: Any, world: worlds.World, emap: Any) -> None:
    k, _ = plots.unit_of(world)
    c = emap.cell_centres()
    ax.contourf(c[0, :, 0] / k, c[:, 0, 1] / k, (np.asarray(emap.phi) >= 0).astype(float),
                levels=[-0.5, 0.5, 1.5], colors=["#3d405b", "#f4f1de"], zorder=0)


def _draw_fig4(ctx: Context, name: str, world: worlds.World, o: Outcome) -> str:
    emap = rebuilt_map(world, o.summary)
    fig, (ax, ax2) = plots.figure(1, 2, size=(5.0, 4.7))
    _explored_background(ax, world, emap)
    plots.draw_obstacles(ax, world)
    plots.draw_paths(ax, world, o.summary["vantage_points"], colour="black", lw=1.4)
    ax.plot([], [], "s", color="#f4f1de", mec="0.5", label="explored")
    ax.plot([], [], "s", color="#3d405b", label="not seen")
    ax.set_title(f"({name[-1]}) Algorithm 1: {o.summary['steps']['per_robot'][0]} steps, {o.end}; "
                 f"o start, ★ end", fontsize=9)
    _phi_panel(ax2, world, emap)
    letter = {"fig4a": "d", "fig4b": "e", "fig4c": "f"}[name]
    ax2.set_title(f"({letter}) level-set reconstruction of the explored region", fontsize=9)
    ax.plot([], [], "-", color="k", lw=0.9, label="zero level set of φ (right)")
    return plots.save(fig, ctx.out_dir / f"{name}.png", legend_from=ax, ncol=5)


def multi(ctx: Context, name: str) -> dict[str, Any]:
    from fleet.run import resolve_world

    world = resolve_world(name)
    o = explore_one(ctx, name)
    claims = exploration_claims(name, o, world)
    files = [_draw_stages(ctx, name, world, o)] if o.summary else []
    return {"claims": [c.as_dict() for c in claims], "figures": files, "details": details(o)}


def _draw_stages(ctx: Context, name: str, world: worlds.World, o: Outcome) -> str:
    """Up to six stages (rounds of steps): the region explored so far, the paths so far and
    the current positions (red stars)."""
    k, _ = plots.unit_of(world)
    vps = o.summary["vantage_points"]
    rounds = max(len(p) for p in vps)
    stages = sorted(set(np.linspace(1, rounds, min(rounds, 6)).round().astype(int).tolist()))
    fig, axes = plots.figure(1, len(stages), size=(3.4, 3.5))
    for ax, j in zip(axes, stages):
        emap = rebuilt_map(world, o.summary, upto=j)
        _explored_background(ax, world, emap)
        plots.draw_obstacles(ax, world)
        for i, path in enumerate(vps):
            p = np.asarray(path, dtype=float).reshape(-1, 3)[:j, :2] / k
            ax.plot(p[:, 0], p[:, 1], "-o", color=plots.ROBOT_COLOURS[i % len(plots.ROBOT_COLOURS)], ms=3,
                    lw=1.0, label=f"observer {i}")
            ax.plot(p[-1, 0], p[-1, 1], "*", color="red", ms=13, mec="k", mew=0.5, zorder=6)
        ax.set_title(f"after step {j} of {rounds}", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0].plot([], [], "*", color="red", ms=10, mec="k", mew=0.5, label="current positions")
    axes[0].plot([], [], "s", color="#f4f1de", mec="0.5", label="explored so far")
    axes[0].plot([], [], "s", color="#3d405b", label="not seen yet")
    return plots.save(fig, ctx.out_dir / f"{name}.png", legend_from=axes[0], ncol=6)
