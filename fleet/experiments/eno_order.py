"""Appendix A: the error of the ENO visibility function against the fan size delta theta.

Eq. (14)-(15): on a smooth visible piece, the degree-``n`` ENO interpolant of ``rho`` has
the error ``rho^(n+1)(xi) / (n+1)! prod (theta - theta_i)``, i.e. ``O(dtheta^(n+1))`` away
from the horizons; its first derivative ``O(dtheta^n)`` and its second ``O(dtheta^(n-1))``.

Setup (choices): a disc of radius 0.3 units seen from 1 unit away from its centre (the
paper analyses disjoint strictly convex objects); a point cloud of one exact point per
bin, at the bin centre moved by a seeded uniform offset of up to a quarter bin (so the
nodes are not a uniform grid, as the paper's originators are not); the visibility function
from :func:`perception.visibility_from_points` with ``n_bins`` from 90 to 1440 and ENO
degree 1-4. The error is the root mean square over the angles halfway between neighbouring
nodes on the middle 60 % of the visible arc (the bound holds for ``theta`` in ``[theta_3,
theta_(nu-4)]``), against the exact range of the disc. Why not the maximum: the error grows
steeply towards the horizons, and the last midpoint of a fixed window moves towards its
end as the fan shrinks, which bends the slope of the maximum by up to 0.4 (measured) while
the RMS over the window follows the order. The order is the least-squares slope of
``log error`` against ``log dtheta``, over the fans whose error stays above 1e-11 m
(round-off).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fleet.experiments import plots
from fleet.experiments.base import Context
from fleet.experiments.claims import Claim, Rule, Check

#: Fan sizes (bins per turn) and the ENO degrees measured.
BINS = (90, 128, 180, 256, 360, 512, 720, 1024, 1440)
DEGREES = (1, 2, 3, 4)
#: The disc (radius, metres) and the observer's distance from its centre (metres).
RADIUS_M = 0.6
DISTANCE_M = 2.0
#: Share of the visible half-angle where the errors are measured.
WINDOW = 0.6


def disc_range(theta: np.ndarray, d: float = DISTANCE_M, r: float = RADIUS_M) -> np.ndarray:
    """Exact range from ``(-d, 0)`` to the disc of radius ``r`` at the origin along
    ``theta`` (NaN where the ray misses), and its first two derivatives."""
    c, s = np.cos(theta), np.sin(theta)
    disc = r * r - (d * s) ** 2
    root = np.sqrt(np.where(disc >= 0, disc, np.nan))
    rho = d * c - root
    rho1 = -d * s - (-d * d * s * c) / root
    # d/dtheta of (d^2 s c / root) = d^2 cos(2 theta) / root + d^4 s^2 c^2 / root^3
    rho2 = -d * c + (d * d * np.cos(2 * theta)) / root + (d**4 * s * s * c * c) / root**3
    return np.stack((rho, rho1, rho2))


def errors(n_bins: int, degree: int, rng: np.random.Generator) -> tuple[float, float, float]:
    """RMS errors of ``rho``, ``rho_theta`` and curvature halfway between the nodes on the
    middle :data:`WINDOW` of the visible arc."""
    import perception

    half = math.asin(RADIUS_M / DISTANCE_M)
    d_theta = 2 * math.pi / n_bins
    centres = -math.pi + (np.arange(n_bins) + 0.5) * d_theta
    th = centres + rng.uniform(-0.25, 0.25, n_bins) * d_theta
    keep = np.abs(th) < half - 1e-9
    th = th[keep]
    rho = disc_range(th)[0]
    origin = np.array([-DISTANCE_M, 0.0])
    pts = origin + rho[:, None] * np.column_stack((np.cos(th), np.sin(th)))
    cfg = perception.VisibilityConfig(n_bins=n_bins, eno_order=degree)
    vis = perception.visibility_from_points(pts, origin, config=cfg)
    nodes = np.sort(th)
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    mid = mid[np.abs(mid) <= WINDOW * half]
    r, r1, _ = vis.rho_derivatives(mid)
    ex, ex1, _ = disc_range(mid)
    kappa = vis.curvature_at(mid)

    def rms(e: np.ndarray) -> float:
        return float(np.sqrt(np.mean(e * e)))

    return rms(r - ex), rms(r1 - ex1), rms(kappa - 1.0 / RADIUS_M)


def fitted_order(dtheta: np.ndarray, err: np.ndarray, floor: float = 1e-11) -> float | None:
    ok = err > floor
    if ok.sum() < 3:
        return None
    return float(np.polyfit(np.log(dtheta[ok]), np.log(err[ok]), 1)[0])


def appendix_a(ctx: Context) -> dict[str, Any]:
    dtheta = np.array([2 * math.pi / n for n in BINS])
    table: dict[int, dict[str, Any]] = {}
    for p in DEGREES:
        rows = [errors(n, p, np.random.default_rng(ctx.seed + i)) for i, n in enumerate(BINS)]
        e = np.array(rows)
        table[p] = {"rho": e[:, 0].tolist(), "rho_theta": e[:, 1].tolist(), "curvature": e[:, 2].tolist(),
                    "order_rho": fitted_order(dtheta, e[:, 0]),
                    "order_rho_theta": fitted_order(dtheta, e[:, 1]),
                    "order_curvature": fitted_order(dtheta, e[:, 2]) if p >= 2 else None}
    claims = []
    for p in DEGREES:
        got = table[p]["order_rho"]
        claims.append(Claim(
            f"appA.order{p}", f"Appendix A: fitted order of the degree-{p} ENO interpolant's "
            f"error against δθ (eq. 14)", f"error O(δθ^{p + 1}), i.e. order {p + 1}", p + 1,
            Rule(Check.AT_LEAST, 0.3, 0.7, ""), got,
            "—" if got is None else f"{got:.2f} (ρ′: {table[p]['order_rho_theta']:.2f}"
            + (f", κ: {table[p]['order_curvature']:.2f}" if table[p]["order_curvature"] else "") + ")",
            len(BINS), why="" if got is None else f"measured slope {got:.2f} over {len(BINS)} fans"))
    return {"claims": [c.as_dict() for c in claims], "figures": [_draw(ctx, dtheta, table)],
            "details": {"bins": list(BINS), "dtheta_rad": dtheta.tolist(),
                        "radius_m": RADIUS_M, "distance_m": DISTANCE_M,
                        "errors_m": {str(p): table[p] for p in DEGREES}}}


def _draw(ctx: Context, dtheta: np.ndarray, table: dict[int, dict[str, Any]]) -> str:
    fig, axes = plots.figure(1, 3, size=(4.2, 4.0))
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    for ax, key, what, shift in zip(axes, ("rho", "rho_theta", "curvature"),
                                    ("ρ (m)", "dρ/dθ (m/rad)", "κ (1/m)"), (1, 0, -1)):
        for p, c in zip(DEGREES, colours):
            e = np.array(table[p][key])
            order = table[p][f"order_{key}"]
            if key == "curvature" and p == 1:
                continue
            lab = f"degree {p}: slope {order:.2f}" if order is not None else f"degree {p}"
            ax.loglog(dtheta, e, "-", color=c, marker="sodD"[p - 1], ms=7 if p == 1 else 4,
                      mfc="none" if p == 1 else c, label=lab)
            ref = e[0] * (dtheta / dtheta[0]) ** (p + shift)
            ax.loglog(dtheta, ref, ":", color=c, lw=0.8)
        ax.set_xlabel("δθ (rad)")
        ax.set_ylabel(f"RMS error of {what}")
        slope = {1: "degree + 1", 0: "degree", -1: "degree − 1"}[shift]
        ax.set_title(f"{what.split(' ')[0]}: dotted lines have slope {slope}", fontsize=9)
        from matplotlib.ticker import FixedLocator, NullLocator

        ax.xaxis.set_major_locator(FixedLocator([0.005, 0.01, 0.02, 0.05]))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_xticklabels(["0.005", "0.01", "0.02", "0.05"])
        ax.grid(True, which="both", lw=0.3)
        plots.marker_legend(ax, loc="lower right")
    return plots.save(fig, ctx.out_dir / "appendix_a.png")
