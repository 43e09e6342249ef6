r"""ENO interpolation of the visibility function on its continuous pieces (Section 2.2).

A *piece* is a maximal run of bins holding data (``DATA`` or ``FILLED``) with no detected
edge between neighbours; when every bin holds data and there is no edge at all, the piece
is the whole circle and is periodic. The interpolation *nodes* of a piece are its
originators: the angle :math:`\theta_j` of the point that gave each ``DATA`` bin its
minimum and the (denoised) value :math:`\rho_j` there. Using the originators' own angles
rather than the bin centres keeps the data exact on a noiseless scene: with several beams
per bin the minimiser is rarely at the centre, and a bin-centre abscissa would cost a
first-order error that the second derivative (and so the curvature) would amplify by
:math:`1/\delta\theta`.

On each interval :math:`[\theta_j, \theta_{j+1}]` the ENO procedure of Harten, Engquist,
Osher and Chakravarthy builds the degree-``p`` Newton polynomial through a stencil that
starts as :math:`\{j, j+1\}` and grows one node at a time towards the side whose next
divided difference is smaller in magnitude. Stencils never leave their piece, so they never
cross a detected edge; a piece with ``K`` nodes supports degree at most ``K - 1``. Beyond
the first and last node of a non-periodic piece (up to the bin edges where the piece ends)
the end interval's polynomial is extrapolated.

Accuracy: on an interval whose stencil stays inside a smooth piece, the interpolant of
degree ``p`` has error :math:`O(\delta\theta^{p+1})`, the first derivative
:math:`O(\delta\theta^{p})` and the second :math:`O(\delta\theta^{p-1})` (eq. 14-15).

References
----------
.. [1] A. Harten, B. Engquist, S. Osher, S. Chakravarthy, "Uniformly high order accurate
   essentially non-oscillatory schemes, III", J. Comput. Phys. 71 (1987) 231-303.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from perception.binning import DATA, FILLED, NO_RETURN, TWO_PI, _wrap

MAX_ORDER = 4


# The two helpers are inlined into their caller (numba IR inlining): a compiled call
# passing a dozen arrays costs, per piece, about what a short piece's work does
# (eno_build_into: -6 % on the scans of bench/perception.py), and a constant order given
# at the call site reaches their loops.
@numba.njit(cache=True, inline="always")
def _divided_differences(xs, ys, n, p, dd):
    """Fill ``dd[l, i] = f[x_i, ..., x_{i+l}]`` for ``l <= p`` over the first ``n`` nodes."""
    for i in range(n):
        dd[0, i] = ys[i]
    for level in range(1, p + 1):
        for i in range(n - level):
            dd[level, i] = (dd[level - 1, i + 1] - dd[level - 1, i]) / (xs[i + level] - xs[i])


@numba.njit(cache=True, inline="always")
def _eno_intervals(xs, dd, first, count, lo, hi, p, bias, nbin, node_angle, a0, z, c, deg):
    """ENO stencils and Newton coefficients of the intervals ``(j, j+1)`` for ``j`` in
    ``first .. first + count - 1`` of the nodes ``xs`` (divided differences ``dd``),
    stencils limited to ``[lo, hi]``. Interval ``j`` is stored in row ``nbin[j]``: its
    Newton nodes relative to ``xs[j]`` in ``z``, coefficients in ``c``, degree in ``deg``.

    One call per piece, with the per-interval work written inline: in compiled code a
    call per interval passing arrays costs more than the stencil choice itself. The
    indices are unsigned (no negative-index wrap test per access) and, where both sides
    are open, the choice is made by selects rather than a branch that the data would
    mispredict about half the time (together 20 % off the build, measured).
    """
    u1 = np.uint64(1)
    ulo = np.uint64(lo)
    uhi = np.uint64(hi)
    for jj in range(first, first + count):
        j = np.uint64(jj)
        r = np.uint64(nbin[j])
        a0[r] = node_angle[r]
        s = j
        e = j + u1
        xj = xs[j]
        z[r, 0] = 0.0
        z[r, 1] = xs[j + u1] - xj
        c[r, 0] = dd[0, j]
        c[r, 1] = dd[1, j]
        dg = 1
        for lev in range(2, p + 1):
            level = np.uint64(lev)
            can_left = s > ulo
            can_right = e < uhi
            if can_left and can_right:
                # Both sides open: ties go left unless the stencil already leans left.
                dl = dd[level, s - u1]
                dr = dd[level, s]
                n_left = j - s
                n_right = e - (j + u1)
                al = abs(dl)
                ar = abs(dr)
                wl = al * bias if n_right < n_left else al
                wr = ar * bias if n_left < n_right else ar
                go_left = (wl < wr) | ((wl == wr) & (n_right >= n_left))
            elif can_left:
                go_left = True
                dl = dd[level, s - u1]
                dr = 0.0
            elif can_right:
                go_left = False
                dl = 0.0
                dr = dd[level, s]
            else:
                break
            s = s - u1 if go_left else s
            e = e if go_left else e + u1
            k = s if go_left else e
            z[r, level] = xs[k] - xj
            c[r, level] = dl if go_left else dr
            dg = lev
        deg[r] = dg
        for level in range(dg + 1, z.shape[1]):  # unused levels: defined, never read
            z[r, level] = 0.0
            c[r, level] = 0.0


@numba.njit(cache=True)
def eno_build_kernel(rho, state, node_angle, edge, order, bias):
    """Pieces and ENO polynomials of the binned visibility function.

    Returns ``piece (m,) int64`` (piece id, -1 where no data), ``row_lo, row_hi (m,)
    int64`` (the polynomial row used for angles below / at-or-above the bin's node; -1
    where no data), ``a0 (m,)`` (reference angle of each row, rad), ``z (m, order + 1)`` (Newton
    nodes relative to ``a0``), ``c (m, order + 1)`` (Newton coefficients), ``deg (m,) int64``.
    """
    m = rho.shape[0]
    piece = np.empty(m, np.int64)
    row_lo = np.empty(m, np.int64)
    row_hi = np.empty(m, np.int64)
    a0 = np.empty(m)
    z = np.empty((m, order + 1))
    c = np.empty((m, order + 1))
    deg = np.empty(m, np.int64)
    eno_build_into(rho, state, node_angle, edge, order, bias, piece, row_lo, row_hi, a0, z, c, deg)
    return piece, row_lo, row_hi, a0, z, c, deg


@numba.njit(cache=True, error_model="numpy")
def eno_build_into(rho, state, node_angle, edge, order, bias, piece, row_lo, row_hi, a0, z, c, deg):
    """:func:`eno_build_kernel` writing into its outputs (``piece, row_lo, row_hi, a0, z,
    c, deg``, any prior content), so that a caller can build straight into rows of packed
    outputs.

    Three passes (fewer, longer loops than one set per piece): the links between
    neighbouring bins, with every output given its default; one walk around the circle
    that numbers the pieces, lists all their nodes in one table and sets the rows each bin
    evaluates with; then the divided differences of the whole table at once and the
    stencils piece by piece. Differences across the end of one piece and the start of the
    next are computed but never read (stencils stay inside their piece), so they may be
    anything, which is why division by zero is left unchecked (``error_model="numpy"``).
    """
    m = rho.shape[0]
    n_col = z.shape[1]
    p = order
    # Pass 1: links (has data, the next bin has data, no edge between), defaults, and the
    # rows of bins without a node zeroed (the rows of nodes are written in full below).
    link = np.empty(m, np.bool_)
    s0 = state[0]
    h0 = s0 == DATA or s0 == FILLED
    hb = h0
    n_link = 0
    n_has = 0
    for b in range(m):
        if b + 1 < m:
            sn = state[b + 1]
            hn = sn == DATA or sn == FILLED
        else:
            hn = h0
        lk = hb and hn and not edge[b]
        link[b] = lk
        if lk:
            n_link += 1
        if hb:
            n_has += 1
        hb = hn
        piece[b] = -1
        row_lo[b] = -1
        row_hi[b] = -1
        a0[b] = 0.0
        deg[b] = 0
        if state[b] != DATA:
            for q in range(n_col):
                z[b, q] = 0.0
                c[b, q] = 0.0
    if n_has == 0:
        return
    periodic = n_link == m
    # A bin that starts a piece (some link is missing unless periodic).
    start = 0
    if not periodic:
        while True:
            prev = start - 1 if start > 0 else m - 1
            sb = state[start]
            if (sb == DATA or sb == FILLED) and not link[prev]:
                break
            start += 1
    # Pass 2: the walk. Nodes of all pieces in one table (xs, ys, their bins nbin); the
    # angles of a piece are unwrapped from its own first bin (as if each piece were
    # collected on its own: the same numbers bit for bit). Piece pid has the nodes
    # g_first[pid] .. + g_count[pid] - 1.
    xs = np.empty(m + 2 * p + 2)
    ys = np.empty(m + 2 * p + 2)
    nbin = np.empty(m + 2 * p + 2, np.int64)
    g_first = np.empty(m, np.int64)
    g_count = np.empty(m, np.int64)
    n_nodes = 0
    pid = -1
    wraps = 0.0
    piece_wraps = 0.0
    walk_first = 0  # walk position of the current piece's first bin
    node_first = -1  # walk position of its first node
    i = 0
    b = start
    while i < m:
        sb = state[b]
        if sb == DATA or sb == FILLED:
            prev = b - 1 if b > 0 else m - 1
            if periodic and i == 0 or not periodic and not link[prev]:
                pid += 1
                g_first[pid] = n_nodes
                piece_wraps = wraps
                walk_first = i
                node_first = -1
            piece[b] = pid
            if sb == DATA:
                xs[n_nodes] = node_angle[b] + (wraps - piece_wraps)
                ys[n_nodes] = rho[b]
                nbin[n_nodes] = b
                row_lo[b] = nbin[n_nodes - 1] if n_nodes > g_first[pid] else b
                row_hi[b] = b
                if node_first < 0:
                    node_first = i
                n_nodes += 1
            elif n_nodes > g_first[pid]:
                row_lo[b] = nbin[n_nodes - 1]
                row_hi[b] = row_lo[b]
            if not link[b] or i == m - 1:
                # The piece ends here: fix the rows the walk could not know yet.
                g0 = g_first[pid]
                k = n_nodes - g0
                g_count[pid] = k
                if k == 0:
                    # Filled bins only: each constant at its own value.
                    bb = start + walk_first
                    for _ in range(i - walk_first + 1):
                        if bb >= m:
                            bb -= m
                        row_lo[bb] = bb
                        row_hi[bb] = bb
                        a0[bb] = -math.pi + (bb + 0.5) * TWO_PI / m
                        c[bb, 0] = rho[bb]
                        bb += 1
                else:
                    # Filled bins before the first node use its row; after the last
                    # node, the row of the last interval.
                    r_first = nbin[g0]
                    bb = start + walk_first
                    for _ in range(node_first - walk_first):
                        if bb >= m:
                            bb -= m
                        row_lo[bb] = r_first
                        row_hi[bb] = r_first
                        bb += 1
                    r_last = nbin[n_nodes - 1]
                    if k == 1:
                        for q in range(n_col):
                            z[r_last, q] = 0.0
                            c[r_last, q] = 0.0
                        a0[r_last] = node_angle[r_last]
                        c[r_last, 0] = ys[g0]
                    elif not periodic:
                        r_tail = nbin[n_nodes - 2]
                        row_hi[r_last] = r_tail
                        for q in range(n_col):  # the last node owns no interval
                            z[r_last, q] = 0.0
                            c[r_last, q] = 0.0
                        bb = b
                        while bb != r_last:
                            row_lo[bb] = r_tail
                            row_hi[bb] = r_tail
                            bb = bb - 1 if bb > 0 else m - 1
        i += 1
        b += 1
        if b == m:
            b = 0
            wraps += TWO_PI
    # Pass 3: divided differences and stencils.
    if periodic:
        k = n_nodes
        if k < 2:
            return
        # Ghost nodes: p on each side, shifted by one turn.
        for i in range(k - 1, -1, -1):
            xs[i + p] = xs[i]
            ys[i + p] = ys[i]
            nbin[i + p] = nbin[i]
        for g in range(p):
            src = (k - p + g) % k + p
            xs[g] = xs[src] - TWO_PI * (1 + (p - g - 1) // k)
            ys[g] = ys[src]
            nbin[g] = nbin[src]
        for g in range(p + 1):
            src = g % k + p
            xs[p + k + g] = xs[src] + TWO_PI * (1 + g // k)
            ys[p + k + g] = ys[src]
            nbin[p + k + g] = nbin[src]
        hi = k + 2 * p
        dd = np.empty((p + 1, hi + 1))
        _divided_differences(xs, ys, hi + 1, p, dd)
        _eno_intervals(xs, dd, p, k, 0, hi, p, bias, nbin, node_angle, a0, z, c, deg)
        # Bins before the first node use the wrap interval (last node -> first).
        last = -1
        for b in range(m):
            if state[b] == DATA:
                last += 1
                row_lo[b] = nbin[p + (last - 1 if last > 0 else k - 1)]
                row_hi[b] = nbin[p + last]
            else:
                rr = nbin[p + last] if last >= 0 else nbin[p + k - 1]
                row_lo[b] = rr
                row_hi[b] = rr
        return
    dd = np.empty((p + 1, max(n_nodes, 1)))
    _divided_differences(xs, ys, n_nodes, p, dd)
    for q in range(pid + 1):
        k = g_count[q]
        if k >= 2:
            g0 = g_first[q]
            if p == 3:  # the default order as a constant: its level loop unrolls (-10 %)
                _eno_intervals(xs, dd, g0, k - 1, g0, g0 + k - 1, 3, bias, nbin, node_angle, a0, z, c, deg)
            else:
                _eno_intervals(xs, dd, g0, k - 1, g0, g0 + k - 1, p, bias, nbin, node_angle, a0, z, c, deg)


@numba.njit(cache=True)
def _newton_horner(x, zr, cr, dg):
    """Value and first two derivatives at ``x`` of the Newton-form polynomial of degree
    ``dg`` with nodes ``zr`` and coefficients ``cr`` (Horner's scheme, differentiated)."""
    p = cr[dg]
    dp = 0.0
    ddp = 0.0
    for level in range(dg - 1, -1, -1):
        u = x - zr[level]
        ddp = ddp * u + 2.0 * dp
        dp = dp * u + p
        p = p * u + cr[level]
    return p, dp, ddp


@numba.njit(cache=True)
def eval_bins_kernel(bins, theta, rho, state, node_angle, row_lo, row_hi, a0, z, c, deg):
    """``(k,)`` value, first and second derivative at world angles ``theta (k,)``, each
    with the polynomial of bin ``bins[k]`` (Horner's rule on the Newton form).

    Bins without data give their binned value and zero derivatives.
    """
    n = theta.shape[0]
    v = np.empty(n)
    d1 = np.empty(n)
    d2 = np.empty(n)
    for k in range(n):
        b = bins[k]
        sb = state[b]
        if sb == DATA or sb == FILLED:
            t = theta[k]
            r = row_hi[b]
            if sb == DATA and _wrap(t - node_angle[b]) < 0.0:
                r = row_lo[b]
            p, dp, ddp = _newton_horner(_wrap(t - a0[r]), z[r], c[r], deg[r])
            v[k] = p
            d1[k] = dp
            d2[k] = ddp
        else:
            v[k] = rho[b]
            d1[k] = 0.0
            d2[k] = 0.0
    return v, d1, d2


@numba.njit(cache=True)
def bins_of(theta, m):
    """``(k,) int64`` bin of each world angle, and the angles wrapped to ``[-pi, pi)``."""
    d = TWO_PI / m
    n = theta.shape[0]
    bins = np.empty(n, np.int64)
    wrapped = np.empty(n)
    for k in range(n):
        t = _wrap(theta[k])
        b = int((t + math.pi) / d)
        if b >= m:
            b = m - 1
        elif b < 0:
            b = 0
        bins[k] = b
        wrapped[k] = t
    return bins, wrapped


@numba.njit(cache=True)
def eno_eval_kernel(theta, rho, state, node_angle, row_lo, row_hi, a0, z, c, deg):
    """``(k,)`` value, first and second derivative at the world angles ``theta (k,)``.

    Bins without data give their binned value (``M`` for no return, 0 outside the field
    of view) and zero derivatives.
    """
    bins, t = bins_of(theta, rho.shape[0])
    return eval_bins_kernel(bins, t, rho, state, node_angle, row_lo, row_hi, a0, z, c, deg)


@numba.njit(cache=True)
def node_derivatives_kernel(rho, state, node_angle, row_lo, row_hi, a0, z, c, deg):
    """``(m,)`` first and second derivatives at each bin's node (NaN where no node).

    A node is the left end of its own interval (``x = 0`` there) except at the last node
    of a piece, which uses the interval before it.
    """
    m = rho.shape[0]
    d1 = np.full(m, np.nan)
    d2 = np.full(m, np.nan)
    for b in range(m):
        if state[b] != DATA:
            continue
        r = row_hi[b]
        x = 0.0 if r == b else _wrap(node_angle[b] - a0[r])
        _, dp, ddp = _newton_horner(x, z[r], c[r], deg[r])
        d1[b] = dp
        d2[b] = ddp
    return d1, d2


@numba.njit(cache=True)
def outline_kernel(rho, state, node_angle, row_lo, row_hi, a0, z, c, deg):
    """``(2m,)`` ranges at both ends of every bin (each end evaluated in its own bin)."""
    m = rho.shape[0]
    d = TWO_PI / m
    bins = np.empty(2 * m, np.int64)
    theta = np.empty(2 * m)
    for b in range(m):
        lo = -math.pi + b * d
        bins[2 * b] = b
        bins[2 * b + 1] = b
        theta[2 * b] = lo
        theta[2 * b + 1] = lo + d
    v, _, _ = eval_bins_kernel(bins, theta, rho, state, node_angle, row_lo, row_hi, a0, z, c, deg)
    return v


def no_return(state: np.ndarray) -> np.ndarray:
    """``(m,) bool``: the bin is in view with no return."""
    return state == NO_RETURN
