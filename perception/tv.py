r"""Exact 1-D total-variation denoising (Rudin-Osher-Fatemi) by a direct algorithm.

For a signal :math:`y \in \mathbb{R}^n` and a weight :math:`\lambda \ge 0` the ROF problem is

.. math::

    \hat x = \arg\min_x \; \tfrac12 \sum_k (x_k - y_k)^2 + \lambda \sum_k |x_{k+1} - x_k| ,

with the sum of jumps over ``k = 0..n-2`` (open chain) or over ``k = 0..n-1`` with
:math:`x_n \equiv x_0` (periodic). The open chain is solved exactly in ``O(n)`` time by
dynamic programming over the chain (Johnson [3]): sweep forward keeping the derivative
of the cost-to-come as a piecewise-linear function, record at each sample the interval
where the optimum may sit given its successor, and read the solution off backwards.

Forward: let :math:`F_k(b)` be the least cost of samples ``0..k-1`` with :math:`x_k = b`
(jump to ``b`` included, data term at ``k`` not). With :math:`G_k = F_k + \tfrac12 (b -
y_k)^2`, :math:`F_{k+1}` is the infimal convolution of :math:`G_k` with :math:`\lambda|
\cdot|`, so :math:`F'_{k+1} = \operatorname{clip}(G'_k, -\lambda, \lambda)`. The
derivative :math:`G'_k` is continuous, piecewise linear and strictly increasing; store
its knots in a deque, each with the change of slope and intercept it carries. The roots
:math:`b^-_k, b^+_k` of :math:`G'_k = \mp\lambda` are found by popping knots from the
two ends (each knot is pushed once and popped at most once: linear time in all), and
become the two new end knots. Backward: :math:`\hat x_{n-1}` is the root of
:math:`G'_{n-1} = 0` and :math:`\hat x_k = \operatorname{clip}(\hat x_{k+1}, b^-_k,
b^+_k)`.

Why this solver and not Condat's direct algorithm [2]: both are exact, and on noisy
scans they cost the same (about 8 ns a sample), but Condat's restarts make it
superlinear on slowly varying signals - a wall seen obliquely with little noise, 1080
samples: 36 microseconds against 9; 4320 samples: 190 against 33 - while this one is
linear whatever the signal. (Those figures were measured on the earlier form of this
sweep; in a later run, side by side, the earlier form took 9.5 and 59 microseconds
there and the present one 6.7 and 33. On new signals, the reference scans' 1080 beams,
the two took the same again, 17.7 microseconds: Condat's branches too follow the noise,
and with its restarts it steps 2.1 times per sample.)

Speed (1080 noisy samples, one shared 2-core machine): on one signal called again and
again, the sweep took 6.4 microseconds (9.5 in the earlier form, same output bit for bit)
and :func:`tv_denoise_1d` 7.8 (was 11.4). What gave it: one flat float64 scratch array
holding three 1-D knot tables (position, slope change, intercept change) and the upper
bounds, with the lower bounds kept in the output until the backward pass, instead of a
``(2n + 2, 3)`` knot table and an ``(n, 2)`` bound table (no stride multiply per
access); sentinel knots at ``-inf`` / ``+inf`` just outside the live ones instead of
the ``left <= right`` test in every pop; unsigned indices (no negative-index wrap test);
``error_model="numpy"`` (the slopes are >= 1 while the weight is above
:data:`TINY_WEIGHT` of each sample, tested as it is read: 1-2 % of the sweep's time, so the
division-by-zero branch is dead);
the finiteness test folded into the forward sweep (a running sum of ``v * 0``, NaN
exactly when some sample is NaN or +-inf; 2-4 % faster than testing ``v - v != 0`` per
sample) instead of a separate pass; the wrapper calling the open solver with three
arguments and ``np.empty`` (``np.empty_like`` costs 0.2 microseconds more). Tried and
dropped: keeping the two end knots of the deque in registers (the first pop from a
register, not memory; 13 % slower), the three knot tables interleaved in one strided
array (8 % slower).

A signal called again and again lets the CPU's branch predictor learn its pops; on a new
signal each call, as in a run, :func:`tv_denoise_1d` takes about 19 microseconds, the
pops the noise decides mispredicted. There, the first pop of each side and the backward
clip by selects (the code below) took it from 18.9 to 17.2 (and, on a repeated signal,
from 5.7 to 7.2: the selects chain each sample to the last where a predicted branch did
not). The variants measured on new signals and dropped are listed in
``bench/perception.py``.

Optimality certificate (used by the tests): with :math:`w_k = -\sum_{i \le k} (y_i - \hat
x_i)`, the minimiser is characterised by :math:`\sum_i (y_i - \hat x_i) = 0`,
:math:`|w_k| \le \lambda`, and :math:`w_k = \lambda \operatorname{sign}(\hat x_{k+1} -
\hat x_k)` wherever the output jumps.

The periodic problem adds the wrap jump :math:`|x_0 - x_{n-1}|` with its own dual
:math:`t \in [-\lambda, \lambda]`. For a fixed ``t`` it is the open problem on
:math:`y'` with :math:`y'_0 = y_0 - t`, :math:`y'_{n-1} = y_{n-1} + t`; the reduced dual
objective is convex in ``t`` with derivative :math:`-(x_0(t) - x_{n-1}(t))`, so the optimal
``t`` is found exactly: first the guess :math:`t = \lambda\,\mathrm{sign}(y_0 - y_{n-1})`
after rotating the cut to the largest jump (one sweep, enough whenever that jump survives),
then the other edge of the band, otherwise the root of the decreasing, piecewise-linear
function :math:`x_0(t) - x_{n-1}(t)` by a bracketed secant, to rounding (see
:func:`periodic_tv_kernel`).

References
----------
.. [1] L. Rudin, S. Osher, E. Fatemi, "Nonlinear total variation based noise removal
   algorithms", Physica D 60 (1992) 259-268.
.. [2] L. Condat, "A direct algorithm for 1D total variation denoising", IEEE Signal
   Processing Letters 20(11) (2013) 1054-1057.
.. [3] N. A. Johnson, "A dynamic programming algorithm for the fused lasso and
   L0-segmentation", J. Computational and Graphical Statistics 22(2) (2013) 246-260.
"""

