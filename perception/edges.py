r"""Edge detection on the binned visibility function (eq. 4).

Between bins ``i`` and ``i + 1`` (periodic: bin ``m - 1`` neighbours bin ``0``) the edge
detector of the paper is

.. math::

    g_i = \frac{1}{1 + \left(\dfrac{\tilde\rho_{i+1} - \tilde\rho_i}{\theta_{i+1} -
    \theta_i}\right)^2},

and an edge lies there when :math:`g_i <` ``threshold`` (default: the bin width
:math:`\delta\theta`, the paper's "natural choice"). The detector runs on the denoised
:math:`\tilde\rho` (Section 2.3: noise alone would otherwise raise edges everywhere).

Units: eq. 4 compares a slope in range units per radian with a dimensionless threshold,
so it depends on the length unit; the paper's worlds live in ``[-1, 1]^2``. Ranges are
divided by ``VisibilityConfig.edge_length_scale_m`` (default 1 m) before the test: a
world built from the paper's at ``scale`` metres per unit detects the paper's edges with
``edge_length_scale_m = scale``. With the default and a large world, surfaces seen at a
grazing angle (``rho_theta = rho tan(phi)`` beyond ``sqrt(1 / threshold - 1)``, about
10.7 m/rad at 0.5-degree bins) break into short pieces with horizons (the failure of
Assumption A.1 the paper notes for the canyon terrain).

The angular step in the denominator (choice): the larger of the bin-centre distance and
the distance between the two originators. With one beam every other bin (beams coarser
than the bins) neighbouring originators can be two bins apart, and the bin-centre
distance alone would double the slope on an oblique wall; taking the larger never makes
the slope steeper than the grid's own, so dense scans behave exactly as in the paper.

Bins finer than the beam spacing: a ``FILLED`` bin copies the smaller of its measured
neighbours (:mod:`perception.binning`), so across a filled run the value changes at one
bin boundary only; there the slope in eq. 4 is taken between the measured bins that flank
the run, over their true angular distance, so that filling never creates an edge on a
smooth surface.

On noisy scans (``bench/edges_noise.py``: noisy scans through the whole pipeline against
this detector on exact scans of the same poses, edges matched within two bins): in the
fleet's setting (``fig7``, ``rplidar``, the length unit the world's scale) 97 % of the
edges have an exact match and 99.5 % of the exact edges are found. At the defaults in a
4 m arena (length unit 1 m) the recall stays at 99.8 % but only 80 % of the edges match:
13 extra horizons on 35. Most of those lie on steep surfaces without an edge (exact slope
6.8 m/rad at the median, against the 10.7 of the threshold): total variation turns such
a ramp into a staircase, and a step plus the noise crosses the threshold. Three times the
TV weight gives 82 % only (it lengthens the steps as much as it removes noise). A noise
floor on the jump (no edge below ``c`` times the range noise at the near side) was
measured and not adopted: ``c = 3`` gives 92 % matched and 95.7 % found, ``c = 4`` 96 %
and 88.5 %, and in the fleet's worlds neither changes a single run of 24 seeds on
``fig7`` or ``fig8``.

Jumps to and from "no return" are edges too, whatever their height: the surface ends
there and the far side is free space up to the sensor range. Bins outside the field of
view never make edges (their emptiness says nothing about the scene): a piece ends there
without a horizon.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from perception.binning import DATA, FILLED, NO_RETURN, TWO_PI, _mod_turn, next_in_piece


@numba.njit(cache=True)
def edge_kernel(rho, state, node_angle, bin_width, threshold, length_scale):
    """``(m,) bool``: ``edge[i]`` is True when an edge lies between bins ``i`` and ``i+1``."""
    m = rho.shape[0]
    edge = np.zeros(m, np.bool_)
    # g < threshold  <=>  s^2 > 1 / threshold - 1 with s = drho / (span L): compared as
    # drho^2 > k (span L)^2, without a division per bin pair.
    k = 1.0 / threshold - 1.0
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        si = state[i]
        sj = state[j]
        di = si == DATA or si == FILLED
        dj = sj == DATA or sj == FILLED
        if di and dj:
            gap = 1
            if si == FILLED or sj == FILLED:
                if rho[j] == rho[i]:
                    continue
                # Filled bins copy a neighbour: measure the slope between the measured
                # bins that flank the filled run, over their real angular distance.
                p = i
                steps = 0
                while state[p] == FILLED and steps < m:
                    p = p - 1 if p > 0 else m - 1
                    steps += 1
                if state[p] != DATA:
                    p = i
                    steps = 0
                q = j
                steps_q = 0
                while state[q] == FILLED and steps_q < m:
                    q = q + 1 if q + 1 < m else 0
                    steps_q += 1
                if state[q] != DATA:
                    q = j
                    steps_q = 0
                gap = 1 + steps + steps_q
            else:
                p = i
                q = j
            span = gap * bin_width
            if state[p] == DATA and state[q] == DATA:
                da = node_angle[q] - node_angle[p]
                if not (0.0 <= da < TWO_PI):
                    da = _mod_turn(da)
                if da > span:
                    span = da
            dr = rho[q] - rho[p]
            sl = span * length_scale
            edge[i] = dr * dr > k * (sl * sl)
        elif (di and sj == NO_RETURN) or (dj and si == NO_RETURN):
            edge[i] = True
    return edge


@numba.njit(cache=True)
def _side_line(rho, state, node_angle, edge, start, step, k, theta_b, out):
    """Least-squares line ``rho(theta)`` through up to ``k`` originators walking from bin
    ``start`` in direction ``step``, stopping where the data ends or at an edge; angles
    are taken relative to ``theta_b`` (rad). Writes into ``out (6,)``: the count, the
    line's value at ``theta_b`` (m), its variance factor there (the value's variance over
    the noise variance), the mean range (m), and the mean range and mean relative angle of
    the ``min(3, count)`` originators nearest the start."""
    m = rho.shape[0]
    n = 0
    st = 0.0
    sr = 0.0
    stt = 0.0
    str_ = 0.0
    near_r = 0.0
    near_t = 0.0
    b = start
    for _ in range(m):
        sb = state[b]
        if not (sb == DATA or sb == FILLED):
            break
        if sb == DATA:
            t = node_angle[b] - theta_b
            if t >= math.pi:
                t -= TWO_PI
            elif t < -math.pi:
                t += TWO_PI
            r = rho[b]
            n += 1
            st += t
            sr += r
            stt += t * t
            str_ += t * r
            if n <= 3:
                near_r += r
                near_t += t
            if n >= k:
                break
        b = next_in_piece(b, step, m, edge)  # -1: an edge ends the piece
        if b < 0:
            break
    out[0] = n
    if n == 0:
        return
    mt = st / n
    mr = sr / n
    stt_c = stt - n * mt * mt
    out[3] = mr
    n_near = n if n < 3 else 3
    out[4] = near_r / n_near
    out[5] = near_t / n_near
    if n == 1 or not (stt_c > 0.0):
        out[1] = mr
        out[2] = 1.0 / n
        return
    slope = (str_ - n * mt * mr) / stt_c
    out[1] = mr - slope * mt
    out[2] = 1.0 / n + mt * mt / stt_c


@numba.njit(cache=True)
def confirm_edges_into(rho, state, node_angle, edge, bin_width, threshold, length_scale, sigma0, sigma_rel,
                       k, z):
    """Drop the edges of eq. 4 between two surfaces that the raw ranges do not support.

    ``edge (m,)`` holds the candidates (eq. 4 on the denoised ranges) and is updated in
    place; ``rho (m,)`` are the raw binned ranges (m), ``node_angle (m,)`` the
    originators' angles (rad). For a candidate between bins ``i`` and ``i + 1`` with data
    on both sides, a line ``rho(theta)`` is fitted on each side to up to ``k`` originators
    (each side's walk stops where the data ends or at another candidate) and both are
    extrapolated to the bin boundary. The candidate stays an edge when

    * the two extrapolations differ by more than ``z`` standard deviations of that
      difference under the noise model ``sigma = sigma0 + sigma_rel * rho`` (a jump), or
    * the slope between the means of the three originators nearest the boundary on
      either side is steeper than eq. 4's (``g < threshold``): the paper's edge on a
      surface seen at a grazing angle, which has no jump.

    Edges to and from no return are kept, and nothing changes without noise
    (``sigma0 = sigma_rel = 0``).
    """
    m = rho.shape[0]
    if not (sigma0 > 0.0 or sigma_rel > 0.0):
        return
    kk = 1.0 / threshold - 1.0
    drop = np.zeros(m, np.bool_)
    left = np.empty(6)
    right = np.empty(6)
    for i in range(m):
        if not edge[i]:
            continue
        j = i + 1 if i + 1 < m else 0
        si = state[i]
        sj = state[j]
        if not ((si == DATA or si == FILLED) and (sj == DATA or sj == FILLED)):
            continue
        theta_b = -math.pi + (i + 1) * bin_width
        _side_line(rho, state, node_angle, edge, i, -1, k, theta_b, left)
        _side_line(rho, state, node_angle, edge, j, 1, k, theta_b, right)
        if left[0] == 0.0 or right[0] == 0.0:
            continue
        sl = sigma0 + sigma_rel * left[3]
        sr = sigma0 + sigma_rel * right[3]
        jump = right[1] - left[1]
        var = left[2] * sl * sl + right[2] * sr * sr
        if jump * jump > z * z * var:
            continue
        span = (right[5] - left[5]) * length_scale
        dr = right[4] - left[4]
        if dr * dr > kk * span * span:
            continue
        drop[i] = True
    for i in range(m):
        if drop[i]:
            edge[i] = False
