r"""Curvature from local circle fits at a scale set by the sensor's noise (``VisibilityConfig.robust()``).

Why not eq. 28 on the denoised samples: its second derivative of ``rho`` amplifies the
range noise by :math:`1/\delta\theta^2`, and total variation does not help, as the
minimiser is a staircase whose second differences are the noise again, moved to the
steps. On a disc of radius 1 m seen from 3 m with the ``rplidar`` figures (2 mm + 1 % of
range) the paper's TV + ENO path reads the sign of the curvature right at about a third
of the samples (``bench/curvature_noise.py``). The estimator here fits circles to the
originators themselves, in the plane, over an arc whose length the noise decides.

The fit: :mod:`perception.circle_fit` (Taubin's, with its bias). Scale rule (one window length per originator, in originators): a circle (to leading
order a parabola) fitted to ``N`` points spaced ``h = rho dtheta`` apart with normal noise
``sigma`` has curvature variance :math:`720\,\sigma^2 / (N L^4)` with ``L = N h``, so the
window that brings the curvature's standard deviation down to ``s`` (``VisibilityConfig.
curvature_noise_per_m``) is

.. math::

    N = \left(\frac{\sqrt{720}\,\sigma(\rho)}{s\,(\rho\,\delta\theta)^2}\right)^{2/5},
    \qquad \sigma(\rho) = \sigma_0 + \sigma_1 \rho ,

from the sensor's noise model (``noise_sigma_m``, ``noise_sigma_rel``), at least
``curvature_min_nodes`` and at most the piece; ``dtheta`` is the piece's mean spacing of
originators. Two refinements, both shortening the window: (1) at an oblique view the
spacing along the surface grows by ``1 / cos(phi)`` while the normal part of the range
noise shrinks by ``cos(phi)``, so the rule with those gives ``N cos(phi)^(6/5)``; ``phi``
is measured on the window itself (its principal direction against the line of sight, twice,
as a window across a corner first sees the longer face's angle; ``cos`` at least 0.1);
(2) a tight curve needs no more precision than a tenth of its curvature
(:data:`CURVATURE_REL_NOISE`), and a shorter window has less bias where the curvature
varies, so the window is that of ``max(s, 0.1 |kappa|)`` with ``kappa`` of the first
fit. Noise-free, the windows are ``curvature_min_nodes`` long and a circle is fitted
exactly.

Window choice (the ENO idea applied to fits, as the Kuwahara filter does for means): each
originator has its centred window; the originator takes the curvature of whichever of five
windows containing it - centred on itself or on the originators half a window and a whole
half-window to either side - fits best (smallest :math:`\eta\,n/(n-3)` over the mean
squared noise of the window). Next to a corner inside a piece (two faces of a box seen
together) the windows that lie on one face fit to the noise and those across the corner
do not, so a face keeps its zero curvature up to about the corner; windows are shifted,
not shortened, at the ends of a piece, so the ends (the horizons) are as well estimated
as the middle.

Straight within the noise (choice): a circle fitted to a window of a straight face fits
the noise, and its curvature is noise, up to several 1/m where the window is short (a face
seen at a slant). So an originator whose chosen window is fitted by its best straight line
within :data:`CURVATURE_SIGNIFICANCE` (3) standard deviations of the circle's fit reads 0:
``w^2 (msd_line - eta) < 9 * sum(sigma_n^2)`` over the window's ``w`` points, with
``sigma_n`` the noise normal to the surface, the statistic of the one parameter a circle
adds to a line. The horizons keep the fitted curvature (the overshoot past one needs the
best estimate, not a verdict): the test only changes what the surface reads
(``bench/curvature_noise.py --draws 2``: faces of squares and 4 m walls within 0.2 / m
0.977 -> 0.985, 0.986 -> 0.993 more than 10 cm from a corner, the 99th percentile of
``|kappa|`` 2.8 -> 1.0 / m; the discs' figures unchanged; the Fig. 5 runs with the robust
estimators unchanged, run for run). A window across a corner does not fit a line, so the
corner's curvature is kept; it is what is left of the walls' misses.

Bias: on a circle none beyond the :math:`O(\sigma^2/R)` above. Where the curvature varies
along the window (an ellipse) the fit returns about its mean over the window, so the
error grows with the window, i.e. with the noise: on an ellipse of semi-axes 0.8 and 0.4 m
seen from 2 m at the ``rplidar`` figures the curvature at the ends of the major axis
(:math:`a/b^2 = 5/m`) reads low (median relative error along the arc 5 % noise-free,
about 17 % at the ``rplidar`` figures, seen from 2.8 m with 1080 beams). Since the window
is sized for a curvature noise ``s``, the error falls with the noise only down to about
``s`` and then stays there (the windows shorten instead) until they reach
``curvature_min_nodes``: on the discs of the tests, median ``|kappa r - 1|`` about 5 % from
a sixteenth to once the ``rplidar`` noise, 9 % at four times it, 1e-10 noise-free. Across a corner inside a piece the curvature is spread
over about one window (the corner's turning angle over the window length), on the corner
itself. The minimum of the binned ranges (several beams per bin) pulls the points a
fraction of the noise towards the observer, a near-uniform shift that leaves the
curvature almost unchanged.

Cost: one pass of prefix sums of the nine moments a fit needs per piece, then a fit per
grid centre (an eighth of the piece's shortest window apart; the fit before is reused
when a centre's window is the same, as in a piece shorter than its windows) and a choice
among five per originator: linear in the number of bins.

References: those of :mod:`perception.circle_fit`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from perception.binning import DATA, FILLED, TWO_PI, _wrap
from perception.circle_fit import taubin_fit

#: ``sqrt(720)``: the curvature variance of a least-squares parabola through ``N`` points
#: evenly spread over a length ``L`` with noise ``sigma`` is ``720 sigma^2 / (N L^4)``.
PARABOLA_CURVATURE_FACTOR = math.sqrt(720.0)

#: Window centres per shortest window of a piece (see :func:`arc_fit_into`).
_GRID_PER_WINDOW = 8

#: How often the window is re-sized for the incidence angle seen on the last one (a
#: window across a corner sees the longer face's angle first).
_INCIDENCE_PASSES = 2

#: The curvature noise a window may have in proportion to the curvature itself: a tight
#: curve needs no more precision than that, and a shorter window has less bias where the
#: curvature varies.
CURVATURE_REL_NOISE = 0.1

#: How many standard deviations of the noise the circle must fit a window better than its
#: best line by for its curvature to count (:func:`arc_fit_into`); else the window is
#: straight, and the originator reads curvature 0 (the module docstring).
CURVATURE_SIGNIFICANCE = 3.0

#: Longest window the rule returns before a piece's length caps it (originators).
_W_CAP = 1000000

#: Least cosine of the incidence angle the window rule allows for (a view exactly along a
#: surface would otherwise shrink the window to nothing).
_COS_FLOOR = 0.1

#: The nine prefix-summed moments of a window: 1, x, y, xx, xy, yy, zx, zy, zz (z = xx + yy),
#: and the noise variance, per originator.
_N_MOMENTS = 10


@numba.njit(cache=True)
def segment_nodes(state, edge):
    """The continuous pieces and their originators in order around the circle.

    Returns ``(nodes, first, count, ring)``: ``nodes (k,) int64`` the ``DATA`` bins piece
    after piece, each piece's in counter-clockwise order; piece ``q`` owns
    ``nodes[first[q] : first[q] + count[q]]``; ``ring`` is True when every bin holds data
    and there is no edge (one periodic piece). Pieces are the ones ENO uses: maximal runs of
    bins with data (``DATA`` or ``FILLED``) without an edge between neighbours.
    """
    m = state.shape[0]
    nodes = np.empty(m, np.int64)
    first = np.empty(m + 1, np.int64)
    count = np.zeros(m + 1, np.int64)
    n_has = 0
    n_edge = 0
    for b in range(m):
        if state[b] == DATA or state[b] == FILLED:
            n_has += 1
        if edge[b]:
            n_edge += 1
    if n_has == 0:
        return nodes[:0], first[:0], count[:0], False
    ring = n_has == m and n_edge == 0
    start = 0
    if not ring:
        for s in range(m):
            prev = s - 1 if s > 0 else m - 1
            hs = state[s] == DATA or state[s] == FILLED
            hp = state[prev] == DATA or state[prev] == FILLED
            if hs and (not hp or edge[prev]):
                start = s
                break
    n_nodes = 0
    q = -1
    b = start
    for i in range(m):
        prev = b - 1 if b > 0 else m - 1
        hb = state[b] == DATA or state[b] == FILLED
        if hb:
            hp = state[prev] == DATA or state[prev] == FILLED
            if q < 0 or (not ring and (not hp or edge[prev])):
                q += 1
                first[q] = n_nodes
            if state[b] == DATA:
                nodes[n_nodes] = b
                n_nodes += 1
                count[q] += 1
        b = b + 1 if b + 1 < m else 0
    return nodes[:n_nodes], first[: q + 1], count[: q + 1], ring


@numba.njit(cache=True)
def window_nodes(rho, spacing, sigma0, sigma_rel, kappa_sigma, n_min, n_max):
    """Window length (originators) of the scale rule at range ``rho`` (m) for originators
    ``spacing`` rad apart, between ``n_min`` and ``n_max`` (see the module)."""
    sig = sigma0 + sigma_rel * rho
    h = rho * spacing
    if not (sig > 0.0):
        return n_min if n_min < n_max else n_max
    den = kappa_sigma * h * h
    if not (den > 0.0):
        return n_max  # no spacing to speak of (a degenerate scan): the whole piece
    x = (PARABOLA_CURVATURE_FACTOR * sig / den) ** 0.4
    n = int(math.ceil(x)) if x < 1e9 else 1000000000
    if n < n_min:
        n = n_min
    if n > n_max:
        n = n_max
    return n


#: Largest angular step (rad) between neighbouring originators that :func:`_turn` takes by
#: its series (truncation below 1e-15), and how many steps it takes before it starts again
#: from the cosine and sine themselves.
_TURN_STEP_MAX = 0.05
_TURN_RESTART = 32


@numba.njit(cache=True)
def _turn(ca, sa, a_prev, a, i):
    """``(cos a, sin a)`` from ``(cos a_prev, sin a_prev) = (ca, sa)``: neighbouring
    originators are a bin or so apart, and turning by the small step ``d = a - a_prev``
    with its sine and cosine series (to ``d^7``) costs a fraction of two library calls.
    Every :data:`_TURN_RESTART`-th originator, the first (``i = 0``) and any after a
    larger step are computed directly, so that round-off never accumulates."""
    d = a - a_prev
    if d >= math.pi:
        d -= TWO_PI
    elif d < -math.pi:
        d += TWO_PI
    if i % _TURN_RESTART == 0 or not (abs(d) <= _TURN_STEP_MAX):
        return math.cos(a), math.sin(a)
    d2 = d * d
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))))
    return ca * cd - sa * sd, sa * cd + ca * sd


@numba.njit(cache=True)
def _moment_prefix(xs, ys, var, n_total, out):
    """Prefix sums ``out (n_total + 1, 10)`` of the moments of the points ``xs, ys`` and
    their noise variances ``var``, the points relative to the first one."""
    x0 = xs[0]
    y0 = ys[0]
    for q in range(_N_MOMENTS):
        out[0, q] = 0.0
    for i in range(n_total):
        x = xs[i] - x0
        y = ys[i] - y0
        z = x * x + y * y
        out[i + 1, 0] = out[i, 0] + 1.0
        out[i + 1, 1] = out[i, 1] + x
        out[i + 1, 2] = out[i, 2] + y
        out[i + 1, 3] = out[i, 3] + x * x
        out[i + 1, 4] = out[i, 4] + x * y
        out[i + 1, 5] = out[i, 5] + y * y
        out[i + 1, 6] = out[i, 6] + z * x
        out[i + 1, 7] = out[i, 7] + z * y
        out[i + 1, 8] = out[i, 8] + z * z
        out[i + 1, 9] = out[i, 9] + var[i]


@numba.njit(cache=True)
def _clip_nodes(x, n_min, n_max):
    """``ceil(x)`` clipped to ``[n_min, n_max]``."""
    w = int(math.ceil(x)) if x < n_max else n_max
    if w < n_min:
        w = n_min
    return w if w < n_max else n_max


@numba.njit(cache=True)
def _window_start(c, w, n, ring):
    """First originator of the ``w``-long window centred on ``c`` in a piece of ``n``:
    shifted to stay inside an open piece, wrapped on a ring."""
    lo = c - w // 2
    if ring:
        return lo + n if lo < 0 else lo
    if lo < 0:
        return 0
    if lo + w > n:
        return n - w
    return lo


@numba.njit(cache=True)
def _window_moments(pre, lo, w):
    """``(mx, my, mxx, mxy, myy, lam)`` of the ``w`` points from ``lo`` (prefix sums
    ``pre``): their centroid, covariances and the larger eigenvalue ``lam`` of those, the
    variance along their principal direction."""
    hi = lo + w
    inv = 1.0 / w
    mx = (pre[hi, 1] - pre[lo, 1]) * inv
    my = (pre[hi, 2] - pre[lo, 2]) * inv
    mxx = (pre[hi, 3] - pre[lo, 3]) * inv - mx * mx
    mxy = (pre[hi, 4] - pre[lo, 4]) * inv - mx * my
    myy = (pre[hi, 5] - pre[lo, 5]) * inv - my * my
    half = 0.5 * (mxx - myy)
    lam = 0.5 * (mxx + myy) + math.sqrt(half * half + mxy * mxy)
    return mx, my, mxx, mxy, myy, lam


@numba.njit(cache=True)
def _line_msd(pre, lo, w):
    """Mean squared distance of the ``w`` points from ``lo`` to their best straight line
    (prefix sums ``pre``), m^2: the smaller eigenvalue of their covariance."""
    mx, my, mxx, mxy, myy, lam = _window_moments(pre, lo, w)
    small = mxx + myy - lam
    return small if small > 0.0 else 0.0


@numba.njit(cache=True)
def _incidence_cos2(pre, lo, w, ox, oy):
    """``cos^2`` of the incidence angle of the view from ``(ox, oy)`` onto the centroid of
    the ``w`` points from ``lo``, on their principal direction (prefix sums ``pre``), at
    least ``_COS_FLOOR^2``."""
    mx, my, mxx, mxy, myy, lam = _window_moments(pre, lo, w)
    # The principal direction: (lam - myy, mxy), or (mxy, lam - mxx), the longer.
    tx, ty = lam - myy, mxy
    ux, uy = mxy, lam - mxx
    if ux * ux + uy * uy > tx * tx + ty * ty:
        tx, ty = ux, uy
    vx = mx - ox
    vy = my - oy
    tt = tx * tx + ty * ty
    vv = vx * vx + vy * vy
    den = tt * vv
    if not (den > 0.0):
        return 1.0
    tv = tx * vx + ty * vy
    cos2 = 1.0 - tv * tv / den
    floor = _COS_FLOOR * _COS_FLOOR
    return cos2 if cos2 > floor else floor


@numba.njit(cache=True)
def _memo_fit(pre, lo, w, ox, oy, memo_i, memo_f):
    """:func:`_window_fit` of the ``w`` points from ``lo``, or the last one's result when it
    was of the same window (``memo_i (2,) int64``: its ``lo, w``; ``memo_f (2,)``: its
    ``kappa, eta``). Neighbouring grid centres of a piece shorter than its windows all
    fit the whole piece."""
    if memo_i[0] == lo and memo_i[1] == w:
        return memo_f[0], memo_f[1]
    k, eta = _window_fit(pre, lo, lo + w, ox, oy)
    memo_i[0] = lo
    memo_i[1] = w
    memo_f[0] = k
    memo_f[1] = eta
    return k, eta


@numba.njit(cache=True)
def _fit_score(eta, w, noise):
    """``eta w / (w - 3)``, the fit's mean squared residual per degree of freedom, over the
    window's mean noise variance normal to the surface (``noise / w``; ``noise`` its sum):
    about 1 where a circle fits to the noise. Without noise, ``eta w / (w - 3)`` itself."""
    dof = w - 3 if w > 3 else 1
    return eta * (w * w) / (dof * noise) if noise > 0.0 else eta * w / dof


@numba.njit(cache=True)
def _window_fit(pre, lo, hi, ox, oy):
    """``(kappa, eta)`` of the points ``lo .. hi - 1`` from the prefix sums ``pre``."""
    n = hi - lo
    return taubin_fit(n, pre[hi, 1] - pre[lo, 1], pre[hi, 2] - pre[lo, 2], pre[hi, 3] - pre[lo, 3],
                      pre[hi, 4] - pre[lo, 4], pre[hi, 5] - pre[lo, 5], pre[hi, 6] - pre[lo, 6],
                      pre[hi, 7] - pre[lo, 7], pre[hi, 8] - pre[lo, 8], ox, oy)


@numba.njit(cache=True)
def arc_fit_into(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min, out, straight):
    """Curvature (1/m, convex positive) at every originator by the window-chosen circle
    fits of the module; ``out (m,)`` gets NaN where the bin has no originator and 0 on
    pieces of fewer than three originators. ``straight (m,) bool`` gets True where the
    originator's window is straight within the noise: its best line leaves a squared
    residual less than ``CURVATURE_SIGNIFICANCE^2`` noise variances above the circle's
    (the fit's curvature there is no evidence of a curve; ``out`` keeps it).

    ``rho (m,)`` are the binned ranges (m, the raw minima: the fits do their own
    smoothing), ``node_angle (m,)`` the originators' world angles (rad), ``edge (m,)`` the
    edges between bins; the points are taken relative to the observer. ``sigma0`` (m) and
    ``sigma_rel`` the noise model, ``kappa_sigma`` (1/m) the curvature noise the windows
    are sized for, ``n_min`` the shortest window.
    """
    m = rho.shape[0]
    for b in range(m):
        out[b] = np.nan
        straight[b] = False
    nodes, first, count, ring = segment_nodes(state, edge)
    if nodes.shape[0] == 0:
        return
    # Per-piece scratch, sized for the longest piece (twice over for the ring).
    n_big = 0
    for q in range(first.shape[0]):
        if count[q] > n_big:
            n_big = count[q]
    cap = 2 * n_big if ring else n_big
    xs = np.empty(cap)
    ys = np.empty(cap)
    var = np.empty(cap)
    pre = np.empty((cap + 1, _N_MOMENTS))
    kap = np.empty(n_big)
    flat = np.empty(n_big, np.bool_)
    score = np.empty(n_big)
    lo_of = np.empty(n_big, np.int64)
    w_of = np.empty(n_big, np.int64)
    cen = np.empty(n_big, np.int64)
    near = np.empty(n_big, np.int64)
    memo_i = np.empty(2, np.int64)
    memo_f = np.empty(2)
    for q in range(first.shape[0]):
        n = count[q]
        g0 = first[q]
        if n == 0:
            continue
        if n < 3:
            for i in range(n):
                out[nodes[g0 + i]] = 0.0
            continue
        # Mean spacing of the originators (rad): a ring spans one turn.
        if ring:
            spacing = TWO_PI / n
        else:
            span = 0.0
            for i in range(1, n):
                d = _wrap(node_angle[nodes[g0 + i]] - node_angle[nodes[g0 + i - 1]])
                span += d if d > 0.0 else d + TWO_PI
            spacing = span / (n - 1)
        n_tot = 2 * n if ring else n
        ca = 1.0
        sa = 0.0
        a_prev = 0.0
        for i in range(n_tot):
            b = nodes[g0 + (i if i < n else i - n)]
            r = rho[b]
            a = node_angle[b]
            ca, sa = _turn(ca, sa, a_prev, a, i)
            a_prev = a
            xs[i] = r * ca
            ys[i] = r * sa
            s = sigma0 + sigma_rel * r
            var[i] = s * s
        _moment_prefix(xs, ys, var, n_tot, pre)
        qx = -xs[0]  # the observer in the frame of the prefix sums
        qy = -ys[0]
        memo_i[0] = -1  # no fit of this piece yet
        memo_i[1] = -1
        cos_lo = -1  # nor an incidence angle: its window and value
        cos_w = -1
        cos_last = 1.0
        # Windows on a grid of centres every `stride` originators (every one on a ring),
        # plus one centred on the last originator; a window is centred on its centre,
        # shifted (not cut) to stay inside the piece. The windows shrink with the range
        # (the rule's sigma / rho^2 falls as rho grows), so the farthest originator has
        # the shortest, and an eighth of it is the stride: neighbouring windows overlap
        # by seven eighths at least, and fitting each originator's own would repeat them.
        r_far = 0.0
        for i in range(n):
            if rho[nodes[g0 + i]] > r_far:
                r_far = rho[nodes[g0 + i]]
        w_least = window_nodes(r_far, spacing, sigma0, sigma_rel, kappa_sigma, n_min, n)
        stride = 1 if ring else max(1, w_least // _GRID_PER_WINDOW)
        n_grid = (n - 1) // stride + 1
        if not ring and (n_grid - 1) * stride != n - 1:
            n_grid += 1
        for k in range(n_grid):
            c = k * stride if k * stride < n else n - 1
            cen[k] = c
            # The rule's window at normal incidence, then shortened for the incidence
            # angle seen on it: N scales with cos(phi)^(6/5) (the module's rule with the
            # spacing along the surface h / cos(phi) and the normal noise sigma cos(phi)).
            r_c = rho[nodes[g0 + c]]
            w_normal = window_nodes(r_c, spacing, sigma0, sigma_rel, kappa_sigma, n_min, _W_CAP)
            w = w_normal if w_normal < n else n
            cos2 = 1.0
            for _ in range(_INCIDENCE_PASSES):
                if w_normal <= n_min:
                    break
                lo = _window_start(c, w, n, ring)
                if lo != cos_lo or w != cos_w:  # else the last pass's window, and its angle
                    cos_lo, cos_w = lo, w
                    cos_last = _incidence_cos2(pre, lo, w, qx, qy)
                cos2 = cos_last
                w_next = _clip_nodes(w_normal * cos2**0.6, n_min, n)
                if w_next == w:
                    break  # the same window again: a further pass changes nothing
                w = w_next
            lo = _window_start(c, w, n, ring)
            k_w, eta = _memo_fit(pre, lo, w, qx, qy, memo_i, memo_f)
            # A tight curve may have noise in proportion: the window for the larger of
            # kappa_sigma and CURVATURE_REL_NOISE |kappa| (with the first fit's kappa).
            rel = CURVATURE_REL_NOISE * abs(k_w)
            if rel > kappa_sigma and w > n_min:
                w_rel = _clip_nodes(window_nodes(r_c, spacing, sigma0, sigma_rel, rel, n_min, _W_CAP) * cos2**0.6,
                                    n_min, n)
                if w_rel < w:
                    w = w_rel
                    lo = _window_start(c, w, n, ring)
                    k_w, eta = _memo_fit(pre, lo, w, qx, qy, memo_i, memo_f)
            noise = (pre[lo + w, 9] - pre[lo, 9]) * cos2
            sc = _fit_score(eta, w, noise)
            lo_of[k] = lo
            w_of[k] = w
            kap[k] = k_w
            flat[k] = noise > 0.0 and w * w * (_line_msd(pre, lo, w) - eta) < CURVATURE_SIGNIFICANCE**2 * noise
            score[k] = sc
        # The grid centre nearest to each originator (one sweep, no divisions).
        g = 0
        for i in range(n):
            while g + 1 < n_grid and cen[g + 1] - i < i - cen[g]:
                g += 1
            near[i] = g
        # Each originator takes the best-fitting of the windows centred nearest to it and
        # to the points half a window and a quarter of a window to either side of it,
        # among those that contain it.
        for i in range(n):
            h = w_of[near[i]] >> 1
            best = -1
            best_score = np.inf
            for step in range(5):
                off = 0 if step == 0 else (h if step < 3 else h >> 1)
                p = i - off if step % 2 == 1 else i + off
                if ring:
                    if p < 0:
                        p += n
                    elif p >= n:
                        p -= n
                elif p < 0:
                    p = 0
                elif p >= n:
                    p = n - 1
                j = near[p]
                rel = i - lo_of[j]
                if ring and rel < 0:
                    rel += n
                if rel < 0 or rel >= w_of[j]:
                    continue
                if best < 0 or score[j] < best_score:
                    best_score = score[j]
                    best = j
            out[nodes[g0 + i]] = kap[best] if best >= 0 else 0.0
            straight[nodes[g0 + i]] = best >= 0 and flat[best]


@numba.njit(cache=True)
def arc_fit_kernel(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min):
    """:func:`arc_fit_into` into new arrays: ``(kappa (m,), straight (m,) bool)``."""
    out = np.empty(rho.shape[0])
    straight = np.empty(rho.shape[0], np.bool_)
    arc_fit_into(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min, out, straight)
    return out, straight