from __future__ import annotations

import math

import numba
import numpy as np


#: A weight at or below this fraction of a sample's magnitude is taken as 0 (the output
#: is the signal): below about 1e-14 of it, ``y +- lam`` rounds to ``y``, the sweep's
#: knots tie and its slopes can reach 0, which makes its output wrong or non-finite and
#: could run its pops past the sentinels. Each sample is tested before the sweep uses it.
#: The minimiser lies within ``2 lam`` of ``y`` in every sample (``x_k - y_k = w_k -
#: w_{k-1}`` with ``|w| <= lam``), so the signal itself is off by at most ``2e-12`` of
#: its largest magnitude.
TINY_WEIGHT = 1e-12
_EPS = float(np.finfo(np.float64).eps)


@numba.njit(cache=True)
def _copy_checked(y, out):
    """``out[:] = y``; the index of the first non-finite sample, or -1."""
    for i in range(y.shape[0]):
        v = y[i]
        if v - v != 0.0:
            return i
        out[i] = v
    return -1


@numba.njit(cache=True)
def tv_workspace(n):
    """Scratch for :func:`open_tv_into` on chains of up to ``n`` samples: one ``(7n + 12,)``
    float64 array (three knot tables of ``2n + 4`` rows and the upper bounds, see there)."""
    return np.empty(7 * max(n, 1) + 12)


