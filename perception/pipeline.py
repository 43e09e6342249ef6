"""The per-scan pipeline fused into one jitted call (few Python round trips).

:func:`pipeline_kernel` runs, inside compiled code, the kernels of the other modules in the
order of Section 2 of the paper: :func:`~perception.binning.bin_kernel` (eq. 2),
:func:`tv_bins_kernel` (Section 2.3), :func:`~perception.edges.edge_kernel` (eq. 4),
:func:`~perception.eno.eno_build_kernel` (Section 2.2), the ENO derivatives and the
curvature (eq. 28) at every originator, and :func:`~perception.horizons.horizon_kernel`.
Each of those is tested against its plain-Python twin; this module only composes them.
"""

from __future__ import annotations

import numba
import numpy as np

from perception.binning import DATA, FILLED, NO_RETURN, OUT, bin_kernel
from perception.curvature import obstacle_curvature_array
from perception.edges import edge_kernel
from perception.eno import eno_build_kernel, node_derivatives_kernel
from perception.horizons import horizon_kernel
from perception.tv import condat_kernel, periodic_tv_kernel


@numba.njit(cache=True)
def tv_bins_kernel(rho, state, lam):
    """ROF on every run of data bins (open chains cut by bins without data; the whole
    circle is one periodic chain when every bin holds data)."""
    m = rho.shape[0]
    out = rho.copy()
    if lam <= 0.0:
        return out
    has = np.empty(m, np.bool_)
    n_has = 0
    for b in range(m):
        has[b] = state[b] == DATA or state[b] == FILLED
        if has[b]:
            n_has += 1
    if n_has == 0:
        return out
    if n_has == m:
        periodic_tv_kernel(rho, lam, out)
        return out
    buf = np.empty(m)
    res = np.empty(m)
    for start in range(m):
        prev = start - 1 if start > 0 else m - 1
        if not has[start] or has[prev]:
            continue
        n = 0
        b = start
        while has[b]:
            buf[n] = rho[b]
            n += 1
            b = b + 1 if b + 1 < m else 0
        condat_kernel(buf[:n], lam, res[:n])
        b = start
        for q in range(n):
            out[b] = res[q]
            b = b + 1 if b + 1 < m else 0
    return out


@numba.njit(cache=True)
def pipeline_kernel(
    angles, ranges, ox, oy, max_range, n_bins, max_gap, dropout_bins, empty_is_free,
    tv_fixed, tv_per_sigma, sigma0, sigma_rel, threshold, length_scale, order, bias, n_curv,
    n_skip,
):
    """Bin, denoise, detect edges, build ENO, curvature at the originators, horizons.

    The TV weight is ``tv_fixed`` when it is ``>= 0``, otherwise the rule
    ``tv_per_sigma * (sigma0 + sigma_rel * mean range of the bins with a return)``.

    Returns ``(rho, node_angle, state, rho_tv, edges, piece, eno, kappa, originators,
    horizons, lam)`` where ``eno = (row_lo, row_hi, a0, z, c, deg)``, ``horizons`` is the
    tuple of :func:`~perception.horizons.horizon_kernel` and ``lam`` the TV weight used.
    """
    m = n_bins
    d = 2.0 * np.pi / m
    rho, node_angle, state = bin_kernel(angles, ranges, max_range, m, max_gap, dropout_bins)
    if empty_is_free:
        for b in range(m):
            if state[b] == OUT:
                state[b] = NO_RETURN
                rho[b] = max_range
    if tv_fixed >= 0.0:
        lam = tv_fixed
    else:
        total = 0.0
        count_data = 0
        for b in range(m):
            if state[b] == DATA:
                total += rho[b]
                count_data += 1
        typical = total / count_data if count_data > 0 else 0.0
        lam = tv_per_sigma * (sigma0 + sigma_rel * typical)
    rho_tv = tv_bins_kernel(rho, state, lam)
    # Ranges live in [0, M]: the box-constrained ROF minimiser is the clipped one (the
    # proximal map of TV plus a box indicator is the clip of the TV proximal map); here it
    # only removes round-off around 0 and M.
    for b in range(m):
        if rho_tv[b] < 0.0:
            rho_tv[b] = 0.0
        elif rho_tv[b] > max_range:
            rho_tv[b] = max_range
    edges = edge_kernel(rho_tv, state, node_angle, d, threshold, length_scale)
    piece, row_lo, row_hi, a0, z, c, deg = eno_build_kernel(rho_tv, state, node_angle, edges, order, bias)
    d1, d2 = node_derivatives_kernel(rho_tv, state, node_angle, row_lo, row_hi, a0, z, c, deg)
    kappa = obstacle_curvature_array(rho_tv, d1, d2)
    originators = np.full((m, 2), np.nan)
    # Pieces with fewer than three originators (or ENO order 1) carry no curvature.
    n_piece = 0
    for b in range(m):
        if piece[b] + 1 > n_piece:
            n_piece = piece[b] + 1
    count = np.zeros(n_piece + 1, np.int64)
    for b in range(m):
        if state[b] == DATA:
            count[piece[b]] += 1
            originators[b, 0] = ox + rho[b] * np.cos(node_angle[b])
            originators[b, 1] = oy + rho[b] * np.sin(node_angle[b])
        else:
            kappa[b] = np.nan
    kappa_h = kappa.copy()
    for b in range(m):
        if order < 2 or piece[b] < 0 or count[piece[b]] < 3:
            kappa_h[b] = np.nan
    harr = horizon_kernel(ox, oy, rho_tv, state, node_angle, edges, piece, kappa_h, max_range, n_curv, n_skip)
    eno = (row_lo, row_hi, a0, z, c, deg)
    return rho, node_angle, state, rho_tv, edges, piece, eno, kappa, originators, harr, lam
