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

    Returns ``(floats, ints, flags, zc, h_floats, h_ints, lam)``,
    packed so that few arrays cross back into Python (each costs a boxing):

    * ``floats (5, m)``: ``rho``, ``node_angle``, ``rho_tv``, ENO ``a0``, ``kappa``;
    * ``ints (4, m) int64``: ``piece``, ENO ``row_lo``, ``row_hi``, ``deg``;
    * ``flags (3, m) int8``: ``state``, ``edges`` and ``has_data`` (DATA or FILLED) as
      0/1 (a row viewed as bool is the boolean array);
    * ``zc (2, m, 5)``: ENO ``z`` and ``c``;
    * ``h_floats (k, 10)``: horizon ``theta``, ``near`` (2), ``far`` (2), ``curvature``,
      ``near_range``, ``far_range``, ``boundary_theta``, and a spare column;
      ``h_ints (k, 3) int64``: ``index``, ``side``, ``opens_to_free``;
    * ``lam``: the TV weight used.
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
    # Pieces with fewer than three originators (or ENO order 1) carry no curvature.
    n_piece = 0
    for b in range(m):
        if piece[b] + 1 > n_piece:
            n_piece = piece[b] + 1
    count = np.zeros(n_piece + 1, np.int64)
    for b in range(m):
        if state[b] == DATA:
            count[piece[b]] += 1
        else:
            kappa[b] = np.nan
    kappa_h = kappa.copy()
    for b in range(m):
        if order < 2 or piece[b] < 0 or count[piece[b]] < 3:
            kappa_h[b] = np.nan
    h_index, h_theta, h_near, h_far, h_side, h_curv, h_free, h_nr, h_fr, h_bound = horizon_kernel(
        ox, oy, rho_tv, state, node_angle, edges, piece, kappa_h, max_range, n_curv, n_skip
    )
    floats = np.empty((5, m))
    ints = np.empty((4, m), np.int64)
    flags = np.empty((3, m), np.int8)
    zc = np.empty((2, m, z.shape[1]))
    for b in range(m):
        floats[0, b] = rho[b]
        floats[1, b] = node_angle[b]
        floats[2, b] = rho_tv[b]
        floats[3, b] = a0[b]
        floats[4, b] = kappa[b]
        ints[0, b] = piece[b]
        ints[1, b] = row_lo[b]
        ints[2, b] = row_hi[b]
        ints[3, b] = deg[b]
        flags[0, b] = state[b]
        flags[1, b] = 1 if edges[b] else 0
        flags[2, b] = 1 if state[b] == DATA or state[b] == FILLED else 0
        for q in range(z.shape[1]):
            zc[0, b, q] = z[b, q]
            zc[1, b, q] = c[b, q]
    k = h_index.shape[0]
    h_floats = np.zeros((k, 10))
    h_ints = np.empty((k, 3), np.int64)
    for i in range(k):
        h_floats[i, 0] = h_theta[i]
        h_floats[i, 1] = h_near[i, 0]
        h_floats[i, 2] = h_near[i, 1]
        h_floats[i, 3] = h_far[i, 0]
        h_floats[i, 4] = h_far[i, 1]
        h_floats[i, 5] = h_curv[i]
        h_floats[i, 6] = h_nr[i]
        h_floats[i, 7] = h_fr[i]
        h_floats[i, 8] = h_bound[i]
        h_ints[i, 0] = h_index[i]
        h_ints[i, 1] = h_side[i]
        h_ints[i, 2] = 1 if h_free[i] else 0
    return floats, ints, flags, zc, h_floats, h_ints, lam