@numba.njit(cache=True, error_model="numpy")
def open_tv_into(y, lam, out, work):
    """Open-chain ROF minimiser of ``y (n,)`` with weight ``lam``, written into ``out``;
    returns the index of the first non-finite sample of ``y`` (then ``out`` holds
    garbage), or -1.

    ``work`` is scratch from :func:`tv_workspace` for at least ``n`` samples, laid out
    as three tables of ``w = 2n + 4`` rows - the knot positions, then the change of slope
    and of intercept of :math:`G'_k` across each knot, left to right - then the upper
    bounds :math:`b^+_k`; the lower bounds :math:`b^-_k` are kept in ``out`` until the
    backward pass overwrites them. The live knots are rows ``left..right``, which start
    in the middle of the table and grow by at most one row each way per sample; the rows
    just outside them hold the positions ``-inf`` and ``+inf`` (sentinels), so that the
    pops stop without a separate bounds test.

    Written for speed (see the module docstring for what was measured): the indices are
    unsigned (no negative-index wrap test), division by zero cannot occur (the slopes
    are >= 1 while the weight stays above :data:`TINY_WEIGHT` of each sample, which is
    tested as the sweep reads it: below, the signal is returned) so its check is
    compiled out (``error_model="numpy"``), and the finiteness of the samples is checked
    by one running sum in the sweep.
    """
    n = y.shape[0]
    if n == 0:
        return -1
    y0 = y[0]
    if y0 - y0 != 0.0:
        return 0
    # Samples this large or larger make the weight negligible (TINY_WEIGHT).
    huge = lam * (1.0 / TINY_WEIGHT)
    if n == 1 or lam <= 0.0 or abs(y0) >= huge:
        return _copy_checked(y, out)
    one = np.uint64(1)
    w = np.uint64(2 * n + 4)
    pos = np.uint64(0)
    dsl = w
    dic = w + w
    upper = dic + w
    # Sample 0: F'_0 = 0, so G'_0(b) = b - y_0, with its roots y_0 -/+ lam; outside them
    # the clipped derivative is -lam (left) and +lam (right).
    left = np.uint64(n + 1)
    right = left + one
    lo = y0 - lam
    hi = y0 + lam
    work[pos + left] = lo
    work[dsl + left] = 1.0
    work[dic + left] = lam - y0
    work[pos + right] = hi
    work[dsl + right] = -1.0
    work[dic + right] = lam + y0
    work[pos + left - one] = -np.inf
    work[pos + right + one] = np.inf
    out[0] = lo
    work[upper] = hi
    nlam = -lam
    # Finiteness: v * 0 is 0 for finite v and NaN for NaN and +-inf, so one running sum
    # tells whether a sample was bad (a test per sample costs two branches); the sweep
    # runs on regardless - every comparison with NaN is false, so each pop loop stops at
    # a sentinel - and the first bad index is looked up only then.
    bad = 0.0
    for k in range(1, n - 1):
        yk = y[k]
        bad += yk * 0.0
        if abs(yk) >= huge:
            return _copy_checked(y, out)
        # From the left, G'_k(b) = -lam + b - yk until the first knot.
        # The first pop by selects (whether it happens follows the noise: as a branch it
        # is mispredicted about half the time on a new signal), the rarer others by the
        # loop.
        icpt = nlam - yk
        first = work[pos + left] + icpt <= nlam
        slope = 1.0 + work[dsl + left] if first else 1.0
        icpt = icpt + work[dic + left] if first else icpt
        left += np.uint64(first)
        while first and slope * work[pos + left] + icpt <= nlam:
            slope += work[dsl + left]
            icpt += work[dic + left]
            left += one
        lo = (nlam - icpt) / slope
        left -= one
        work[pos + left] = lo
        work[dsl + left] = slope
        work[dic + left] = icpt + lam
        work[pos + left - one] = -np.inf
        # From the right, G'_k(b) = lam + b - yk after the last knot.
        icpt = lam - yk
        first = work[pos + right] + icpt >= lam
        slope = 1.0 - work[dsl + right] if first else 1.0
        icpt = icpt - work[dic + right] if first else icpt
        right -= np.uint64(first)
        while first and slope * work[pos + right] + icpt >= lam:
            slope -= work[dsl + right]
            icpt -= work[dic + right]
            right -= one
        hi = (lam - icpt) / slope
        right += one
        work[pos + right] = hi
        work[dsl + right] = -slope
        work[dic + right] = lam - icpt
        work[pos + right + one] = np.inf
        out[k] = lo
        work[upper + np.uint64(k)] = hi
    # The last sample: the root of G'_{n-1} = 0, then back along the chain.
    yl = y[n - 1]
    bad += yl * 0.0
    if abs(yl) >= huge:
        return _copy_checked(y, out)
    if bad != 0.0:
        for i in range(n):
            yi = y[i]
            if yi - yi != 0.0:
                return i
    slope = 1.0
    icpt = nlam - yl
    while slope * work[pos + left] + icpt <= 0.0:
        slope += work[dsl + left]
        icpt += work[dic + left]
        left += one
    x = -icpt / slope
    out[n - 1] = x
    for k in range(n - 2, -1, -1):  # clipped by selects, for the same reason
        b = out[k]
        x = b if x < b else x
        b = work[upper + np.uint64(k)]
        x = b if x > b else x
        out[k] = x
    return -1


