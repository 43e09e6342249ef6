"""The two sides of a horizon and the tests of whether other scans have shown them.

A horizon found from vantage ``x`` hides the occluder's own surface going on behind its
occluding point ``near`` and the shadow it casts next to the far point; the functions here
say which boundary points seen from elsewhere lie on those hidden sides
(:func:`hidden_points`, :func:`ahead_points`, :func:`seen_from_outside`), how deep the joint
map's shadow reaches between a horizon and the hidden surface seen nearest it
(:func:`gap_depth`), and where to probe behind a horizon (:func:`probe_point`). How the
book of horizons combines them is in :mod:`planning.side_tests`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from perception import wrap_angle

if TYPE_CHECKING:
    from perception import Horizon, Visibility
    from planning.explored_map import ExploredMap


def bin_width(vis: Visibility) -> float:
    """The polar bin width of ``vis``, radians (``2 pi / m`` for its ``m`` uniform bins)."""
    return 2.0 * math.pi / max(int(np.asarray(vis.theta).shape[0]), 1)


def is_grazing(vis: Visibility, horizon: Horizon, *, tol_m: float) -> bool:
    """Whether an edge hides nothing: a flat surface seen edge-on, or a concave turn.

    The edge detector of eq. 4 flags any steep jump of ``rho``. A straight wall seen almost
    edge-on jumps steeply between neighbouring bins (often several times in a row), and so
    does a concave corner of the room seen obliquely, although nothing lies hidden behind
    either. With ``prev`` the sample before the occluding point ``near`` on its piece, the
    edge is dismissed when the far point lies within ``tol_m + 0.05 |far - near|`` of the line
    ``prev -> near`` (the surface simply goes on) or on the observer's side of it (the surface
    turns towards the observer). A piece of a single sample is tested against the far side
    instead: ``near`` on the line through the far point and the next far sample. A true
    occluder fails the test: past a convex horizon the near piece turns away from the
    observer, so the far surface lies beyond the line, away from the observer.
    """
    if horizon.far is None:
        return False
    m = int(np.asarray(vis.theta).shape[0])
    piece = getattr(vis, "piece", None)
    if piece is None:
        return False
    piece = np.asarray(piece)
    orig = np.asarray(vis.originators, dtype=float)
    side = int(horizon.side)
    i0 = int(horizon.index)
    near = np.asarray(horizon.near, dtype=float)
    far = np.asarray(horizon.far, dtype=float)
    origin = np.asarray(vis.origin, dtype=float)
    jump = float(np.hypot(*(far - near)))
    prev = (i0 + side) % m
    if piece[prev] == piece[i0] and np.all(np.isfinite(orig[prev])):
        t = near - orig[prev]
        n = float(np.hypot(*t))
        if n > 1e-9:
            normal = np.array([-t[1], t[0]]) / n
            s_far = float((far - near) @ normal)
            s_obs = float((origin - near) @ normal)
            if abs(s_far) < tol_m + 0.05 * jump:
                return True
            return s_far * s_obs > 0
    j = (i0 - 2 * side) % m
    if np.all(np.isfinite(orig[j])):
        t = orig[j] - far
        n = float(np.hypot(*t))
        if n > 1e-9:
            normal = np.array([-t[1], t[0]]) / n
            return abs(float((near - far) @ normal)) < tol_m + 0.05 * jump
    return False


def probe_point(vis: Visibility, horizon: Horizon, tol_m: float) -> np.ndarray:
    """``(2,)`` a point just behind the horizon on its grazing ray, metres.

    ``2 (|near - origin| dtheta + tol_m)`` past ``near`` along the ray from the vantage point.
    When it lies outside the arena, the occluding point is on an arena wall seen edge-on.
    """
    origin = np.asarray(vis.origin, dtype=float)
    near = np.asarray(horizon.near, dtype=float)
    ray = near - origin
    rng = max(float(np.hypot(*ray)), 1e-12)
    a = 2.0 * (rng * bin_width(vis) + tol_m)
    return near + a * ray / rng


def _angle_between(a: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """``(k,)`` bool: angles ``a`` lie on the short arc from ``lo`` to ``hi`` (either order)."""
    span = float(wrap_angle(hi - lo))
    rel = wrap_angle(np.asarray(a, dtype=float) - lo)
    return (rel * np.sign(span) >= 0) & (np.abs(rel) <= abs(span))


def hidden_side_seen(vis: Visibility, horizon: Horizon, points: np.ndarray, radius_m: float,
                     tol_m: float, centre: np.ndarray | None = None) -> bool:
    """Whether some of ``points`` (seen from elsewhere) lie hidden behind ``horizon``.

    A point ``q`` within ``radius_m`` of ``centre`` (default the occluding point ``near``;
    the far point for the cast shadow) counts when either

    * ``Xi(q) < -tol_m`` for the visibility the horizon was found in (plainly in its
      shadow), or
    * its bearing lies in the gap between the bearings of ``near`` and of the far point
      (or of the neighbouring bin when the edge opens onto no return) and it is farther than
      ``|near - origin| + tol_m``: behind the occluding point, in the bin where binned
      ``rho`` cannot resolve the jump. The hidden surface of a smooth occluder seen from
      afar crowds into exactly that gap.
    """
    return hidden_points(vis, horizon, points, radius_m, tol_m, centre).shape[0] > 0


def hidden_points(vis: Visibility, horizon: Horizon, points: np.ndarray, radius_m: float,
                  tol_m: float, centre: np.ndarray | None = None) -> np.ndarray:
    """``(j, 2)`` those of ``points (k, 2)`` that :func:`hidden_side_seen` counts, metres."""
    if points.shape[0] == 0:
        return points.reshape(0, 2)
    origin = np.asarray(vis.origin, dtype=float)
    near = np.asarray(horizon.near, dtype=float)
    c = near if centre is None else np.asarray(centre, dtype=float)
    close = points[np.hypot(*(points - c).T) <= radius_m]
    if close.shape[0] == 0:
        return close
    shadowed = np.asarray(vis.xi(close), dtype=float) < -tol_m
    a_near = math.atan2(near[1] - origin[1], near[0] - origin[0])
    if horizon.far is not None:
        far = np.asarray(horizon.far, dtype=float)
        a_far = math.atan2(far[1] - origin[1], far[0] - origin[0])
    else:
        a_far = a_near - int(horizon.side) * bin_width(vis)
    d = close - origin
    bearing = np.arctan2(d[:, 1], d[:, 0])
    behind = np.hypot(d[:, 0], d[:, 1]) > float(np.hypot(*(near - origin))) + tol_m
    return close[shadowed | (behind & _angle_between(bearing, a_near, a_far))]


def seen_from_outside(vis: Visibility, horizon: Horizon, points: np.ndarray,
                      seers: np.ndarray) -> np.ndarray:
    """``(k,)`` bool: which of ``points (k, 2)``, near the horizon's occluding point, were
    seen (from ``seers (k, 2)``) from outside the surface the hidden side would continue.

    The hidden surface behind a horizon starts tangent to the grazing ray with its outward
    normal ``n`` across the ray on the free side (away from the occluder), and turns by
    ``kappa s`` at ``s`` along it (the horizon's curvature). A boundary point at ``q``
    belongs to it only if its vantage point lies on the outward side there,
    ``(seer - q) . n(s) > 0`` with ``n(s) = cos(kappa s) n + sin(kappa s) u`` (``u`` along
    the ray, ``s = |q - near|``, turning at most a right angle). Surface seen from inside
    is something else near the occluding point: the other face of a wall too thin to tell
    apart from it (a spiral's arm seen from inside the spiral).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    seers = np.asarray(seers, dtype=float).reshape(-1, 2)
    near = np.asarray(horizon.near, dtype=float)
    ray = near - np.asarray(vis.origin, dtype=float)
    u = ray / max(float(np.hypot(*ray)), 1e-12)
    # the occluding piece lies counter-clockwise of the jump when side > 0: free is clockwise
    n = np.array([u[1], -u[0]]) if int(horizon.side) > 0 else np.array([-u[1], u[0]])
    kappa = abs(float(horizon.curvature)) if math.isfinite(float(horizon.curvature)) else 0.0
    turn = np.minimum(kappa * np.hypot(*(points - near).T), 0.5 * math.pi)
    normals = np.cos(turn)[:, None] * n + np.sin(turn)[:, None] * u
    return np.einsum("ij,ij->i", seers - points, normals) > 0.0


def ahead_points(vis: Visibility, near: np.ndarray, points: np.ndarray, margin_m: float = 0.0) -> np.ndarray:
    """``(j, 2)`` those of ``points (k, 2)`` (seen from elsewhere) that lie more than
    ``margin_m`` beyond the occluding point ``near (2,)`` along the grazing ray from the
    vantage point of ``vis``, metres.

    Past a smooth occluder's horizon its surface runs on tangent to the grazing ray, so
    the hidden surface right behind the occluding point lies ahead along the ray but
    hardly inside the shadow (by ``s^2 kappa / 2`` at ``s`` from it): :func:`hidden_points`,
    which asks for a depth above the noise, misses its first centimetres. The surface on
    the observer's side of the occluding point lies behind it along the ray. The margin
    (the shadow tolerance: range noise is largely along the ray near a tangent) keeps
    noisy returns of the visible side next to the occluding point out.
    """
    if points.shape[0] == 0:
        return points.reshape(0, 2)
    near = np.asarray(near, dtype=float)
    ray = near - np.asarray(vis.origin, dtype=float)
    ray = ray / max(float(np.hypot(*ray)), 1e-12)
    return points[(points - near) @ ray > margin_m]


def gap_depth(emap: ExploredMap, near: np.ndarray, hidden: np.ndarray, n: int = 9) -> float:
    """How deep the joint map's shadow reaches between a horizon and the hidden surface
    seen nearest it, metres: ``-min max_j Xi_j`` over ``n`` points strictly inside the
    chord from ``near (2,)`` to the point of ``hidden (k, 2)`` closest to it (0 when
    ``hidden`` is empty), with each ``Xi_j`` of the binned ``rho`` (eq. 2 and 3,
    :meth:`ExploredMap.xi_binned`: one compiled pass over every observation, so the test
    costs the same at step 400 as at step 25; it differs from the ENO interpolant within a
    bin of a jump only, inside :meth:`EdgeBook.gap_tol`).

    On a convex occluder the chord runs just inside the surface it spans (by the sagitta,
    ``g^2 kappa / 8``: under a centimetre for the gaps met here), so when some scan has
    shown that stretch of surface the chord lies within about a bin of the seen region;
    when none has, the chord lies in the shadow of every scan.
    """
    if hidden.shape[0] == 0:
        return 0.0
    near = np.asarray(near, dtype=float)
    d = np.hypot(*(hidden - near).T)
    q = hidden[int(np.argmin(d))]
    t = np.linspace(0.0, 1.0, n + 2)[1:-1, None]
    return max(0.0, -float(np.min(emap.xi_binned(near + (q - near) * t))))


#: How many standard deviations of the sensor's range noise a boundary point must lie inside
#: a horizon's shadow to count as hidden surface (:meth:`EdgeBook.shadow_tol`).
SHADOW_TOL_SIGMAS = 4.0
#: The noise term of :meth:`EdgeBook.shadow_tol` stops at this fraction of ``probe_m``:
#: hidden surface is looked for within ``probe_m`` of the horizon, and a tolerance near
#: that radius leaves it no room.
#:
#: Both measured with ``fleet run``'s defaults, seeds 0-11, boundary coverage at the end
#: (mean / worst) and vantage points in all (mean), ``fig7`` then ``fig8``:
#:
#: ====================  ===================================  ===================================
#: shadow tolerance      ``rplidar`` (2 mm + 1 %, 1080 beams)  ``limited`` (1 cm + 2 %, 60 beams)
#: ====================  ===================================  ===================================
#: 2 cm alone            0.951 / 0.754, 12.4; 0.990 / 0.952,   0.999 / 0.983, 12.8; 0.990 / 0.960,
#:                       11.4                                  14.4
#: 3 sigma, no cap       0.985 / 0.832, 13.5; 0.994 / 0.984,   0.999 / 0.987, 24.7; 0.999 / 0.988,
#:                       11.8                                  49.8
#: 4 sigma, no cap       1.000 / 0.997, 13.6; 0.994 / 0.983,   1.000 / 1.000, 40.3; 1.000 / 1.000,
#:                       12.2                                  99.5
#: 4 sigma, cap 1/2      1.000 / 0.997, 13.6; 0.994 / 0.983,   1.000 / 1.000, 20.9; 0.996 / 0.975,
#:                       12.2                                  25.9
#: 4 sigma, cap 1/4 *    1.000 / 0.997, 13.3; 0.994 / 0.984,   1.000 / 1.000, 16.4; 1.000 / 0.998,
#:                       12.2                                  18.8
#: 4 sigma, cap 0.15     0.981 / 0.847, 13.0; 0.993 / 0.984,   1.000 / 1.000, 14.8; 1.000 / 1.000,
#:                       12.2                                  15.6
#: ====================  ===================================  ===================================
#:
#: (``*``: the default.) Four sigma capped at a quarter of the probe (5 cm with the fleet's
#: 0.2 m) is the least that keeps the worst ``rplidar`` run from missing surface; it costs
#: 7 % more vantage points there and 28-31 % with the coarse ``limited`` sensor, whose worst
#: runs it takes from 0.983 and 0.960 to 1.000 and 0.998. On seeds 12-23, not used to
#: choose it (2 cm alone, then the default; ``ideal`` has no noise and is not affected):
#: ``rplidar`` on ``fig7`` 0.938 / 0.826 then 0.982 / 0.860, ``fig4a`` 0.897 / 0.689 then
#: 1.000 / 1.000, ``fig5`` 0.677 then 0.793 (``ideal``: 0.733) for 26.5 vantage points
#: instead of 13.9, ``platform`` 0.846 then 0.865 (``ideal``: 0.878); ``limited`` on
#: ``fig8`` 0.983 / 0.834 then 1.000 / 0.994, ``fig4a`` 0.974 / 0.720 then 0.998 / 0.974.
SHADOW_TOL_PROBE_FRACTION = 0.25
