"""The numpy ray cast that :mod:`worlds.raycast` used before its loop was compiled, kept as
the reference the compiled kernel must reproduce bit for bit."""

from __future__ import annotations

import numpy as np

ANGLE_PAD = 1e-9
PARAM_EPS = 1e-12


def numpy_cast(caster, origin, angles, max_range_m=np.inf) -> np.ndarray:
    """Ranges ``(n,)`` from ``origin`` along world ``angles`` against ``caster``'s edges and
    circles: each edge paired with the rays of its angular interval by ``searchsorted``."""
    o = np.asarray(origin, dtype=float).reshape(2)
    theta = np.asarray(angles, dtype=float).reshape(-1)
    best = np.full(theta.size, np.inf)
    dx, dy = np.cos(theta), np.sin(theta)
    _edges(caster, o, theta, dx, dy, best)
    if len(caster.circles):
        _circles(caster, o, dx, dy, best)
    best[best > max_range_m] = np.inf
    return best


def _edges(caster, o, theta, dx, dy, best) -> None:
    wrapped = np.mod(theta + np.pi, 2.0 * np.pi) - np.pi
    order = np.argsort(wrapped, kind="stable")
    sorted_theta = wrapped[order]
    pr = caster.p - o
    qr = caster.q - o
    a0 = np.arctan2(pr[:, 1], pr[:, 0])
    span = np.arctan2(qr[:, 1], qr[:, 0]) - a0
    span = np.mod(span + np.pi, 2.0 * np.pi) - np.pi
    lo = np.where(span >= 0, a0, a0 + span) - ANGLE_PAD
    hi = lo + np.abs(span) + 2.0 * ANGLE_PAD
    lo = np.where(lo < -np.pi, lo + 2.0 * np.pi, lo)
    hi = np.where(hi < lo, hi + 2.0 * np.pi, hi)
    wraps = hi > np.pi
    s1 = np.searchsorted(sorted_theta, lo, side="left")
    e1 = np.searchsorted(sorted_theta, np.minimum(hi, np.pi), side="right")
    s2 = np.zeros_like(s1)
    e2 = np.where(wraps, np.searchsorted(sorted_theta, hi - 2.0 * np.pi, side="right"), 0)
    counts = np.concatenate([e1 - s1, e2 - s2])
    firsts = np.concatenate([s1, s2])
    edge_of = np.concatenate([np.arange(len(lo)), np.arange(len(lo))])
    keep = counts > 0
    counts, firsts, edge_of = counts[keep], firsts[keep], edge_of[keep]
    total = int(counts.sum())
    if total == 0:
        return
    offsets = np.cumsum(counts) - counts
    within = np.arange(total) - np.repeat(offsets, counts)
    ray = order[np.repeat(firsts, counts) + within]
    edge = np.repeat(edge_of, counts)
    ex, ey = caster.d[edge, 0], caster.d[edge, 1]
    wx, wy = pr[edge, 0], pr[edge, 1]
    rx, ry = dx[ray], dy[ray]
    denom = rx * ey - ry * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * ry - wy * rx) / denom
    ok = (denom != 0.0) & (t >= 0.0) & (u >= -PARAM_EPS) & (u <= 1.0 + PARAM_EPS)
    np.minimum.at(best, ray[ok], t[ok])


def _circles(caster, o, dx, dy, best) -> None:
    cx = caster.circles[:, 0] - o[0]
    cy = caster.circles[:, 1] - o[1]
    r = caster.circles[:, 2]
    b = dx[:, None] * cx[None, :] + dy[:, None] * cy[None, :]
    c = cx * cx + cy * cy - r * r
    disc = b * b - c[None, :]
    hit = disc >= 0.0
    root = np.sqrt(np.where(hit, disc, 0.0))
    near = b - root
    t = np.where(c[None, :] >= 0.0, near, b + root)
    t = np.where(hit & (t >= 0.0), t, np.inf)
    np.minimum(best, t.min(axis=1), out=best)
