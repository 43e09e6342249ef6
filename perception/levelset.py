r"""Level-set visibility on a Cartesian grid (Section 2.2.2, eq. 5-7).

The visible region of a vantage point is :math:`\{\Xi \ge 0\}` with the indicator of
eq. 3. On a grid we return a *distance-like* level-set function :math:`\phi`:

.. math::

    \phi(y) = \operatorname{sign}(\Xi(y))\,\min\bigl(|\Xi(y)|,\; d_h(y)\bigr),

where :math:`d_h(y)` is the Euclidean distance from the grid node ``y`` to the nearest
grid node on the other side (``scipy.ndimage.distance_transform_edt``) and ``sign(0) =
+1``. What "distance-like" means here (choice):

* the sign is exact: :math:`\phi \ge 0` exactly where :math:`\Xi \ge 0`;
* :math:`|\phi|` never exceeds the radial distance :math:`|\Xi|` to the shadow boundary
  along the ray, nor the grid distance to the other side, so it is an upper bound of the
  true distance to the shadow boundary up to one grid cell;
* across the shadow lines behind a horizon, where :math:`\Xi` itself jumps, :math:`\phi`
  is continuous up to one grid cell (both sides are within :math:`d_h \approx h` of it).

It is not an exact signed distance (no sub-cell redistancing); the paper's redistancing
[3] is replaced by this bound because the explored map only needs the sign, the union by
``max`` (eq. 7) and a continuous zero level set.

Grid convention: ``xs (nx,)`` and ``ys (ny,)`` are increasing, uniformly spaced node
coordinates in metres; arrays are ``(ny, nx)`` with ``phi[j, i]`` at ``(xs[i], ys[j])``.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from scipy.ndimage import distance_transform_edt

from perception.visibility import Visibility


def _check_axis(name: str, v: np.ndarray) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.ndim != 1 or a.shape[0] < 2:
        raise ValueError(f"{name} must be 1-D with at least 2 nodes, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] is {float(a[bad[0]])!r}: grid coordinates must be finite")
    step = np.diff(a)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        raise ValueError(f"{name}[{bad[0] + 1}] = {float(a[bad[0] + 1])!r} does not increase")
    h = (a[-1] - a[0]) / (a.shape[0] - 1)
    bad = np.flatnonzero(np.abs(step - h) > 1e-6 * h)
    if bad.size:
        raise ValueError(f"{name} is not uniformly spaced at index {bad[0] + 1}")
    return a


def grid_points(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``(ny * nx, 2)`` node coordinates in row-major ``(ny, nx)`` order."""
    X, Y = np.meshgrid(xs, ys)
    return np.column_stack((X.ravel(), Y.ravel()))


def visibility_xi(vis: Visibility, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``(ny, nx)`` indicator :math:`\\Xi` of eq. 3 at the grid nodes, metres."""
    xs = _check_axis("xs", xs)
    ys = _check_axis("ys", ys)
    return vis.xi(grid_points(xs, ys)).reshape(ys.shape[0], xs.shape[0])


def visible_mask(vis: Visibility, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``(ny, nx) bool``: grid nodes visible from ``vis`` (:math:`\\Xi \\ge 0`)."""
    return visibility_xi(vis, xs, ys) >= 0.0


def phi_from_xi(xi: np.ndarray, hx: float, hy: float) -> np.ndarray:
    """The distance-like ``phi`` of the module docstring from a gridded ``xi (ny, nx)``."""
    mask = xi >= 0.0
    if mask.all():
        d_in = np.full(mask.shape, np.inf)
        d_out = np.zeros(mask.shape)
    elif not mask.any():
        d_in = np.zeros(mask.shape)
        d_out = np.full(mask.shape, np.inf)
    else:
        d_in = distance_transform_edt(mask, sampling=(hy, hx))
        d_out = distance_transform_edt(~mask, sampling=(hy, hx))
    return np.where(mask, np.minimum(xi, d_in), -np.minimum(-xi, d_out))


def visibility_phi(vis: Visibility, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``(ny, nx)`` distance-like level-set visibility of ``vis`` on the grid, metres.

    ``>= 0`` exactly on the visible nodes; see the module docstring for the bounds.
    """
    xs = _check_axis("xs", xs)
    ys = _check_axis("ys", ys)
    xi = vis.xi(grid_points(xs, ys)).reshape(ys.shape[0], xs.shape[0])
    return phi_from_xi(xi, xs[1] - xs[0], ys[1] - ys[0])


def joint_phi(phis: Iterable[np.ndarray]) -> np.ndarray:
    """Joint visibility of several vantage points (eq. 7): the pointwise maximum."""
    stack = [np.asarray(p, dtype=np.float64) for p in phis]
    if not stack:
        raise ValueError("joint_phi needs at least one level-set array")
    shape = stack[0].shape
    for k, p in enumerate(stack):
        if p.shape != shape:
            raise ValueError(f"phis[{k}] has shape {p.shape}, expected {shape}")
    return np.maximum.reduce(stack)


def joint_visibility_phi(visibilities: Iterable[Visibility], xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """:func:`joint_phi` of :func:`visibility_phi` over several vantage points."""
    return joint_phi(visibility_phi(v, xs, ys) for v in visibilities)


def explored_mask(phi: np.ndarray) -> np.ndarray:
    """``bool`` mask of the explored (seen) region of a level-set map: ``phi >= 0``."""
    return np.asarray(phi) >= 0.0
