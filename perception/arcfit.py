r"""Curvature from local circle fits at a scale set by the sensor's noise (the default).

Why not eq. 28 on the denoised samples: its second derivative of ``rho`` amplifies the
range noise by :math:`1/\delta\theta^2`, and total variation does not help, as the
minimiser is a staircase whose second differences are the noise again, moved to the
steps. On a disc of radius 1 m seen from 3 m with the ``rplidar`` figures (2 mm + 1 % of
range) the paper's TV + ENO path reads the sign of the curvature right at about a third
of the samples (``bench/curvature_noise.py``). The estimator here fits circles to the
originators themselves, in the plane, over an arc whose length the noise decides.

The fit (Taubin 1991, solved as in Chernov 2010): the circle
:math:`A(x^2 + y^2) + Bx + Cy + D = 0` minimising the mean squared algebraic distance
over the mean squared gradient of the left-hand side,

.. math::

    \min_{A,B,C,D}\; \frac{\sum_k P(p_k)^2}{\sum_k |\nabla P(p_k)|^2},\qquad
    P(p) = A|p|^2 + B p_x + C p_y + D ,

an approximation of the geometric (orthogonal) fit that stays finite on straight data
(``A -> 0``: a line, curvature 0) and whose radius is unbiased to first order in the noise
(its bias is :math:`O(\sigma^2 / R)`, Al-Sharadqah & Chernov 2009: below 0.1 % of the radius
at the ``rplidar`` figures on the discs of the tests). On centred data its smallest
generalised eigenvalue :math:`\eta` is the smallest root of a cubic in the window's
moments, found by Newton's iteration from 0; :math:`\eta` approximates the mean squared
distance of the window's points from the circle, which the window choice below uses. The
curvature is :math:`|\kappa| = 2|A| / \sqrt{B^2 + C^2 - 4AD}`, positive when the observer
lies outside the fitted circle (a convex occluder: the sign convention of
:mod:`perception.curvature`), negative inside (a room seen from within), zero on a line.

Scale rule (one window length per originator, in originators): a circle (to leading
order a parabola) fitted to ``N`` points spaced ``h = rho dtheta`` apart with normal noise
``sigma`` has curvature variance :math:`720\,\sigma^2 / (N L^4)` with ``L = N h``, so the
window that brings the curvature's standard deviation down to ``s`` (``VisibilityConfig.
curvature_noise_per_m``) is

.. math::

    N = \left(\frac{\sqrt{720}\,\sigma(\rho)}{s\,(\rho\,\delta\theta)^2}\right)^{2/5},
    \qquad \sigma(\rho) = \sigma_0 + \sigma_1 \rho ,

from the sensor's noise model (``noise_sigma_m``, ``noise_sigma_rel``), at least
``curvature_min_nodes`` and at most the piece; ``dtheta`` is the piece's mean spacing of
originators. The rule ignores the incidence angle, which only helps: at an oblique view
the spacing along the surface grows by ``1 / cos(phi)`` while the normal part of the range
noise shrinks by ``cos(phi)``. Noise-free, the windows are ``curvature_min_nodes`` long
and a circle is fitted exactly.

Window choice (the ENO idea applied to fits, as the Kuwahara filter does for means): each
originator has its centred window; the originator takes the curvature of whichever of five
windows containing it - centred on itself or on the originators half a window and a whole
half-window to either side - fits best (smallest :math:`\eta\,n/(n-3)` over the mean
squared noise of the window). Next to a corner inside a piece (two faces of a box seen
together) the windows that lie on one face fit to the noise and those across the corner
do not, so a face keeps its zero curvature up to about the corner; windows are shifted,
never shortened, at the ends of a piece, so the ends (the horizons) are as well estimated
as the middle.

Bias: on a circle none beyond the :math:`O(\sigma^2/R)` above. Where the curvature varies
along the window (an ellipse) the fit returns about its mean over the window, so the
error grows with the window, i.e. with the noise: on an ellipse of semi-axes 0.8 and 0.4 m
seen from 2 m at the ``rplidar`` figures the curvature at the ends of the major axis
(:math:`a/b^2 = 5/m`) reads low. Across a corner inside a piece the curvature is spread
over about one window (the corner's turning angle over the window length), on the corner
itself. The minimum of the binned ranges (several beams per bin) pulls the points a
fraction of the noise towards the observer, a near-uniform shift that leaves the
curvature almost unchanged.

Cost: one pass of prefix sums of the nine moments a fit needs per piece, then one fit per
originator and a choice among five: linear in the number of bins.

References
----------
.. [1] G. Taubin, "Estimation of planar curves, surfaces and nonplanar space curves defined
   by implicit equations, with applications to edge and range image segmentation", IEEE
   Trans. PAMI 13 (1991) 1115-1138.
.. [2] N. Chernov, *Circular and Linear Regression: Fitting Circles and Lines by Least
   Squares*, CRC Press, 2010, ch. 5.
.. [3] A. Al-Sharadqah, N. Chernov, "Error analysis for circle fitting algorithms",
   Electron. J. Statist. 3 (2009) 886-911.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from perception.binning import DATA, FILLED, TWO_PI, _wrap

#: ``sqrt(720)``: the curvature variance of a least-squares parabola through ``N`` points
#: evenly spread over a length ``L`` with noise ``sigma`` is ``720 sigma^2 / (N L^4)``.
PARABOLA_CURVATURE_FACTOR = math.sqrt(720.0)

#: Newton steps of the Taubin cubic at most (it converges in 3-6 from 0 on scan data).
_NEWTON_STEPS = 30

#: Window centres per shortest window of a piece (see :func:`arc_fit_into`).
_GRID_PER_WINDOW = 8

#: How often the window is re-sized for the incidence angle seen on the last one (a
#: window across a corner sees the longer face's angle first).
_INCIDENCE_PASSES = 2

#: The curvature noise a window may have in proportion to the curvature itself: a tight
#: curve needs no more precision than that, and a shorter window has less bias where the
#: curvature varies.
CURVATURE_REL_NOISE = 0.1

#: Longest window the rule returns before a piece's length caps it (originators).
_W_CAP = 1000000

#: Least cosine of the incidence angle the window rule allows for (a view exactly along a
#: surface would otherwise shrink the window to nothing).
_COS_FLOOR = 0.1

#: The nine prefix-summed moments of a window: 1, x, y, xx, xy, yy, zx, zy, zz (z = xx + yy),
#: and the noise variance, per originator.
_N_MOMENTS = 10


@numba.njit(cache=True, inline="always")
def taubin_core(n, sx, sy, sxx, sxy, syy, szx, szy, szz):
    """The Taubin circle of ``n`` points from their sums, in the frame of their centroid.

    ``sx .. szz`` are the sums over the points of ``x, y, x^2, xy, y^2, z x, z y, z^2``
    with ``z = x^2 + y^2`` (metres to the powers). Returns ``(mx, my, mz, det, nx, ny,
    eta)``: the centroid ``(mx, my)``, the mean squared distance ``mz`` from it, and the
    circle ``A |p|^2 + B p_x + C p_y + D = 0`` of the centred points ``p`` as ``A = det``,
    ``B = -nx``, ``C = -ny``, ``D = -det mz`` (a line when ``det = 0``); ``eta`` (m^2) is
    the smallest root of the fit's cubic, about the mean squared distance of the points
    from the circle. ``mz <= 0`` (all points alike) leaves the circle undefined.
    """
    inv = 1.0 / n
    mx = sx * inv
    my = sy * inv
    exx = sxx * inv
    exy = sxy * inv
    eyy = syy * inv
    ez = exx + eyy
    exz = szx * inv
    eyz = szy * inv
    mxx = exx - mx * mx
    myy = eyy - my * my
    mxy = exy - mx * my
    a = mx * mx + my * my
    mz = mxx + myy
    mxz = exz - mx * ez - 2.0 * mx * mxx - 2.0 * my * mxy
    myz = eyz - my * ez - 2.0 * mx * mxy - 2.0 * my * myy
    mzz = (szz * inv + 4.0 * mx * mx * exx + 4.0 * my * my * eyy + 8.0 * mx * my * exy
           - 4.0 * mx * exz - 4.0 * my * eyz + 2.0 * a * (ez - 2.0 * a) + a * a)
    cov = mxx * myy - mxy * mxy
    var_z = mzz - mz * mz
    a3 = 4.0 * mz
    a2 = -3.0 * mz * mz - mzz
    a1 = var_z * mz + 4.0 * cov * mz - mxz * mxz - myz * myz
    a0 = mxz * (mxz * myy - myz * mxy) + myz * (myz * mxx - mxz * mxy) - var_z * cov
    # Newton from 0 rises monotonically to the smallest root (Chernov 2010, 5.10): stop
    # when a step no longer moves it up by more than round-off.
    eta = 0.0
    a22 = 2.0 * a2
    a33 = 3.0 * a3
    for _ in range(_NEWTON_STEPS):
        slope = a1 + eta * (a22 + a33 * eta)
        val = a0 + eta * (a1 + eta * (a2 + eta * a3))
        if not (slope != 0.0):
            break  # coincident points: nothing to fit
        nxt = eta - val / slope
        if not (nxt > eta * (1.0 + 1e-12)):
            if nxt > eta:
                eta = nxt
            break
        eta = nxt
    det = eta * eta - eta * mz + cov
    nx = mxz * (myy - eta) - myz * mxy
    ny = myz * (mxx - eta) - mxz * mxy
    return mx, my, mz, det, nx, ny, eta


@numba.njit(cache=True, inline="always")
def circle_curvature(mx, my, mz, det, nx, ny, ox, oy):
    """Signed curvature (1/m) of the circle of :func:`taubin_core` seen from ``(ox, oy)``
    (same frame as the points): positive when the observer lies outside it, 0 for a line
    or an undefined circle."""
    den = math.sqrt(nx * nx + ny * ny + 4.0 * det * det * mz)
    if not (mz > 0.0) or not (den > 0.0) or not np.isfinite(den):
        return 0.0
    # The circle's left-hand side at the observer (centred frame) times det: its sign
    # against det's says on which side of the circle the observer is.
    px = ox - mx
    py = oy - my
    f = det * (px * px + py * py - mz) - nx * px - ny * py
    k = 2.0 * abs(det) / den
    return k if f * det > 0.0 else -k


@numba.njit(cache=True, inline="always")
def circle_distance(mx, my, mz, det, nx, ny, x, y):
    """Distance (m, to first order: exact on a line) of the point ``(x, y)`` from the
    circle of :func:`taubin_core`; ``inf`` when the circle is undefined."""
    px = x - mx
    py = y - my
    val = det * (px * px + py * py - mz) - nx * px - ny * py
    gx = 2.0 * det * px - nx
    gy = 2.0 * det * py - ny
    g = math.sqrt(gx * gx + gy * gy)
    if not (mz > 0.0) or not (g > 0.0):
        return np.inf
    return abs(val) / g


@numba.njit(cache=True, inline="always")
def taubin_fit(n, sx, sy, sxx, sxy, syy, szx, szy, szz, ox, oy):
    """Taubin circle fit of ``n`` points from their sums (see :func:`taubin_core`);
    returns ``(kappa, eta)``: the signed curvature seen from ``(ox, oy)`` (1/m, 0 for a
    line or fewer than three points) and the fit's ``eta`` (m^2, ``inf`` for fewer than
    three points)."""
    if n < 3:
        return 0.0, np.inf
    mx, my, mz, det, nx, ny, eta = taubin_core(n, sx, sy, sxx, sxy, syy, szx, szy, szz)
    return circle_curvature(mx, my, mz, det, nx, ny, ox, oy), eta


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


@numba.njit(cache=True, inline="always")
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


@numba.njit(cache=True, inline="always")
def _clip_nodes(x, n_min, n_max):
    """``ceil(x)`` clipped to ``[n_min, n_max]``."""
    w = int(math.ceil(x)) if x < n_max else n_max
    if w < n_min:
        w = n_min
    return w if w < n_max else n_max


@numba.njit(cache=True, inline="always")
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


@numba.njit(cache=True, inline="always")
def _incidence_cos2(pre, lo, w, ox, oy):
    """``cos^2`` of the incidence angle of the view from ``(ox, oy)`` onto the centroid of
    the ``w`` points from ``lo``, on their principal direction (prefix sums ``pre``), at
    least ``_COS_FLOOR^2``."""
    hi = lo + w
    inv = 1.0 / w
    mx = (pre[hi, 1] - pre[lo, 1]) * inv
    my = (pre[hi, 2] - pre[lo, 2]) * inv
    mxx = (pre[hi, 3] - pre[lo, 3]) * inv - mx * mx
    mxy = (pre[hi, 4] - pre[lo, 4]) * inv - mx * my
    myy = (pre[hi, 5] - pre[lo, 5]) * inv - my * my
    half = 0.5 * (mxx - myy)
    lam = 0.5 * (mxx + myy) + math.sqrt(half * half + mxy * mxy)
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


@numba.njit(cache=True, inline="always")
def _window_fit(pre, lo, hi, ox, oy):
    """``(kappa, eta)`` of the points ``lo .. hi - 1`` from the prefix sums ``pre``."""
    n = hi - lo
    return taubin_fit(n, pre[hi, 1] - pre[lo, 1], pre[hi, 2] - pre[lo, 2], pre[hi, 3] - pre[lo, 3],
                      pre[hi, 4] - pre[lo, 4], pre[hi, 5] - pre[lo, 5], pre[hi, 6] - pre[lo, 6],
                      pre[hi, 7] - pre[lo, 7], pre[hi, 8] - pre[lo, 8], ox, oy)


@numba.njit(cache=True)
def arc_fit_into(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min, out):
    """Curvature (1/m, convex positive) at every originator by the window-chosen circle
    fits of the module; ``out (m,)`` gets NaN where the bin has no originator and 0 on
    pieces of fewer than three originators.

    ``rho (m,)`` are the binned ranges (m, the raw minima: the fits do their own
    smoothing), ``node_angle (m,)`` the originators' world angles (rad), ``edge (m,)`` the
    edges between bins; the points are taken relative to the observer. ``sigma0`` (m) and
    ``sigma_rel`` the noise model, ``kappa_sigma`` (1/m) the curvature noise the windows
    are sized for, ``n_min`` the shortest window.
    """
    m = rho.shape[0]
    for b in range(m):
        out[b] = np.nan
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
    score = np.empty(n_big)
    lo_of = np.empty(n_big, np.int64)
    w_of = np.empty(n_big, np.int64)
    cen = np.empty(n_big, np.int64)
    near = np.empty(n_big, np.int64)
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
                cos2 = _incidence_cos2(pre, _window_start(c, w, n, ring), w, qx, qy)
                w = _clip_nodes(w_normal * cos2**0.6, n_min, n)
            lo = _window_start(c, w, n, ring)
            k_w, eta = _window_fit(pre, lo, lo + w, qx, qy)
            # A tight curve may have noise in proportion: the window for the larger of
            # kappa_sigma and CURVATURE_REL_NOISE |kappa| (with the first fit's kappa).
            rel = CURVATURE_REL_NOISE * abs(k_w)
            if rel > kappa_sigma and w > n_min:
                w_rel = _clip_nodes(window_nodes(r_c, spacing, sigma0, sigma_rel, rel, n_min, _W_CAP) * cos2**0.6,
                                    n_min, n)
                if w_rel < w:
                    w = w_rel
                    lo = _window_start(c, w, n, ring)
                    k_w, eta = _window_fit(pre, lo, lo + w, qx, qy)
            lo_of[k] = lo
            w_of[k] = w
            kap[k] = k_w
            # eta w / (w - 3): the mean squared residual per degree of freedom, over the
            # window's mean noise variance normal to the surface (eta itself without
            # noise).
            noise = (pre[lo + w, 9] - pre[lo, 9]) * cos2
            dof = w - 3 if w > 3 else 1
            score[k] = eta * (w * w) / (dof * noise) if noise > 0.0 else eta * w / dof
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


@numba.njit(cache=True)
def arc_fit_kernel(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min):
    """:func:`arc_fit_into` into a new ``(m,)`` array."""
    out = np.empty(rho.shape[0])
    arc_fit_into(rho, state, node_angle, edge, sigma0, sigma_rel, kappa_sigma, n_min, out)
    return out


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
    for _ in range(m):
        sb = state[b]
        if not (sb == DATA or sb == FILLED):
            break
        last = b
        if sb == DATA:
            if n >= limit:
                break
            out[n] = b
            n += 1
        # The edge between b and the next bin of the walk ends the piece.
        nb = b + step
        if nb >= m:
            nb = 0
        elif nb < 0:
            nb = m - 1
        if edge[b if step > 0 else nb]:
            break
        b = nb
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
    from the rest of it by an edge of eq. 4 (the slope ``rho_theta`` grows without bound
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
        # (1) the short piece's other end: an edge with data beyond it.
        nxt = last + step
        if nxt >= m:
            nxt = 0
        elif nxt < 0:
            nxt = m - 1
        if not (state[nxt] == DATA or state[nxt] == FILLED):
            continue
        if not edge[last if step > 0 else nxt]:
            continue
        n_q, _ = _walk_piece(state, edge, nxt, step, min(w, m) - n_p, buf[n_p:])
        if n_q < 3:
            continue
        # (2) the short piece is the far side of that edge.
        if not (rho[buf[n_p - 1]] > rho[buf[n_p]]):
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
