r"""Edge detection on the binned visibility function (eq. 4).

Between bins ``i`` and ``i + 1`` (periodic: bin ``m - 1`` neighbours bin ``0``) the edge
detector of the paper is

.. math::

    g_i = \frac{1}{1 + \left(\dfrac{\tilde\rho_{i+1} - \tilde\rho_i}{\theta_{i+1} -
    \theta_i}\right)^2},

and an edge lies there when :math:`g_i <` ``threshold`` (default: the bin width
:math:`\delta\theta`, the paper's "natural choice"). The detector runs on the denoised
:math:`\tilde\rho` (Section 2.3: noise alone would otherwise raise edges everywhere).

Jumps to and from "no return" are edges too, whatever their height: the surface ends
there and the far side is free space up to the sensor range. Bins outside the field of
view never make edges (their emptiness says nothing about the scene): a piece ends there
without a horizon.
"""

from __future__ import annotations

import numba
import numpy as np

from perception.binning import DATA, FILLED, NO_RETURN


@numba.njit(cache=True)
def edge_kernel(rho, state, bin_width, threshold):
    """``(m,) bool``: ``edge[i]`` is True when an edge lies between bins ``i`` and ``i+1``."""
    m = rho.shape[0]
    edge = np.zeros(m, np.bool_)
    for i in range(m):
        j = i + 1 if i + 1 < m else 0
        si = state[i]
        sj = state[j]
        di = si == DATA or si == FILLED
        dj = sj == DATA or sj == FILLED
        if di and dj:
            s = (rho[j] - rho[i]) / bin_width
            g = 1.0 / (1.0 + s * s)
            edge[i] = g < threshold
        elif (di and sj == NO_RETURN) or (dj and si == NO_RETURN):
            edge[i] = True
    return edge


def edge_detector(rho: np.ndarray, bin_width: float) -> np.ndarray:
    """``(m,)`` float64 values of ``g_i`` of eq. 4 on a periodic ``rho (m,)`` (metres)."""
    rho = np.asarray(rho, dtype=float)
    s = (np.roll(rho, -1) - rho) / bin_width
    return 1.0 / (1.0 + s * s)
