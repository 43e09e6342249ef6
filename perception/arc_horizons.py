"""Curvature at horizons whose piece is too short for a fit of its own: the fit across the
cut of a grazing view (the circle fits of :mod:`perception.arcfit`)."""

from __future__ import annotations

import math

import numba
import numpy as np

from perception.arcfit import window_nodes
from perception.binning import DATA, FILLED, TWO_PI, next_in_piece
from perception.circle_fit import circle_curvature, circle_distance, taubin_core

#: Most cuts a horizon's fit crosses (:func:`arc_horizon_curvature_into`).
_MAX_CUTS = 3


@numba.njit(cache=True)
def _walk_piece(state, edge, start, step, limit, out):
    """Walk from bin ``start`` in direction ``step`` (+1 or -1) through its piece; write
    up to ``limit`` of its ``DATA`` bins into ``out`` in walk order. Returns ``(count,
    last)``: the number written and the last bin of the piece reached (where the walk
    stopped at the limit, the bin of the last node written)."""
    m = state.shape[0]
    b = start
    n = 0
    last = start
    seen = 0  # bins visited: a ring without edges ends after one turn
    while seen < m and b >= 0 and (state[b] == DATA or state[b] == FILLED):
        last = b
        seen += 1
        if state[b] == DATA:
            if n >= limit:
                break
            out[n] = b
            n += 1
        b = next_in_piece(b, step, m, edge)  # -1: an edge ends the piece
    return n, last


@numba.njit(cache=True)
def _fit_bins(bins, n, rho, node_angle):
    """The Taubin circle (:func:`taubin_core`) of the originators ``bins[:n]``, in the
    observer's frame."""
    sx = sy = sxx = sxy = syy = szx = szy = szz = 0.0
    for i in range(n):
        b = bins[i]
        x = rho[b] * math.cos(node_angle[b])
        y = rho[b] * math.sin(node_angle[b])
        z = x * x + y * y
        sx += x
        sy += y
        sxx += x * x
        sxy += x * y
        syy += y * y
        szx += z * x
        szy += z * y
        szz += z * z
    return taubin_core(n, sx, sy, sxx, sxy, syy, szx, szy, szz)


@numba.njit(cache=True)
def arc_horizon_curvature_into(table, rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min,
                               kappa):
    """Horizon curvatures (column 5 of the ``(k, 12)`` table of
    :func:`perception.horizons.horizon_table`) for pieces too short for their own fit.

    A piece that ends at a horizon with fewer originators than the scale rule's window
    is, most often, the last few samples of a surface seen at a grazing angle, cut off
    from the rest of it by one edge of eq. 4 or a few (at most ``_MAX_CUTS``, every piece
    between shorter than three originators) (the slope ``rho_theta`` grows without bound
    towards a tangent): the paper's estimate then has fewer than three samples and reads 0,
    a disc turned into a polygon corner. Here the fit continues across the piece's other
    end when (1) that end is an edge with data beyond it, (2) the short piece lies beyond
    it (the far side: the rest of the surface occludes it), and (3) every originator of the
    short piece lies on the circle fitted to the other piece's nearest originators within
    three noise standard deviations plus half the beam spacing. The horizon then gets the
    curvature of one fit over both (as many originators as the window holds), and so do
    the short piece's originators in ``kappa (m,)`` (updated in place). Otherwise the table
    keeps what it has. ``table``'s column 5 must hold the curvature at each horizon's near
    originator (``kappa`` there).
    """
    m = rho.shape[0]
    d = TWO_PI / m
    buf = np.empty(m, np.int64)
    for k in range(table.shape[0]):
        nb = int(table[k, 9])
        step = int(table[k, 10])
        if not (state[nb] == DATA or state[nb] == FILLED):
            continue
        r_near = table[k, 6]
        w = window_nodes(r_near, d, sigma0, sigma_rel, kappa_sigma, n_min, 1000000)
        n_p, last = _walk_piece(state, edge, nb, step, w, buf)
        if n_p == 0 or n_p >= min(w, n_min):
            continue
        # Across one cut after another while the pieces beyond are shorter than three
        # originators (a grazing view can cut a disc's last samples twice): each of
        # (1) the short piece's other end is an edge with data beyond it, and (2) the
        # short piece is the far side of that edge.
        n_q = 0
        for _ in range(_MAX_CUTS):
            nxt = last + step
            if nxt >= m:
                nxt = 0
            elif nxt < 0:
                nxt = m - 1
            if not (state[nxt] == DATA or state[nxt] == FILLED) or not edge[last if step > 0 else nxt]:
                n_q = 0
                break
            n_q, last_q = _walk_piece(state, edge, nxt, step, min(w, m) - n_p, buf[n_p:])
            if n_q == 0 or not (rho[buf[n_p - 1]] > rho[buf[n_p]]):
                n_q = 0
                break
            if n_q >= 3 or n_p + n_q >= min(w, m):
                break
            n_p += n_q  # a piece too short to fit: taken with the first
            last = last_q
            n_q = 0
        if n_q < 3:
            continue
        # (3) it lies on the other piece's circle.
        mx, my, mz, det, nx, ny, _ = _fit_bins(buf[n_p:], n_q, rho, node_angle)
        ok = True
        for i in range(n_p):
            b = buf[i]
            x = rho[b] * math.cos(node_angle[b])
            y = rho[b] * math.sin(node_angle[b])
            tol = 3.0 * (sigma0 + sigma_rel * rho[b]) + 0.5 * rho[b] * d
            if not (circle_distance(mx, my, mz, det, nx, ny, x, y) <= tol):
                ok = False
                break
        if not ok:
            continue
        mx, my, mz, det, nx, ny, _ = _fit_bins(buf, n_p + n_q, rho, node_angle)
        kap = circle_curvature(mx, my, mz, det, nx, ny, 0.0, 0.0)
        table[k, 5] = kap
        for i in range(n_p):
            kappa[buf[i]] = kap
