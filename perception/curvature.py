r"""Curvature of a curve given in polar form about the observer (eq. 28).

For the visible surface :math:`r = \rho(\theta)` the paper writes

.. math::

    \kappa = \frac{\rho^2 + 2\rho_\theta^2 - \rho\,\rho_{\theta\theta}}
                  {(\rho^2 + \rho_\theta^2)^{3/2}} .

That is the signed curvature of the curve traversed counter-clockwise about the observer;
it is :math:`+1/R` for the wall of a round room seen from its centre and :math:`-1/r` for
a convex disc of radius ``r`` seen from outside (its near side is traversed clockwise
about the disc's own centre).

Choice: we return the opposite sign, :math:`\kappa_{\text{obstacle}} = -\kappa_{(28)}`, so
that a convex obstacle has *positive* curvature :math:`1/r`. That is the sign Algorithm 1
and eq. 30 need: step lengths :math:`\tan(\pi/3)/\kappa` and the horizon speed
:math:`(v\cdot n)/(\kappa\rho)` are written for convex occluders. Concave surfaces (a room
seen from inside) come out negative, flat walls zero.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def obstacle_curvature(r, r1, r2):
    """Curvature (1/m, convex positive) from ``rho``, ``rho_theta``, ``rho_thetatheta``.

    Returns 0 where the denominator vanishes or overflows (no usable surface).
    """
    den = r * r + r1 * r1
    den = den * np.sqrt(den)
    if not (den > 0.0) or not np.isfinite(den):
        return 0.0
    return -(r * r + 2.0 * r1 * r1 - r * r2) / den


@numba.njit(cache=True)
def obstacle_curvature_array(r, r1, r2):
    """Elementwise :func:`obstacle_curvature` over ``(k,)`` arrays; 0 where not finite."""
    n = r.shape[0]
    out = np.zeros(n)
    for i in range(n):
        if np.isfinite(r[i]) and np.isfinite(r1[i]) and np.isfinite(r2[i]):
            out[i] = obstacle_curvature(r[i], r1[i], r2[i])
    return out


def polar_curvature_eq28(rho: np.ndarray, rho_theta: np.ndarray, rho_thetatheta: np.ndarray) -> np.ndarray:
    """Eq. 28 exactly as printed (counter-clockwise signed), for reference and tests."""
    rho = np.asarray(rho, dtype=float)
    rho_theta = np.asarray(rho_theta, dtype=float)
    rho_thetatheta = np.asarray(rho_thetatheta, dtype=float)
    den = (rho**2 + rho_theta**2) ** 1.5
    return (rho**2 + 2 * rho_theta**2 - rho * rho_thetatheta) / den
