"""Projection and filtering (eq. 1-2): returns onto a uniform polar grid, minimum per bin.

Bin ``i`` of ``m`` covers the world angles ``[-pi + i d, -pi + (i + 1) d)`` with
``d = 2 pi / m``; its centre is ``-pi + (i + 1/2) d``. Each bin gets one of four states:

=============  =====  ===================================================================
state          code   meaning, value of ``rho``
=============  =====  ===================================================================
``OUT``        0      no beam near the bin (outside the field of view): ``rho = 0``,
                      nothing is known to be visible there
``NO_RETURN``  1      beams but no finite return: ``rho = M`` (the maximum range)
``DATA``       2      at least one return: ``rho = min`` of its ranges (eq. 2); the
                      minimising point is the bin's *originator* (the set ``P~``)
``FILLED``     3      no beam fell in the bin but it lies inside a small gap between
                      beams (bins finer than the beam spacing), or its beams all
                      dropped out between two surfaces (a short no-return run, see
                      ``VisibilityConfig.dropout_fill_bins``): ``rho`` is the smaller
                      ``rho`` of the two flanking bins; it has no originator
=============  =====  ===================================================================

Choice: returns at or beyond ``M`` count as no return (eq. 1 maps into ``[0, M)``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numba
import numpy as np

OUT = 0
NO_RETURN = 1
DATA = 2
FILLED = 3

TWO_PI = 2.0 * math.pi


@numba.njit(cache=True, inline="always")
def next_in_piece(b, step, m, edge):
    """The bin after ``b`` in direction ``step`` (+1 or -1) on the circle of ``m`` bins, or
    -1 when ``edge (m,) bool`` (``edge[i]``: an edge between bins ``i`` and ``i + 1``)
    ends the piece there."""
    nb = b + step
    if nb >= m:
        nb = 0
    elif nb < 0:
        nb = m - 1
    if edge[b if step > 0 else nb]:
        return -1
    return nb


@numba.njit(cache=True)
def _wrap(a: float) -> float:
    """Wrap to ``[-pi, pi)`` (floor form: cheaper than the float ``%`` in compiled code;
    angles already in range are returned as they are, which the floor form would give
    too up to round-off)."""
    if -math.pi <= a < math.pi:
        return a
    w = a - TWO_PI * math.floor((a + math.pi) / TWO_PI)
    if w >= math.pi:
        w -= TWO_PI
    elif w < -math.pi:
        w += TWO_PI
    return w


@numba.njit(cache=True)
def _mod_turn(a: float) -> float:
    """``a`` modulo one turn, in ``[0, 2 pi)``."""
    w = a - TWO_PI * math.floor(a / TWO_PI)
    if w >= TWO_PI:
        w -= TWO_PI
    elif w < 0.0:
        w += TWO_PI
    return w


@numba.njit(cache=True)
def bin_kernel(world_angles, ranges, max_range, n_bins, max_gap, dropout_bins):
    """Bin ``(n,)`` world angles (rad) and ranges (m) into ``n_bins`` polar bins.

    Returns ``rho (m,)``, ``node_angle (m,)`` (angle of the originator, NaN if none),
    ``state (m,) int8`` (see the module table). ``max_gap`` (rad) is the largest gap
    between consecutive beams whose empty bins are filled rather than marked ``OUT``;
    runs of at most ``dropout_bins`` no-return bins between surfaces are dropped returns
    and are filled the same way.
    """
    rho = np.empty(n_bins)
    node_angle = np.empty(n_bins)
    state = np.empty(n_bins, np.int8)
    bin_into(world_angles, ranges, max_range, n_bins, max_gap, dropout_bins, rho, node_angle, state)
    return rho, node_angle, state


@numba.njit(cache=True)
def bin_into(world_angles, ranges, max_range, n_bins, max_gap, dropout_bins, rho, node_angle, state):
    """:func:`bin_kernel` writing into ``rho``, ``node_angle``, ``state`` (each ``(m,)``,
    any prior content), so that a caller can bin straight into rows of packed outputs."""
    m = n_bins
    d = TWO_PI / m
    count = np.zeros(m, np.int64)
    a_lo = np.empty(m)
    a_hi = np.empty(m)
    for b in range(m):
        rho[b] = np.inf
        node_angle[b] = np.nan
        state[b] = 0
        a_lo[b] = np.inf
        a_hi[b] = -np.inf
    n = world_angles.shape[0]
    for k in range(n):
        a = _wrap(world_angles[k])
        b = int((a + math.pi) / d)
        if b >= m:
            b = m - 1
        elif b < 0:
            b = 0
        count[b] += 1
        if a < a_lo[b]:
            a_lo[b] = a
        if a > a_hi[b]:
            a_hi[b] = a
        r = ranges[k]
        if r < max_range and r < rho[b]:
            rho[b] = r
            node_angle[b] = a
    n_nonempty = 0
    for b in range(m):
        if count[b] > 0:
            n_nonempty += 1
            state[b] = DATA if np.isfinite(rho[b]) else NO_RETURN
    if n_nonempty == 0:
        for b in range(m):
            rho[b] = 0.0
        return
    # Fill the runs of empty bins that lie inside a small gap between beams.
    start = 0
    while count[start] == 0:
        start += 1
    # Walk once around the circle starting at a non-empty bin (indices wrapped by one
    # conditional subtraction: an integer ``%`` per bin costs a division).
    i = 0
    while i < m:
        b = start + i
        if b >= m:
            b -= m
        if count[b] > 0:
            i += 1
            continue
        p = b - 1 if b > 0 else m - 1
        j = i
        q = b
        while count[q] == 0:
            j += 1
            q = q + 1 if q + 1 < m else 0
        gap = _mod_turn(a_lo[q] - a_hi[p])
        if gap == 0.0:
            gap = TWO_PI
        if gap <= max_gap:
            best = np.inf
            if state[p] == DATA:
                best = rho[p]
            if state[q] == DATA and rho[q] < best:
                best = rho[q]
            bb = b
            for k in range(i, j):
                if np.isfinite(best):
                    state[bb] = FILLED
                    rho[bb] = best
                else:
                    state[bb] = NO_RETURN
                bb = bb + 1 if bb + 1 < m else 0
        i = j
    if dropout_bins > 0:
        _fill_dropouts(rho, state, dropout_bins)
    for b in range(m):
        if state[b] == NO_RETURN:
            rho[b] = max_range
        elif state[b] == OUT:
            rho[b] = 0.0


@numba.njit(cache=True)
def _fill_dropouts(rho, state, max_run):
    """Fill runs of at most ``max_run`` no-return bins that have a surface on both sides."""
    m = rho.shape[0]
    for b in range(m):
        prev = b - 1 if b > 0 else m - 1
        if state[b] != NO_RETURN or state[prev] == NO_RETURN:
            continue
        if not (state[prev] == DATA or state[prev] == FILLED):
            continue
        q = b
        run = 0
        while state[q] == NO_RETURN and run <= max_run:
            q = q + 1 if q + 1 < m else 0
            run += 1
        if run > max_run or not (state[q] == DATA or state[q] == FILLED):
            continue
        best = rho[prev] if rho[prev] < rho[q] else rho[q]
        k = b
        for _ in range(run):
            state[k] = FILLED
            rho[k] = best
            k = k + 1 if k + 1 < m else 0


@lru_cache(maxsize=16)
def bin_centres(n_bins: int) -> np.ndarray:
    """``(n_bins,)`` float64 bin-centre angles, radians, in ``[-pi, pi)`` (read-only)."""
    d = TWO_PI / n_bins
    out = -math.pi + (np.arange(n_bins) + 0.5) * d
    out.setflags(write=False)
    return out
