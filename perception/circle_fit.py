r"""Taubin circle fits from the sums of a window's moments (used by :mod:`perception.arcfit`).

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
distance of the window's points from the circle, which :mod:`perception.arcfit`'s window
choice uses. The
curvature is :math:`|\kappa| = 2|A| / \sqrt{B^2 + C^2 - 4AD}`, positive when the observer
lies outside the fitted circle (a convex occluder: the sign convention of
:mod:`perception.curvature`), negative inside (a room seen from within), zero on a line.
The circle is read off the adjugate of the fit's 3 x 3 matrix, from its column with the
largest diagonal entry: the usual column (that of ``A``) vanishes on straight data, and
exactly collinear points then gave round-off curvatures of several 1/m.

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

#: Newton steps of the Taubin cubic at most (it converges in 3-6 from 0 on scan data).
_NEWTON_STEPS = 30


@numba.njit(cache=True)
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
    # The circle (A, B, C) is the null vector of the 3 x 3 matrix K(eta) of the centred
    # problem, [[var_z - 4 mz eta, mxz, myz], [mxz, mxx - eta, mxy], [myz, mxy, myy - eta]]:
    # any non-zero column of its adjugate. The A column alone vanishes with A (a line),
    # leaving round-off (exactly collinear points gave curvatures of several 1/m), so the
    # column of the largest diagonal entry is taken (A's scaled by mz to B's and C's units).
    det = eta * eta - eta * mz + cov
    nx = mxz * (myy - eta) - myz * mxy
    ny = myz * (mxx - eta) - mxz * mxy
    kzz = var_z - 4.0 * mz * eta
    a11 = kzz * (myy - eta) - myz * myz
    a22 = kzz * (mxx - eta) - mxz * mxz
    a12 = mxz * myz - kzz * mxy
    s0 = abs(det) * mz
    if abs(a11) > s0 and abs(a11) >= abs(a22):
        return mx, my, mz, -nx, -a11, -a12, eta
    if abs(a22) > s0:
        return mx, my, mz, -ny, -a12, -a22, eta
    return mx, my, mz, det, nx, ny, eta


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def taubin_fit(n, sx, sy, sxx, sxy, syy, szx, szy, szz, ox, oy):
    """Taubin circle fit of ``n`` points from their sums (see :func:`taubin_core`);
    returns ``(kappa, eta)``: the signed curvature seen from ``(ox, oy)`` (1/m, 0 for a
    line or fewer than three points) and the fit's ``eta`` (m^2, ``inf`` for fewer than
    three points)."""
    if n < 3:
        return 0.0, np.inf
    mx, my, mz, det, nx, ny, eta = taubin_core(n, sx, sy, sxx, sxy, syy, szx, szy, szz)
    return circle_curvature(mx, my, mz, det, nx, ny, ox, oy), eta
