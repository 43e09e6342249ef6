"""Figs. 1 and 2: the visibility function of a point cloud, its ENO derivatives and
curvature, and the level-set visibility ``phi`` (Section 2).

Both use the ``fig1`` world seen from the paper's vantage point ``(-0.2, 0.6)`` (its
start). The data is the paper's: a point cloud evenly spaced along every obstacle outline
and wall (:func:`fleet.experiments.truth.point_cloud`, 0.002 units apart), hidden points
included (the projection filters them), through the public perception API
(:func:`perception.visibility_from_points`) with 720 bins and fourth-order ENO as in
Fig. 1 (b). Fig. 2 uses the same world and vantage point (the paper does not say which it
used).

Measured against the exact geometry:

- Fig. 1: the ENO curvature at the bin centres of the visible obstacle boundary, away from
  the horizons (bins more than three bins from a detected edge), against the true
  curvature of the obstacle there (:func:`fleet.experiments.truth.true_curvature`),
  as ``|kappa - kappa_true| r0`` with ``r0`` the obstacle's size (its radius; the blob's
  mean radius), so that inflection points do not divide by zero; and the detected
  horizons against the jumps of the exact visibility function (within two bins).
- Fig. 2: the sign of ``phi`` against exact visibility on a 201 x 201 node grid.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import shapely
from scipy import ndimage

import worlds
from fleet.experiments import plots
from fleet.experiments.base import Context
from fleet.experiments.claims import Claim, Rule, Check, share_rule
from fleet.experiments.scenes import grid_axes, true_visible
from fleet.experiments.truth import match_angles, point_cloud, stars_of, true_curvature, true_jumps

#: Spacing of the point cloud, paper units.
CLOUD_SPACING = 0.002
#: Bins on either side of an edge left out of the curvature error ("away from
#: discontinuities", Fig. 1 (b)).
EDGE_MARGIN_BINS = 3


def fig1_visibility(world: worlds.World, *, n_bins: int = 720, eno_order: int = 4) -> Any:
    """The Fig. 1 visibility function of ``world`` from its first start."""
    import perception

    origin = np.array([world.starts[0].x, world.starts[0].y])
    cfg = perception.VisibilityConfig(n_bins=n_bins, eno_order=eno_order,
                                      edge_length_scale_m=float(world.scale))
    cloud = point_cloud(world, CLOUD_SPACING * world.scale)
    return perception.visibility_from_points(cloud, origin, config=cfg)


def away_from_edges(vis: Any, margin: int = EDGE_MARGIN_BINS) -> np.ndarray:
    """``(m,) bool``: bins with data at least ``margin + 1`` bins from every edge."""
    near = np.zeros(vis.n_bins, bool)
    for i in np.flatnonzero(vis.edges):
        for k in range(-margin, margin + 2):
            near[(i + k) % vis.n_bins] = True
    return vis.has_data & ~near


def obstacle_sizes(world: worlds.World, points: np.ndarray) -> np.ndarray:
    """``(k,)`` radius of the obstacle each hit lies on (circles: r; blobs: their mean
    radius), NaN elsewhere."""
    out = np.full(points.shape[0], np.nan)
    for ob in world.obstacles:
        if ob.circle is not None:
            cx, cy, r = ob.circle
            out[np.abs(np.hypot(points[:, 0] - cx, points[:, 1] - cy) - r) < 2e-3] = r
    for star in stars_of(world):
        t = np.arctan2(points[:, 1] - star.cy, points[:, 0] - star.cx) - star.angle
        on = np.abs(np.hypot(points[:, 0] - star.cx, points[:, 1] - star.cy) - star.radius(t)) < 2e-3
        out[on] = star.r0
    return out


def fig1(ctx: Context) -> dict[str, Any]:
    world = worlds.load_world("fig1")
    vis = fig1_visibility(world)
    origin = vis.origin
    theta = vis.theta
    ok = away_from_edges(vis)
    rho_exact = worlds.raycast(world, origin, theta)
    hits = origin + rho_exact[:, None] * np.column_stack((np.cos(theta), np.sin(theta)))
    kappa_true = true_curvature(world, hits)
    size = obstacle_sizes(world, hits)
    kappa = vis.curvature_at(theta)
    on_obstacle = ok & np.isfinite(size) & np.isfinite(kappa_true)
    err = np.abs(kappa - kappa_true)[on_obstacle] * size[on_obstacle]
    rho_err = np.abs(vis.rho_at(theta) - rho_exact)[on_obstacle]
    jumps = true_jumps(world, origin)
    found = np.array([h.boundary_theta for h in vis.horizons])
    tp, hit = match_angles(found, jumps, 2 * vis.bin_width_rad)
    precision = tp / max(1, len(found))
    recall = hit / max(1, len(jumps))
    med = float(np.median(err)) if err.size else None
    files = [_draw_fig1(ctx, world, vis, kappa_true, ok)]
    claims = [
        Claim("fig1.curvature", "Fig. 1: ENO curvature on the visible obstacle boundary, away "
              "from the horizons (median |κ − κ_true|·r, r the obstacle's size)",
              "qualitative: high-order derivatives and curvature away from the discontinuities",
              0.05, Rule(Check.AT_MOST, 0.0, 0.1), med,
              f"{med:.4f} median, {np.percentile(err, 90):.4f} at the 90th percentile over "
              f"{err.size} bins" if err.size else "no bin away from the edges", 1,
              why=f"90th percentile {np.percentile(err, 90):.3f}" if err.size else "no samples"),
        Claim("fig1.horizons", "Fig. 1: horizons found against the jumps of the exact "
              "visibility function (min of recall and precision, within 2 bins)",
              "qualitative: cyan circles at the horizon points", 1.0, share_rule(0.2),
              min(precision, recall),
              f"{hit} of {len(jumps)} jumps found, {len(found) - tp} of {len(found)} detections spurious", 1,
              why=f"recall {recall:.2f}, precision {precision:.2f}"),
    ]
    return {
        "claims": [c.as_dict() for c in claims], "figures": files,
        "details": {
            "vantage_point_units": (origin / world.scale).tolist(), "n_bins": vis.n_bins,
            "eno_order": 4, "cloud_spacing_units": CLOUD_SPACING,
            "curvature_error_median": med, "curvature_bins": int(err.size),
            "rho_error_max_m": float(rho_err.max()) if rho_err.size else None,
            "horizons_detected": len(found), "true_jumps": len(jumps),
            "recall": recall, "precision": precision,
        },
    }


def _draw_fig1(ctx: Context, world: worlds.World, vis: Any, kappa_true: np.ndarray,
               ok: np.ndarray) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.0, 5.6), dpi=100)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(4, 2, width_ratios=(1.0, 1.1))
    ax = fig.add_subplot(grid[:, 0])
    _visibility_panel(ax, world, vis)
    ax.set_title("(a) visibility from (-0.2, 0.6)", fontsize=9)
    k, unit = plots.unit_of(world)
    t = np.linspace(-math.pi, math.pi, 4 * vis.n_bins, endpoint=False)
    r, r1, r2 = vis.rho_derivatives(t)
    kap = vis.curvature_at(t)
    surface = np.repeat(vis.has_data, 4)
    rows = ((r / k, "ρ", "k", f"ρ ({unit.split(',')[0]})"), (r1 / k, "dρ/dθ", "tab:blue", "dρ/dθ"),
            (r2 / k, "d²ρ/dθ²", "tab:green", "d²ρ/dθ²"), (kap * k, "κ, 4th-order ENO", "tab:red", "κ (1/unit)"))
    axes = [fig.add_subplot(grid[i, 1]) for i in range(4)]
    lit = vis.theta[vis.has_data]
    span = (float(lit.min()) - 0.15, float(lit.max()) + 0.15)
    for a, (arr, lab, col, ylab) in zip(axes, rows):
        vals = np.where(surface, arr, np.nan)
        a.plot(t, vals, "-", color=col, lw=1.0, label=lab)
        lo, hi = np.nanpercentile(vals, [2, 98])
        pad = 0.15 * (hi - lo) + 1e-9
        a.set_ylim(lo - pad, hi + pad)
        for i in np.flatnonzero(vis.edges):
            a.axvline(vis.theta[i] + 0.5 * vis.bin_width_rad, color="0.4", ls="--", lw=0.6)
        a.set_xlim(*span)
        a.set_ylabel(ylab, fontsize=8)
        a.tick_params(labelsize=7)
        if a is not axes[-1]:
            a.tick_params(labelbottom=False)
    axes[-1].plot(vis.theta, np.where(ok, kappa_true * k, np.nan), ".", color="tab:orange", ms=3,
                  label="κ of the true obstacle")
    axes[-1].plot([], [], "--", color="0.4", lw=0.6, label="edges (horizons)")
    axes[-1].set_xlabel("θ (rad)")
    for a in axes:  # beside the panel: inside it would cover the small disc's rows
        a.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    axes[0].set_title("(b) ρ, its ENO derivatives and κ on the visible boundary", fontsize=9)
    return plots.save(fig, ctx.out_dir / "fig1.png")


def _visibility_panel(ax: Any, world: worlds.World, vis: Any, *,
                      boundary: str = "visible boundary (every 2nd bin)") -> None:
    """Paper style: dark invisible, light visible, yellow true outline, magenta visible
    boundary points, cyan horizons, red star at the vantage point."""
    k, _ = plots.unit_of(world)
    xs, ys = grid_axes(world, 241)
    X, Y = np.meshgrid(xs, ys)
    seen = vis.xi(np.column_stack((X.ravel(), Y.ravel()))).reshape(X.shape) >= 0
    plots.shade_visible(ax, world, xs, ys, seen, labels=("visible", "hidden"))
    plots.draw_obstacles(ax, world, face=None, edge="gold", lw=1.4, label="actual boundary")
    pts = vis.originators[vis.has_data & np.isfinite(vis.originators[:, 0])]
    ax.plot(pts[::2, 0] / k, pts[::2, 1] / k, "o", mfc="none", mec="magenta", ms=2.5, mew=0.6,
            label=boundary, zorder=4)
    hz = np.array([h.near for h in vis.horizons]).reshape(-1, 2)
    ax.plot(hz[:, 0] / k, hz[:, 1] / k, "o", mfc="none", mec="cyan", ms=7, mew=1.4,
            label=f"horizon points ({len(hz)})", zorder=5)
    ax.plot(vis.origin[0] / k, vis.origin[1] / k, "*", color="red", ms=14, mec="k", mew=0.5,
            label="vantage point", zorder=6)
    plots.marker_legend(ax, loc="lower right")


def fig2(ctx: Context) -> dict[str, Any]:
    import perception

    world = worlds.load_world("fig1")
    vis = fig1_visibility(world)
    xs, ys = grid_axes(world, 201)
    phi = perception.visibility_phi(vis, xs, ys)
    X, Y = np.meshgrid(xs, ys)
    nodes = np.column_stack((X.ravel(), Y.ravel()))
    inside = shapely.contains_xy(world.obstacle_union(), nodes[:, 0], nodes[:, 1])
    truth = true_visible(world, vis.origin, nodes) & ~inside
    agree = float(np.mean((phi.ravel() >= 0) == truth))
    # how far the disagreeing nodes lie from the true shadow boundary, in cells
    t2 = truth.reshape(phi.shape)
    dist_cells = np.minimum(ndimage.distance_transform_edt(t2), ndimage.distance_transform_edt(~t2))
    wrong = (phi >= 0) != t2
    far_wrong = int(np.sum(wrong & (dist_cells > 1.5)))
    files = [_draw_fig2(ctx, world, vis, xs, ys, phi)]
    claims = [Claim("fig2.phi_sign", "Fig. 2: the level set φ ≥ 0 exactly where the exact "
                    "geometry is visible (share of 201 × 201 grid nodes)",
                    "qualitative: smooth level-set visibility, zero on the shadow boundary",
                    1.0, share_rule(0.03), agree,
                    f"{agree:.4f} of nodes agree; {int(wrong.sum())} disagree, {far_wrong} of "
                    f"them more than 1.5 cells from the true shadow boundary", 1,
                    why=f"{int(wrong.sum())} nodes disagree, {far_wrong} farther than 1.5 cells "
                        f"from the shadow boundary")]
    return {"claims": [c.as_dict() for c in claims], "figures": files,
            "details": {"nodes": int(phi.size), "agree": agree, "disagree": int(wrong.sum()),
                        "disagree_beyond_1.5_cells": far_wrong,
                        "phi_range_units": [float(phi.min() / world.scale), float(phi.max() / world.scale)]}}


def _draw_fig2(ctx: Context, world: worlds.World, vis: Any, xs: np.ndarray, ys: np.ndarray,
               phi: np.ndarray) -> str:
    k, unit = plots.unit_of(world)
    fig, (ax, ax2) = plots.figure(1, 2, size=(5.0, 4.6))
    plots.draw_obstacles(ax, world, face=None, edge="tab:green", lw=1.5, label="obstacles")
    ax.contour(xs / k, ys / k, phi, levels=[0.0], colors="tab:blue", linewidths=1.3)
    ax.plot([], [], "-", color="tab:blue", label="shadow boundary (φ = 0)")
    ax.plot(vis.origin[0] / k, vis.origin[1] / k, "*", color="red", ms=14, label="observer")
    plots.marker_legend(ax, loc="lower right")
    ax.set_title("(a) obstacles, observer, shadow boundary", fontsize=9)
    lim = float(np.max(np.abs(phi))) / k
    im = ax2.contourf(xs / k, ys / k, phi / k, levels=np.linspace(-lim, lim, 25), cmap="RdBu_r")
    ax2.contour(xs / k, ys / k, phi, levels=[0.0], colors="k", linewidths=0.8)
    ax2.set_aspect("equal")
    ax2.set_xlabel(f"x ({unit})")
    ax2.set_ylabel(f"y ({unit})")
    ax2.figure.colorbar(im, ax=ax2, shrink=0.8, label=f"φ ({unit}); > 0 visible")
    ax2.set_title("(b) visibility level-set function φ (black: φ = 0)", fontsize=9)
    return plots.save(fig, ctx.out_dir / "fig2.png")
