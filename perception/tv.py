r"""Exact 1-D total-variation denoising (Rudin-Osher-Fatemi) by a direct algorithm.

For a signal :math:`y \in \mathbb{R}^n` and a weight :math:`\lambda \ge 0` the ROF problem is

.. math::

    \hat x = \arg\min_x \; \tfrac12 \sum_k (x_k - y_k)^2 + \lambda \sum_k |x_{k+1} - x_k| ,

with the sum of jumps over ``k = 0..n-2`` (open chain) or over ``k = 0..n-1`` with
:math:`x_n \equiv x_0` (periodic). The open chain is solved exactly in ``O(n)`` (almost
always) by Condat's direct algorithm, a non-iterative sweep that grows each constant
segment until the dual variable leaves the band :math:`[-\lambda, \lambda]`.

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
otherwise bisection on the monotone function :math:`x_0(t) - x_{n-1}(t)` to machine
precision.

References
----------
.. [1] L. Rudin, S. Osher, E. Fatemi, "Nonlinear total variation based noise removal
   algorithms", Physica D 60 (1992) 259-268.
.. [2] L. Condat, "A direct algorithm for 1D total variation denoising", IEEE Signal
   Processing Letters 20(11) (2013) 1054-1057.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def condat_kernel(y, lam, out):
    """Open-chain ROF minimiser of ``y (n,)`` with weight ``lam``, written into ``out``.

    A structured transcription of Condat's sweep: the state is the current segment start
    ``k0``, the candidate low/high levels ``vmin``/``vmax`` with their last touching
    indices ``kminus``/``kplus``, and the partial duals ``umin``/``umax``.
    """
    n = y.shape[0]
    if n == 0:
        return
    if n == 1 or lam <= 0.0:
        for i in range(n):
            out[i] = y[i]
        return
    twolam = 2.0 * lam
    k = 0
    k0 = 0
    kminus = 0
    kplus = 0
    vmin = y[0] - lam
    vmax = y[0] + lam
    umin = lam
    umax = -lam
    done = False
    while not done:
        if k < n - 1:
            if y[k + 1] + umin < vmin - lam:
                # A negative jump is necessary: the segment ends at kminus at level vmin.
                hi = kminus if kminus > k0 else k0
                for i in range(k0, hi + 1):
                    out[i] = vmin
                k = hi + 1
                k0 = k
                kminus = k
                kplus = k
                vmin = y[k]
                vmax = y[k] + twolam
                umin = lam
                umax = -lam
            elif y[k + 1] + umax > vmax + lam:
                # A positive jump is necessary: the segment ends at kplus at level vmax.
                hi = kplus if kplus > k0 else k0
                for i in range(k0, hi + 1):
                    out[i] = vmax
                k = hi + 1
                k0 = k
                kminus = k
                kplus = k
                vmin = y[k] - twolam
                vmax = y[k]
                umin = lam
                umax = -lam
            else:
                k += 1
                umin += y[k] - vmin
                umax += y[k] - vmax
                if umin >= lam:
                    vmin += (umin - lam) / (k - k0 + 1)
                    umin = lam
                    kminus = k
                if umax <= -lam:
                    vmax += (umax + lam) / (k - k0 + 1)
                    umax = -lam
                    kplus = k
        else:
            # The end of the signal: close the pending segments.
            if umin < 0.0:
                hi = kminus if kminus > k0 else k0
                for i in range(k0, hi + 1):
                    out[i] = vmin
                k = hi + 1
                k0 = k
                kminus = k
                vmin = y[k]
                umin = lam
                umax = y[k] + lam - vmax
            elif umax > 0.0:
                hi = kplus if kplus > k0 else k0
                for i in range(k0, hi + 1):
                    out[i] = vmax
                k = hi + 1
                k0 = k
                kplus = k
                vmax = y[k]
                umax = -lam
                umin = y[k] - lam - vmin
            else:
                level = vmin + umin / (k - k0 + 1)
                for i in range(k0, n):
                    out[i] = level
                done = True


@numba.njit(cache=True)
def _wrap_gap(x):
    return x[0] - x[x.shape[0] - 1]


@numba.njit(cache=True)
def _cut_trial(yp, y_first, y_last, t, lam, xr):
    """Solve the open chain cut at the wrap with the wrap dual fixed at ``t`` (the ends of
    ``yp`` shifted by ``-t`` and ``+t``) into ``xr``; returns the wrap gap ``xr[0] - xr[-1]``."""
    n = yp.shape[0]
    yp[0] = y_first - t
    yp[n - 1] = y_last + t
    condat_kernel(yp, lam, xr)
    return _wrap_gap(xr)


@numba.njit(cache=True)
def periodic_tv_kernel(y, lam, out):
    """Periodic ROF minimiser of ``y (n,)`` (``x_n = x_0``), written into ``out``."""
    n = y.shape[0]
    if n <= 2 or lam <= 0.0:
        # Two samples: the periodic chain counts the jump twice; solve it as an open chain
        # with weight 2 lam, which is the same problem.
        condat_kernel(y, 2.0 * lam if n == 2 else lam, out)
        return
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
    d0 = y_first - y_last
    t = lam if d0 >= 0.0 else -lam
    h = _cut_trial(yp, y_first, y_last, t, lam, xr)
    ok = (t > 0.0 and h >= 0.0) or (t < 0.0 and h <= 0.0)
    if not ok:
        # The other boundary of the band.
        t2 = -t
        h2 = _cut_trial(yp, y_first, y_last, t2, lam, xr)
        ok2 = (t2 > 0.0 and h2 >= 0.0) or (t2 < 0.0 and h2 <= 0.0)
        if not ok2:
            # The root of the decreasing function h(t) lies strictly inside the band.
            lo = -lam
            hi = lam
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid == lo or mid == hi:
                    break
                hm = _cut_trial(yp, y_first, y_last, mid, lam, xr)
                if hm > 0.0:
                    lo = mid
                elif hm < 0.0:
                    hi = mid
                else:
                    lo = mid
                    hi = mid
                    break
            _cut_trial(yp, y_first, y_last, 0.5 * (lo + hi), lam, xr)
    for i in range(n - cut):
        out[cut + i] = xr[i]
    for i in range(n - cut, n):
        out[cut + i - n] = xr[i]


@numba.njit(cache=True)
def checked_tv_kernel(y, lam, out, periodic):
    """Index of the first non-finite sample of ``y`` (then ``out`` is untouched), or -1
    after writing the (periodic) ROF minimiser into ``out``: validation and solve in one
    compiled call."""
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return i
    if periodic:
        periodic_tv_kernel(y, lam, out)
    else:
        condat_kernel(y, lam, out)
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
    out = np.empty_like(y)
    bad = checked_tv_kernel(y, lam, out, periodic is True or bool(periodic))
    if bad >= 0:
        raise ValueError(f"signal[{bad}] is {y[bad]!r}: the signal must be finite")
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
