"""The per-scan pipeline fused into one jitted call (few Python round trips).

:func:`pipeline_kernel` runs, inside compiled code, the kernels of the other modules in the
order of Section 2 of the paper: :func:`~perception.binning.bin_kernel` (eq. 2),
:func:`tv_bins_kernel` (Section 2.3), :func:`~perception.edges.edge_kernel` (eq. 4) and,
with ``VisibilityConfig.robust()``, :func:`~perception.edges.confirm_edges_into` (the edges checked against the
noise), :func:`~perception.eno.eno_build_kernel` (Section 2.2), the curvature at every
originator - with ``robust()`` the circle fits of :func:`~perception.arcfit.arc_fit_into`, by
default (the paper's method) the ENO derivatives and eq. 28 (the loops of
:func:`~perception.eno.node_derivatives_kernel` and
:func:`~perception.curvature.obstacle_curvature_array` fused) - and
:func:`~perception.horizons.horizon_table` (with
:func:`~perception.arcfit.arc_horizon_curvature_into` after it for the circle fits).
Each of those is tested against its plain-Python twin; this module only composes them,
through their ``*_into`` forms, which write straight into rows of the packed outputs (no
copy at the end, few arrays to box).
"""

from __future__ import annotations

import numba
import numpy as np

from perception.arc_horizons import arc_horizon_curvature_into
from perception.arcfit import arc_fit_into
from perception.binning import DATA, FILLED, NO_RETURN, OUT, _wrap, bin_into
from perception.curvature import obstacle_curvature
from perception.edges import confirm_edges_into, edge_kernel
from perception.eno import _newton_horner, eno_build_into
from perception.horizons import horizon_table
from perception.tv import open_tv_into, periodic_tv_kernel, tv_workspace


@numba.njit(cache=True)
def tv_bins_kernel(rho, state, lam):
    """ROF on every run of data bins (open chains cut by bins without data; the whole
    circle is one periodic chain when every bin holds data)."""
    out = np.empty(rho.shape[0])
    tv_bins_into(rho, state, lam, out)
    return out


@numba.njit(cache=True)
def tv_bins_into(rho, state, lam, out):
    """:func:`tv_bins_kernel` writing into ``out (m,)`` (any prior content)."""
    m = rho.shape[0]
    n_has = 0
    for b in range(m):
        out[b] = rho[b]
        if state[b] == DATA or state[b] == FILLED:
            n_has += 1
    if lam <= 0.0 or n_has == 0:
        return
    if n_has == m:
        periodic_tv_kernel(rho, lam, out)
        return
    buf = np.empty(m)
    res = np.empty(m)
    work = tv_workspace(m)
    for start in range(m):
        prev = start - 1 if start > 0 else m - 1
        if not (state[start] == DATA or state[start] == FILLED) or (state[prev] == DATA or state[prev] == FILLED):
            continue
        n = 0
        b = start
        while state[b] == DATA or state[b] == FILLED:
            buf[n] = rho[b]
            n += 1
            b = b + 1 if b + 1 < m else 0
        if open_tv_into(buf[:n], lam, res[:n], work) >= 0:
            raise ValueError("a bin holding data has a non-finite range")
        b = start
        for q in range(n):
            out[b] = res[q]
            b = b + 1 if b + 1 < m else 0


