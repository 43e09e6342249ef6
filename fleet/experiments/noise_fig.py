"""Fig. 3: visibility from noisy data, denoised by total variation (Section 2.3).

The paper adds noise of ``sigma = 0.05`` (its units; it writes "variance" but means the
standard deviation) to the projected point cloud, then filters, interpolates and denoises.
Here: the Fig. 1 point cloud (``fig1`` world, the same vantage point: the paper does not
say which scene Fig. 3 shows), each point moved along its ray from the vantage point by
Gaussian noise of ``0.05 * scale`` metres (one seeded generator per draw: seed, seed + 1,
...), through :func:`perception.visibility_from_points` told the noise level
(``noise_sigma_m``), so that the TV weight follows the pipeline's own rule.

Measured over the draws, against the noise-free visibility of the same cloud:

- the range error of the denoised function over its noisy input, RMS over the bins that
  hold the obstacle in both and lie more than three bins from a true jump;
- horizons against the noise-free ones (matched within two bins): recall and precision.

How the curvature behaves under this noise is the perception issue's business; the figure
shows it but no row judges it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import worlds
from fleet.experiments import plots
from fleet.experiments.base import Context
from fleet.experiments.claims import Claim, Rule, Check
from fleet.experiments.truth import match_angles, point_cloud
from fleet.experiments.visibility_figs import CLOUD_SPACING, _visibility_panel

#: The paper's noise, its units.
SIGMA_UNITS = 0.05


def noisy_visibility(world: worlds.World, cloud: np.ndarray, origin: np.ndarray, sigma_m: float,
                     rng: np.random.Generator, *, n_bins: int = 720) -> tuple[Any, np.ndarray]:
    """The visibility of ``cloud`` with radial Gaussian noise of ``sigma_m``, and the noisy
    cloud."""
    import perception

    d = cloud - origin
    r = np.hypot(d[:, 0], d[:, 1])
    noisy = origin + d * (np.maximum(r + rng.normal(0.0, sigma_m, r.shape), 1e-6) / r)[:, None]
    cfg = perception.VisibilityConfig(n_bins=n_bins, eno_order=4, noise_sigma_m=sigma_m,
                                      edge_length_scale_m=float(world.scale))
    return perception.visibility_from_points(noisy, origin, config=cfg), noisy


def fig3(ctx: Context) -> dict[str, Any]:
    import perception

    world = worlds.load_world("fig1")
    origin = np.array([world.starts[0].x, world.starts[0].y])
    sigma = SIGMA_UNITS * world.scale
    cloud = point_cloud(world, CLOUD_SPACING * world.scale)
    clean = perception.visibility_from_points(cloud, origin, config=perception.VisibilityConfig(
        n_bins=720, eno_order=4, edge_length_scale_m=float(world.scale)))
    truth = np.array([h.boundary_theta for h in clean.horizons])
    near_jump = np.zeros(clean.n_bins, bool)
    for i in np.flatnonzero(clean.edges):
        for k in range(-3, 5):
            near_jump[(i + k) % clean.n_bins] = True
    draws = max(1, ctx.runs)
    ratios, bias_raw, bias_tv, tps, hits, found_n = [], [], [], 0, 0, 0
    example = None
    for j in range(draws):
        vis, _ = noisy_visibility(world, cloud, origin, sigma, np.random.default_rng(ctx.seed + j))
        both = vis.has_data & clean.has_data & ~near_jump & (clean.rho < clean.max_range_m)
        e_raw = vis.rho[both] - clean.rho[both]
        e_tv = vis.rho_tv[both] - clean.rho[both]
        ratios.append(float(np.sqrt(np.mean(e_tv**2)) / np.sqrt(np.mean(e_raw**2))))
        found = np.array([h.boundary_theta for h in vis.horizons])
        tp, hit = match_angles(found, truth, 2 * vis.bin_width_rad)
        tps += tp
        hits += hit
        found_n += len(found)
        bias_raw.append(float(np.mean(e_raw)))
        bias_tv.append(float(np.mean(e_tv)))
        if j == 0:
            example = vis
    recall = hits / max(1, draws * len(truth))
    precision = tps / max(1, found_n)
    ratio = float(np.mean(ratios))
    files = [_draw(ctx, world, example, clean)]
    claims = [
        Claim("fig3.tv", "Fig. 3: TV denoising of ρ under σ = 0.05 noise (RMS range error "
              "after / before, away from the jumps)",
              "qualitative: the denoised boundary (black) follows the actual one", 0.5,
              Rule(Check.AT_MOST, 0.0, 0.25), ratio,
              f"{ratio:.3f} mean over {draws} draws (range {min(ratios):.3f}-{max(ratios):.3f})",
              draws, why=f"the denoised error is {ratio:.2f} of the noise, mostly the bias of "
              f"eq. 2's minimum per bin, which TV keeps: mean error {np.mean(bias_raw) / sigma:+.2f} σ "
              f"before, {np.mean(bias_tv) / sigma:+.2f} σ after"),
        Claim("fig3.recall", "Fig. 3: noise-free horizons found under σ = 0.05 noise (recall, "
              "within 2 bins)", "qualitative: cyan circles at the horizon points", 0.95,
              Rule(Check.AT_LEAST, 0.0, 0.1), recall,
              f"{hits} of {draws * len(truth)} found", draws,
              why=f"{draws * len(truth) - hits} of {draws * len(truth)} horizons missed"),
        Claim("fig3.precision", "Fig. 3: horizons reported under σ = 0.05 noise that are real "
              "(precision, within 2 bins)", "qualitative: cyan circles at the horizon points", 0.9,
              Rule(Check.AT_LEAST, 0.0, 0.2), precision,
              f"{tps} of {found_n} reported", draws,
              why=f"{found_n / draws:.1f} horizons reported per scan against {len(truth)} true ones"),
    ]
    return {"claims": [c.as_dict() for c in claims], "figures": files,
            "details": {"sigma_units": SIGMA_UNITS, "sigma_m": sigma, "draws": draws,
                        "tv_weight_m": float(example.tv_weight), "rms_ratio_mean": ratio,
                        "true_horizons": len(truth), "bias_raw_sigma": float(np.mean(bias_raw)) / sigma,
                        "bias_tv_sigma": float(np.mean(bias_tv)) / sigma, "reported_per_scan": found_n / draws,
                        "recall": recall, "precision": precision}}


def _draw(ctx: Context, world: worlds.World, vis: Any, clean: Any) -> str:
    k, unit = plots.unit_of(world)
    fig, (ax, ax2) = plots.figure(1, 2, size=(5.4, 5.0))
    _visibility_panel(ax, world, vis, boundary="noisy visible boundary (binned minimum, every 2nd bin)")
    lit = vis.has_data & np.isfinite(vis.node_angle)
    a = vis.node_angle[lit]
    p = vis.origin + vis.rho_tv[lit][:, None] * np.column_stack((np.cos(a), np.sin(a)))
    ax.plot(p[:, 0] / k, p[:, 1] / k, "o", mfc="none", mec="black", ms=2.5, mew=0.6,
            label="denoised visible boundary", zorder=4)
    plots.marker_legend(ax, loc="lower right")
    ax.set_title(f"(a) visibility from noisy data, σ = {SIGMA_UNITS} units", fontsize=9)
    th = vis.theta
    rho_raw = np.where(vis.has_data, vis.rho, np.nan) / k
    ax2.plot(th, rho_raw, "o", mfc="none", mec="magenta", ms=2.5, mew=0.5, label="noisy ρ (binned minimum)")
    ax2.plot(th, np.where(vis.has_data, vis.rho_tv, np.nan) / k, "D", color="black", ms=2,
             label="denoised ρ (TV)")
    ax2.plot(th, np.where(clean.has_data & (clean.rho < clean.max_range_m), clean.rho, np.nan) / k, "-",
             color="gold", lw=1.2, label="noise-free ρ")
    for h in vis.horizons:
        ax2.plot(h.theta, h.near_range / k, "o", mfc="none", mec="tab:green", ms=8, mew=1.5)
    ax2.plot([], [], "o", mfc="none", mec="tab:green", ms=8, mew=1.5, label="edges (horizon points)")
    lit_t = th[vis.has_data]
    ax2.set_xlim(float(lit_t.min()) - 0.1, float(lit_t.max()) + 0.1)
    ax2.set_xlabel("θ (rad)")
    ax2.set_ylabel(f"ρ ({unit})")
    ax2.set_title("(b) visibility function ρ", fontsize=9)
    plots.marker_legend(ax2, loc="upper right")
    return plots.save(fig, ctx.out_dir / "fig3.png")