@numba.njit(cache=True, error_model="numpy")
def open_tv_kernel(y, lam, out):
    """:func:`open_tv_into` with its own scratch (same return)."""
    return open_tv_into(y, lam, out, tv_workspace(y.shape[0]))


@numba.njit(cache=True)
def _wrap_gap(x):
    return x[0] - x[x.shape[0] - 1]


@numba.njit(cache=True)
def _cut_trial(yp, y_first, y_last, t, lam, xr, work):
    """Solve the open chain cut at the wrap with the wrap dual fixed at ``t`` (the ends of
    ``yp`` shifted by ``-t`` and ``+t``) into ``xr``; returns the wrap gap ``xr[0] - xr[-1]``."""
    n = yp.shape[0]
    yp[0] = y_first - t
    yp[n - 1] = y_last + t
    open_tv_into(yp, lam, xr, work)
    return _wrap_gap(xr)


@numba.njit(cache=True)
def periodic_tv_kernel(y, lam, out):
    """Periodic ROF minimiser of ``y (n,)`` (``x_n = x_0``), written into ``out``; returns
    the number of open-chain sweeps it took.

    The wrap dual ``t`` (module docstring): first the guess at the band's edge, then the
    other edge, then the root of the decreasing function ``h(t) = x_0(t) - x_{n-1}(t)``
    inside the band. ``h`` is piecewise linear in ``t`` (the minimiser is piecewise
    linear in the data, and only the two end samples move with ``t``), so the root is
    found by the secant of the bracket, the end that stays twice in a row given half its
    weight (Illinois), not by halving: once both ends of the bracket lie on the root's
    linear piece the next step lands on the root. Halving the band to machine precision
    takes at least 52 sweeps; on 3000 random periodic signals of 720 samples (smooth
    rooms, noise, random walks; weights 0.003-3), the 959 that needed the root took 8
    sweeps at the median, 11 at the 90th percentile, 40 at most, and 5.5 times less time
    than halving at the median (the same minimiser within 1.2e-13).
    """
    n = y.shape[0]
    if n <= 2 or lam <= 0.0:
        # Two samples: the periodic chain counts the jump twice; solve it as an open chain
        # with weight 2 lam, which is the same problem.
        open_tv_kernel(y, 2.0 * lam if n == 2 else lam, out)
        return 1
    # Rotate so that the cut lies at the largest cyclic jump.
    best = -1.0
    cut = 0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        dj = abs(y[j] - y[i])
        if dj > best:
            best = dj
            cut = j
    # The rotated signal; only its two ends change with t, so keep those apart.
    yp = np.empty(n)
    for i in range(n - cut):
        yp[i] = y[cut + i]
    for i in range(n - cut, n):
        yp[i] = y[cut + i - n]
    y_first = yp[0]
    y_last = yp[n - 1]
    xr = np.empty(n)
    work = tv_workspace(n)
    d0 = y_first - y_last
    t = lam if d0 >= 0.0 else -lam
    h = _cut_trial(yp, y_first, y_last, t, lam, xr, work)
    sweeps = 1
    if (t > 0.0 and h >= 0.0) or (t < 0.0 and h <= 0.0):
        _unrotate(xr, cut, out)
        return sweeps
    # The other edge of the band.
    h2 = _cut_trial(yp, y_first, y_last, -t, lam, xr, work)
    sweeps += 1
    if (t > 0.0 and h2 <= 0.0) or (t < 0.0 and h2 >= 0.0):
        _unrotate(xr, cut, out)
        return sweeps
    # The root lies strictly inside: h(-lam) > 0 > h(lam).
    a, b = -lam, lam
    fa, fb = (h2, h) if t > 0.0 else (h, h2)
    # h is zero within rounding once it is this small (x is computed to about eps |y|).
    scale = lam
    for i in range(n):
        scale = max(scale, abs(y[i]))
    tol = 8.0 * _EPS * scale
    side = 0
    done = False
    for _ in range(200):
        tm = b - fb * (b - a) / (fb - fa)
        if not (a < tm < b):
            tm = 0.5 * (a + b)
            if not (a < tm < b):
                break  # the bracket is two neighbouring floats
        hm = _cut_trial(yp, y_first, y_last, tm, lam, xr, work)
        sweeps += 1
        if abs(hm) <= tol:
            done = True
            break
        if hm > 0.0:
            a, fa = tm, hm
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            b, fb = tm, hm
            if side == -1:
                fa *= 0.5
            side = -1
    if not done:
        _cut_trial(yp, y_first, y_last, 0.5 * (a + b), lam, xr, work)
        sweeps += 1
    _unrotate(xr, cut, out)
    return sweeps


