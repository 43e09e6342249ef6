"""Figs. 10-14: post-processing of an exploration path for a more uniform exposure (Section 4).

Each figure explores its world with Algorithm 1 in an ordinary fleet run in the paper's
setting (:func:`fleet.experiments.base.paper_run`: the point observer, teleport, ideal
sensor), rebuilds the level-set map of what the run saw from its vantage points
(:func:`fleet.experiments.scenes.rebuilt_map`, 5 cm cells, the planner's own resolution),
and runs the flow of :func:`planning.optimise_path` on it from the run's vantage points to
its steady state (the paper: "the flow eventually reaches a steady state"; stopped at
flow time 3 if it has not), with the paper's parameters:

======  =========  ============  =====  ======  ===  =====================================
figure  problem    world         C      lambda  mu   other
======  =========  ============  =====  ======  ===  =====================================
10      4.1        fig10         15     0.1     1
11      4.1        fig11         20     0.1     1
12      4.1        fig11         20     0.1     1    weights at (0.9, 0) and (-0.5, 0.25)
13      4.2        fig10         100    0.001   1    26 points (the paper: ds = 0.01, 26)
14      4.2        fig11         150    0.001   1    71 points (the paper: ds = 0.01, 71)
======  =========  ============  =====  ======  ===  =====================================

Choices the paper leaves open, written down: the known map is everything the run saw
(unseen cells block both sight and motion); every point keeps the run's buffer lambda
from the map's obstacles (less where the run's own vantage point was nearer); Fig. 12's
weights are ``w = 1 + 10 sum_j exp(-|x - c_j|^2 / (2 * 0.15^2))`` (paper units; the paper
gives the centres only), and its exposure ratio, like the paper's panel (b), is unweighted;
Problem 4.2 keeps the paper's point counts and spaces them along the path, with ``ds`` their
mean spacing (``ds = 0.01`` cannot hold with 26 points on a path several units long; see
:mod:`planning.illumination`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

import worlds
from fleet.experiments import plots
from fleet.experiments.base import Context, paper_run, world_of
from fleet.experiments.claims import Claim, gain_rule
from fleet.experiments.scenes import rebuilt_map

MAP_RES_M = 0.05
WEIGHT_CENTRES = ((0.9, 0.0), (-0.5, 0.25))
WEIGHT_SIGMA = 0.15
WEIGHT_PEAK = 10.0


@dataclass(frozen=True)
class Setup:
    figure: str
    world: str
    C: float
    lam: float
    paper_gain_pct: float
    paper_words: str
    n_points: int | None = None
    weighted: bool = False


SETUPS = {
    "fig10": Setup("fig10", "fig10", 15.0, 0.1, 1.0, "about 1 % (\"only roughly 1 %\")"),
    "fig11": Setup("fig11", "fig11", 20.0, 0.1, 23.0, "about 23 %"),
    "fig12": Setup("fig12", "fig11", 20.0, 0.1, 30.0, "about 30 %", weighted=True),
    "fig13": Setup("fig13", "fig10", 100.0, 0.001, 7.0, "about 7 %", n_points=26),
    "fig14": Setup("fig14", "fig11", 150.0, 0.001, 15.0, "slightly under 15 %", n_points=71),
}


def weights(emap: Any, scale: float) -> np.ndarray:
    """Fig. 12's importance weights on the map's cells."""
    c = emap.cell_centres() / scale
    w = np.ones(c.shape[:2])
    for cx, cy in WEIGHT_CENTRES:
        w += WEIGHT_PEAK * np.exp(-((c[..., 0] - cx) ** 2 + (c[..., 1] - cy) ** 2) / (2 * WEIGHT_SIGMA**2))
    return w


def postprocess(ctx: Context, figure: str) -> dict[str, Any]:
    """The post-processing experiment of ``figure`` (a key of :data:`SETUPS`)."""
    setup = SETUPS[figure]
    import planning

    from fleet.run.bodies import body_plan

    o = ctx.fan_out_one("explore", paper_run(world=setup.world, robots=1, seed=ctx.seed))
    world = world_of(o.config)
    if o.summary is None:
        raise ValueError(f"the exploration run of {setup.world} left no summary ({o.row.get('ended')})")
    emap = rebuilt_map(world, o.summary, resolution_m=MAP_RES_M)
    path = np.asarray(o.summary["vantage_points"][0], dtype=float).reshape(-1, 3)[:, :2]
    free = np.asarray(emap.free_mask)
    occ = ~free
    from scipy import ndimage

    clear = ndimage.distance_transform_edt(free) * MAP_RES_M
    cells = emap.cell_of(path)
    own = float(min(clear[i, j] for i, j in cells)) if len(cells) else 0.0
    keep = min(body_plan(o.config, world).buffer_m, 0.9 * own)
    cfg = planning.IlluminationConfig(C=setup.C, lam=setup.lam, mu=1.0, length_scale_m=world.scale,
                                      n_points=setup.n_points, min_clearance_m=keep)
    w = weights(emap, world.scale) if setup.weighted else None
    out = planning.optimise_path(path, occ, emap.bounds, MAP_RES_M, cfg, free_mask=free, weights=w)
    ratio = out.exposure_ratio
    gain = 100 * (ratio[-1] - 1)
    peak = int(np.argmax(ratio))
    stop = (f"steady state at t = {out.times[-1]:.2f}" if out.steady
            else f"no steady state by t = {out.times[-1]:.2f}")
    length0 = float(np.hypot(*np.diff(out.initial, axis=0).T).sum()) / world.scale
    length1 = float(np.hypot(*np.diff(out.path, axis=0).T).sum()) / world.scale
    cov = o.coverage
    why = (f"{stop}; peak {100 * (ratio[peak] - 1):+.1f} % at t = {out.times[peak]:.2f}; the exploration "
           f"({len(path)} vantage points, {o.end}) saw {100 * cov:.0f} % of the boundary" if cov is not None
           else stop)
    problem = cfg.problem
    claim = Claim(f"{setup.figure}.gain", f"Fig. {setup.figure[3:]}: exposure gain of Problem {problem} "
                  f"on {setup.world}" + (" with weights" if setup.weighted else ""),
                  setup.paper_words, setup.paper_gain_pct, gain_rule(setup.paper_gain_pct), float(gain),
                  f"{gain:+.1f} % ({stop})", 1, why=why)
    fig = _draw(ctx, setup, world, out, emap)
    return {"claims": [claim.as_dict()], "figures": [fig],
            "details": {"problem": problem, "C": setup.C, "lambda": setup.lam, "mu": 1.0,
                        "points": int(out.path.shape[0]), "ds_units": out.ds,
                        "vantage_points": int(len(path)), "exploration_end": o.end,
                        "exploration_coverage": cov, "gain_pct": float(gain),
                        "peak_gain_pct": float(100 * (ratio[peak] - 1)), "peak_t": float(out.times[peak]),
                        "steady": bool(out.steady), "t_end": float(out.times[-1]),
                        "iterations": int(len(out.times) - 1), "rejected_updates": int(out.rejected),
                        "min_clearance_m": keep, "path_length_units": [length0, length1],
                        "exposure_ratio": ratio[:: max(1, len(ratio) // 100)].round(5).tolist()}}


def _segments(ax: Any, path: np.ndarray, keep: np.ndarray, style: str, colour: str, lw: float,
              label: str | None) -> None:
    """Draw the segments ``path[i] -> path[i + 1]`` with ``keep[i]``; ``path`` (N, 2)."""
    xs: list[float] = []
    ys: list[float] = []
    for i in np.flatnonzero(keep):
        xs += [path[i, 0], path[i + 1, 0], np.nan]
        ys += [path[i, 1], path[i + 1, 1], np.nan]
    ax.plot(xs, ys, style, color=colour, lw=lw, label=label)


def _draw(ctx: Context, setup: Setup, world: worlds.World, out: Any, emap: Any) -> str:
    k, unit = plots.unit_of(world)
    fig, (ax, ax2) = plots.figure(1, 2, size=(5.0, 5.0))
    seen = np.asarray(emap.free_mask)
    c = emap.cell_centres()
    ax.contourf(c[0, :, 0] / k, c[:, 0, 1] / k, seen.astype(float), levels=[0.5, 1.5], colors=["#f1f1f1"])
    plots.draw_obstacles(ax, world, face=None, edge="tab:blue", lw=1.2, label="obstacles")
    ax.plot([], [], "s", color="#dddddd", label="explored (the known map)")
    ini, opt = out.initial / k, out.path / k
    jumps = ~np.asarray(out.clear_segments, bool)
    _segments(ax, ini, ~jumps, "--", "tab:green", 1.4, "initial path (Algorithm 1)")
    _segments(ax, opt, ~jumps, "-", "tab:red", 1.6, "optimised path")
    ax.plot(opt[:, 0], opt[:, 1], "o", color="tab:red", ms=3)
    if jumps.any():
        _segments(ax, ini, jumps, ":", "0.35", 0.9, f"jump between vantage points ({int(jumps.sum())}: "
                  "not clear on the known map, a backtrack)")
        _segments(ax, opt, jumps, ":", "0.35", 0.9, None)
    if setup.n_points is not None:
        orig = out.initial[out.originals] / k
        ax.plot(orig[:, 0], orig[:, 1], "^", color="magenta", ms=8, mec="k", mew=0.4,
                label="original observers' locations")
    if setup.weighted:
        wc = np.array(WEIGHT_CENTRES)
        ax.plot(wc[:, 0], wc[:, 1], "D", color="magenta", ms=9, mec="k", label="weight centres")
    ax.set_title(f"({'a'}) Fig. {setup.figure[3:]}: {len(out.path)} points, C = {setup.C:g}, "
                 f"λ = {setup.lam:g}, μ = 1", fontsize=9)
    ax2.plot(out.times, out.exposure_ratio, "-", color="tab:red")
    ax2.axhline(1.0, color="0.5", lw=0.6)
    ax2.set_xlabel("flow time t (paper units)")
    ax2.set_ylabel("∫ I(x; γ; t) dx / ∫ I(x; γ; 0) dx")
    end = "steady state" if out.steady else "stopped at t_max, not steady"
    ax2.set_title(f"(b) total exposure: {100 * (out.exposure_ratio[-1] - 1):+.1f} % ({end})", fontsize=9)
    ax2.grid(True, lw=0.3)
    return plots.save(fig, ctx.out_dir / f"{setup.figure}.png", legend_from=ax, ncol=3)
