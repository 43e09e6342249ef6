"""Horizons: the edges of the visibility function with what Algorithm 1 needs of them.

An edge between bins ``i`` and ``i + 1`` (eq. 4, see :mod:`perception.edges`) is a place
where the visible surface stops: the *near* side is the occluding surface (smaller range),
the *far* side is what shows behind it (another surface, or free space up to the sensor
range when the jump goes to "no return").

================  ======================================================================
field             meaning
================  ======================================================================
``theta``         world angle of the near point, rad in ``[-pi, pi)`` (the last sample of
                  the occluding piece, so ``rho(theta) = near_range``)
``index``         the near-side bin next to the edge
``near``          ``(2,)`` world point of the occluding surface at the edge, metres
``far``           ``(2,)`` first world point of the far surface, or ``None`` when the edge
                  opens onto no return
``side``          ``+1`` when the occluding piece lies counter-clockwise of the jump
                  (at larger angles), ``-1`` when it lies clockwise
``curvature``     curvature of the near piece next to the edge, 1/m, convex positive:
                  the median over ``horizon_curvature_nodes`` samples of the piece after
                  skipping the ``horizon_curvature_skip`` samples nearest the edge (there
                  the view grazes the surface, ``rho_theta`` blows up and the one-sided
                  stencils are least accurate, Appendix A); a short piece uses what it
                  has; 0 when the piece has fewer than three samples or ENO order 1
``opens_to_free`` the far side is no return
``near_range``    ``|near - origin|``, metres
``far_range``     range of the far side, metres (the maximum range ``M`` when free)
``boundary_theta`` world angle of the bin boundary where the jump is, rad
================  ======================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from perception.binning import DATA, FILLED, TWO_PI


@dataclass(frozen=True, slots=True, eq=False)
class Horizon:
    """One horizon; see the module table for the fields."""

    theta: float
    index: int
    near: np.ndarray
    far: np.ndarray | None
    side: int
    curvature: float
    opens_to_free: bool
    near_range: float
    far_range: float
    boundary_theta: float

    def __post_init__(self) -> None:
        if self.side not in (-1, 1):
            raise ValueError(f"Horizon.side must be +1 or -1, got {self.side!r}")
        if (self.far is None) != self.opens_to_free:
            raise ValueError("Horizon.far must be None exactly when the edge opens to free space")

    @property
    def normal(self) -> np.ndarray:
        """``(2,)`` unit outer normal of the occluder at the horizon (eq. 29).

        Perpendicular to the view direction, pointing away from the occluding piece:
        clockwise of the view direction when ``side = +1``, counter-clockwise otherwise.
        """
        c, s = math.cos(self.theta), math.sin(self.theta)
        return np.array([s, -c]) if self.side > 0 else np.array([-s, c])


@numba.njit(cache=True)
def horizon_table(ox, oy, rho, state, node_angle, edge, piece, kappa, max_range, n_curv, n_skip):
    """``(k, 12)`` float64, one row per edge, by bin: ``theta``, ``near`` (2), ``far``
    (2, NaN where the edge opens onto no return), ``curvature``, ``near_range``,
    ``far_range``, ``boundary_theta``, then ``index``, ``side`` and ``opens_to_free``
    (integers, exact in float64). One table rather than ten arrays: the fused pipeline
    returns it as it is (one allocation, one array to box)."""
    m = rho.shape[0]
    d = TWO_PI / m
    n_e = 0
    for i in range(m):
        if edge[i]:
            n_e += 1
    out = np.empty((n_e, 12))
    n_buf = n_curv + n_skip
    buf = np.empty(n_buf)
    k = 0
    for i in range(m):
        if not edge[i]:
            continue
        j = i + 1 if i + 1 < m else 0
        di = state[i] == DATA or state[i] == FILLED
        dj = state[j] == DATA or state[j] == FILLED
        if di and dj:
            near_is_j = rho[j] < rho[i]
        else:
            near_is_j = dj
        if near_is_j:
            nb, fb, step = j, i, 1
        else:
            nb, fb, step = i, j, -1
        # Walk into the near piece: first node, then the curvature samples.
        pid = piece[nb]
        b = nb
        first = -1
        n_found = 0
        for _ in range(m):
            if piece[b] != pid:
                break
            if state[b] == DATA:
                if first < 0:
                    first = b
                if n_found < n_buf and np.isfinite(kappa[b]):
                    buf[n_found] = kappa[b]
                    n_found += 1
                if n_found >= n_buf:
                    break
            b += step
            if b >= m:
                b = 0
            elif b < 0:
                b = m - 1
        if first >= 0:
            a = node_angle[first]
        else:
            a = -math.pi + (nb + 0.5) * d
        r = rho[first] if first >= 0 else rho[nb]
        out[k, 0] = a
        out[k, 1] = ox + r * math.cos(a)
        out[k, 2] = oy + r * math.sin(a)
        out[k, 6] = r
        out[k, 9] = nb
        out[k, 10] = step
        curv = 0.0
        if n_found >= 1:
            lo = n_skip if n_found > n_skip else 0
            # Median of buf[lo:n_found] by insertion sort in place (a handful of values).
            for a_i in range(lo + 1, n_found):
                key = buf[a_i]
                q = a_i - 1
                while q >= lo and buf[q] > key:
                    buf[q + 1] = buf[q]
                    q -= 1
                buf[q + 1] = key
            cnt = n_found - lo
            mid = lo + cnt // 2
            curv = buf[mid] if cnt % 2 == 1 else 0.5 * (buf[mid - 1] + buf[mid])
        out[k, 5] = curv
        bound = -math.pi + (i + 1) * d
        out[k, 8] = bound - TWO_PI if bound >= math.pi else bound
        if not (state[fb] == DATA or state[fb] == FILLED):
            out[k, 3] = np.nan
            out[k, 4] = np.nan
            out[k, 7] = max_range
            out[k, 11] = 1.0
        else:
            fpid = piece[fb]
            b = fb
            ffirst = -1
            for _ in range(m):
                if piece[b] != fpid:
                    break
                if state[b] == DATA:
                    ffirst = b
                    break
                b -= step
                if b >= m:
                    b = 0
                elif b < 0:
                    b = m - 1
            if ffirst >= 0:
                fa = node_angle[ffirst]
                fr = rho[ffirst]
            else:
                fa = -math.pi + (fb + 0.5) * d
                fr = rho[fb]
            out[k, 3] = ox + fr * math.cos(fa)
            out[k, 4] = oy + fr * math.sin(fa)
            out[k, 7] = fr
            out[k, 11] = 0.0
        k += 1
    return out


_HORIZON_FIELDS = ("theta", "index", "near", "far", "side", "curvature", "opens_to_free", "near_range",
                   "far_range", "boundary_theta")


def horizons_from_table(table: np.ndarray) -> tuple[Horizon, ...]:
    """Horizon objects from the ``(k, 12)`` table of :func:`horizon_table`.

    ``near``/``far`` are read-only views of its rows (columns 1-2 and 3-4). The table
    gives ``side`` in ``{-1, +1}`` and a far point exactly where the edge does not open
    to free space, so the objects are filled through their slots without re-running
    ``Horizon.__post_init__`` (half the cost of a horizon, which a planner pays for every
    scan).
    """
    ints = table[:, 9:12].astype(np.int64)
    index, side, free = ints[:, 0], ints[:, 1], ints[:, 2] != 0
    theta, curv, near_r, far_r, bound = (table[:, c] for c in (0, 5, 6, 7, 8))
    near, far = table[:, 1:3], table[:, 3:5]
    near.setflags(write=False)
    far.setflags(write=False)
    cols = (theta.tolist(), index.tolist(), side.tolist(), curv.tolist(), free.tolist(),
            near_r.tolist(), far_r.tolist(), bound.tolist())
    s_theta, s_index, s_near, s_far, s_side, s_curv, s_free, s_nr, s_fr, s_bd = (
        Horizon.__dict__[name].__set__ for name in _HORIZON_FIELDS
    )
    new = object.__new__
    out = []
    for k, (t, i, sd, cv, fr, nr, frr, bd) in enumerate(zip(*cols)):
        h = new(Horizon)
        s_theta(h, t)
        s_index(h, i)
        s_near(h, near[k])
        s_far(h, None if fr else far[k])
        s_side(h, sd)
        s_curv(h, cv)
        s_free(h, fr)
        s_nr(h, nr)
        s_fr(h, frr)
        s_bd(h, bd)
        out.append(h)
    return tuple(out)