@numba.njit(cache=True)
def _unrotate(xr, cut, out):
    """``out`` from the solution ``xr`` of the signal rotated to start at ``cut``."""
    n = xr.shape[0]
    for i in range(n - cut):
        out[cut + i] = xr[i]
    for i in range(n - cut, n):
        out[cut + i - n] = xr[i]


@numba.njit(cache=True)
def checked_tv_kernel(y, lam, out, periodic):
    """Index of the first non-finite sample of ``y`` (then ``out`` holds garbage), or -1
    after writing the (periodic) ROF minimiser into ``out``: validation and solve in one
    compiled call (the open chain tests each sample as its sweep reads it)."""
    if not periodic:
        return open_tv_kernel(y, lam, out)
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return i
    periodic_tv_kernel(y, lam, out)
    return -1


_FLOAT64 = np.dtype(np.float64)


def tv_denoise_1d(signal: np.ndarray, *, weight: float, periodic: bool = False) -> np.ndarray:
    r"""The exact ROF minimiser of a 1-D signal (see the module docstring).

    Parameters
    ----------
    signal : (n,) float64
        The data ``y``; not modified.
    weight : float
        :math:`\lambda \ge 0`, in the units of ``signal``; 0 returns a copy.
    periodic : bool
        Count the wrap jump :math:`|x_0 - x_{n-1}|` too.

    Returns
    -------
    (n,) float64
        The minimiser :math:`\hat x`.

    Raises
    ------
    ValueError
        If ``signal`` is not 1-D or holds a non-finite value (named by index), or the
        weight is negative or not finite.
    """
    y = signal
    if not (type(y) is np.ndarray and y.dtype is _FLOAT64 and y.flags.c_contiguous):
        y = np.ascontiguousarray(signal, dtype=np.float64)
    if y.ndim != 1:
        raise ValueError(f"signal must be 1-D, got shape {y.shape}")
    lam = weight if type(weight) is float else float(weight)
    if not (lam >= 0.0 and lam != math.inf):  # also rejects NaN
        raise ValueError(f"weight must be finite and >= 0, got {weight!r}")
    out = np.empty(y.shape[0])  # (np.empty_like is slower: it works out an order)
    # The open chain, the common case, calls its solver directly (one compiled call of
    # three arguments: the call's cost grows with their number).
    bad = checked_tv_kernel(y, lam, out, True) if periodic else open_tv_kernel(y, lam, out)
    if bad >= 0:
        raise ValueError(f"signal[{bad}] is {float(y[bad])!r}: the signal must be finite")
    return out


def rof_energy(x: np.ndarray, y: np.ndarray, weight: float, *, periodic: bool = False) -> float:
    """The ROF objective of ``x`` for data ``y`` and weight ``weight``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    jumps = np.abs(np.diff(x)).sum()
    if periodic and x.size > 1:
        jumps += abs(x[0] - x[-1])
    return float(0.5 * np.sum((x - y) ** 2) + weight * jumps)


def total_variation(x: np.ndarray, *, periodic: bool = False) -> float:
    """``sum |x_{k+1} - x_k|`` (plus the wrap jump when periodic)."""
    x = np.asarray(x, dtype=float)
    tv = float(np.abs(np.diff(x)).sum())
    if periodic and x.size > 1:
        tv += abs(float(x[0] - x[-1]))
    return tv