@numba.njit(cache=True)
def pipeline_kernel(angles, ranges, yaw, ox, oy, max_range, max_gap, empty_is_free, params):
    """Bin, denoise, detect edges, build ENO, curvature at the originators, horizons.

    ``angles (n,)`` are in the sensor frame (rad; the world angle is ``angles + yaw``),
    ``ranges (n,)`` metres; ``params (18,) float64`` holds the configuration (see
    ``VisibilityConfig.kernel_params``): ``n_bins, dropout_bins, tv_fixed, tv_per_sigma,
    sigma0, sigma_rel, threshold, length_scale, order, bias, n_curv, n_skip, arc_fit,
    kappa_sigma, n_min_fit, confirm, n_confirm, z_confirm`` (one array crosses into
    compiled code for less than two scalars do). The TV weight is
    ``tv_fixed`` when it is ``>= 0``, otherwise the rule ``tv_per_sigma * (sigma0 +
    sigma_rel * mean range of the bins with a return)``.

    Returns ``(floats, ints, flags, zc, horizons, lam)``, packed so that few arrays cross
    back into Python (each costs a boxing):

    * ``floats (5, m)``: ``rho``, ``node_angle``, ``rho_tv``, ENO ``a0``, ``kappa``;
    * ``ints (4, m) int64``: ``piece``, ENO ``row_lo``, ``row_hi``, ``deg``;
    * ``flags (3, m) int8``: ``state``, ``edges`` and ``has_data`` (DATA or FILLED) as
      0/1 (a row viewed as bool is the boolean array);
    * ``zc (2, m, order + 1)``: ENO ``z`` and ``c``;
    * ``horizons (k, 12)``: ``theta``, ``near`` (2), ``far`` (2), ``curvature``,
      ``near_range``, ``far_range``, ``boundary_theta``, then ``index``, ``side`` and
      ``opens_to_free`` (integers, exact in float64);
    * ``lam``: the TV weight used.
    """
    n_bins = int(params[0])
    dropout_bins = int(params[1])
    tv_fixed = params[2]
    tv_per_sigma = params[3]
    sigma0 = params[4]
    sigma_rel = params[5]
    threshold = params[6]
    length_scale = params[7]
    order = int(params[8])
    bias = params[9]
    n_curv = int(params[10])
    n_skip = int(params[11])
    arc_fit = params[12] != 0.0
    kappa_sigma = params[13]
    n_min_fit = int(params[14])
    confirm = params[15] != 0.0
    n_confirm = int(params[16])
    z_confirm = params[17]
    n = angles.shape[0]
    world = np.empty(n)
    for k in range(n):
        world[k] = angles[k] + yaw
    m = n_bins
    d = 2.0 * np.pi / m
    # The packed outputs; every stage writes straight into its rows.
    floats = np.empty((5, m))
    ints = np.empty((4, m), np.int64)
    flags = np.empty((3, m), np.int8)
    zc = np.empty((2, m, order + 1))
    rho = floats[0]
    node_angle = floats[1]
    rho_tv = floats[2]
    a0 = floats[3]
    kappa = floats[4]
    piece = ints[0]
    state = flags[0]
    bin_into(world, ranges, max_range, m, max_gap, dropout_bins, rho, node_angle, state)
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
    tv_bins_into(rho, state, lam, rho_tv)
    # Ranges live in [0, M]: the box-constrained ROF minimiser is the clipped one (the
    # proximal map of TV plus a box indicator is the clip of the TV proximal map); here it
    # only removes round-off around 0 and M.
    for b in range(m):
        if rho_tv[b] < 0.0:
            rho_tv[b] = 0.0
        elif rho_tv[b] > max_range:
            rho_tv[b] = max_range
    edges = edge_kernel(rho_tv, state, node_angle, d, threshold, length_scale)
    if confirm:
        confirm_edges_into(rho, state, node_angle, edges, d, threshold, length_scale, sigma0, sigma_rel, n_confirm,
                           z_confirm)
    eno_build_into(rho_tv, state, node_angle, edges, order, bias, piece, ints[1], ints[2], a0, zc[0], zc[1],
                   ints[3])
    # Curvature (eq. 28) at the originators from the ENO derivatives at each node: the
    # loops of node_derivatives_kernel and obstacle_curvature_array in one pass, with no
    # arrays in between. Pieces with fewer than three originators (or ENO order 1)
    # carry no curvature for the horizons. (The three lines that pick the node's
    # interval repeat node_derivatives_kernel's: one helper inlined into both made this
    # kernel 1.5 x slower, measured; a test holds the two to the same numbers.)
    z = zc[0]
    c = zc[1]
    row_hi = ints[2]
    deg = ints[3]
    count = np.zeros(m + 1, np.int64)  # originators per piece (ids < m)
    for b in range(m):
        sb = state[b]
        flags[1, b] = 1 if edges[b] else 0
        flags[2, b] = 1 if sb == DATA or sb == FILLED else 0
        if sb != DATA:
            kappa[b] = np.nan
            continue
        count[piece[b]] += 1
        if arc_fit:
            continue
        r = row_hi[b]
        x = 0.0 if r == b else _wrap(node_angle[b] - a0[r])
        _, dp, ddp = _newton_horner(x, z[r], c[r], deg[r])
        rb = rho_tv[b]
        if np.isfinite(rb) and np.isfinite(dp) and np.isfinite(ddp):
            kappa[b] = obstacle_curvature(rb, dp, ddp)
        else:
            kappa[b] = 0.0  # as obstacle_curvature_array
    if arc_fit:
        # Circle fits to the raw originators (they smooth at their own scale); a horizon
        # takes the fit at its near originator, or one across a grazing cut.
        straight = np.empty(m, np.bool_)
        arc_fit_into(rho, state, node_angle, edges, sigma0, sigma_rel, kappa_sigma, n_min_fit, kappa, straight)
        h_out = horizon_table(ox, oy, rho_tv, state, node_angle, edges, piece, kappa, max_range, 1, 0)
        arc_horizon_curvature_into(h_out, rho, state, node_angle, edges, sigma0, sigma_rel, kappa_sigma, n_min_fit,
                                   kappa)
        # The horizons keep their fits (the overshoot past one needs the best estimate of
        # the curvature, not a test's verdict); the surface reads 0 where it is straight
        # within the noise.
        for b in range(m):
            if straight[b]:
                kappa[b] = 0.0
        return floats, ints, flags, zc, h_out, lam
    kappa_h = np.empty(m)
    for b in range(m):
        if order < 2 or piece[b] < 0 or count[piece[b]] < 3:
            kappa_h[b] = np.nan
        else:
            kappa_h[b] = kappa[b]
    h_out = horizon_table(ox, oy, rho_tv, state, node_angle, edges, piece, kappa_h, max_range, n_curv, n_skip)
    return floats, ints, flags, zc, h_out, lam
