r"""Every observation's binned visibility in one array: the joint indicator at a glance.

The joint visibility of eq. (7) at a point is a maximum over every vantage point of the
run, so asking it of :class:`perception.Visibility` objects one by one costs a Python call
per observation, and a run's step slows as the run goes on. This stack keeps each
observation's origin and denoised binned range ``rho_tv`` (its ``m`` polar bins) as one
row, and a compiled kernel takes the maximum over all rows at once:

.. math:: \tilde\Xi(y) = \max_j \big( \tilde\rho_j(\pi_{x_j}(y)) - |y - x_j| \big),

the visibility indicator of eq. (3) with the piecewise-constant :math:`\tilde\rho` of
eq. (2) (after TV), rather than its ENO interpolant. The two differ only within a bin of a
jump, by at most the jump, and not at all elsewhere up to the interpolation error of the
surface; what it is used for (how deep a shadow is between a horizon and the hidden surface
nearest it, :func:`planning.horizon_sides.gap_depth`) tolerates a bin's arc by design.
Bins outside the field of view hold 0 (nothing seen there), no-return bins the maximum
range.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def joint_xi_kernel(points, origins, rho, n_rows, exclude, out):  # pragma: no cover - compiled
    """``out[i] = max_j rho[j, bin_j(p_i)] - |p_i - x_j|`` over rows ``j < n_rows`` but
    ``exclude`` (``-inf`` when no row is left)."""
    m = rho.shape[1]
    width = 2.0 * math.pi / m
    for i in range(points.shape[0]):
        best = -np.inf
        px = points[i, 0]
        py = points[i, 1]
        for j in range(n_rows):
            if j == exclude:
                continue
            dx = px - origins[j, 0]
            dy = py - origins[j, 1]
            b = int(math.floor((math.atan2(dy, dx) + math.pi) / width))
            if b >= m:
                b -= m
            elif b < 0:
                b += m
            v = rho[j, b] - math.sqrt(dx * dx + dy * dy)
            if v > best:
                best = v
        out[i] = best


class VisibilityStack:
    """Origins ``(n, 2)`` metres and binned ranges ``(n, m)`` metres of every observation
    added, in order (rows grow by doubling)."""

    def __init__(self) -> None:
        self._origins = np.zeros((0, 2))
        self._rho = np.zeros((0, 1))
        self.n = 0

    def add(self, origin: np.ndarray, rho: np.ndarray) -> None:
        """Append one observation: ``origin (2,)`` and its binned ``rho (m,)``."""
        rho = np.asarray(rho, dtype=float).reshape(-1)
        if self.n == 0:
            self._rho = np.zeros((8, rho.shape[0]))
            self._origins = np.zeros((8, 2))
        elif rho.shape[0] != self._rho.shape[1]:
            raise ValueError(f"VisibilityStack: every observation needs {self._rho.shape[1]} bins, "
                             f"got {rho.shape[0]}")
        if self.n == self._rho.shape[0]:
            self._rho = np.vstack((self._rho, np.zeros_like(self._rho)))
            self._origins = np.vstack((self._origins, np.zeros_like(self._origins)))
        self._rho[self.n] = rho
        self._origins[self.n] = np.asarray(origin, dtype=float).reshape(2)
        self.n += 1

    def xi(self, points: np.ndarray, exclude: int | None = None) -> np.ndarray:
        """``(k,)`` joint binned indicator at ``points (k, 2)``, metres (see the module
        docstring); ``exclude`` leaves out that row."""
        pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
        out = np.full(pts.shape[0], -np.inf)
        if self.n:
            joint_xi_kernel(pts, self._origins, self._rho, self.n, -1 if exclude is None else int(exclude), out)
        return out
