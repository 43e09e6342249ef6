"""Whether the hidden sides of a listed horizon have been seen: the tests of
:class:`planning.edge_book.EdgeBook`, kept apart from its bookkeeping.

When is a horizon "seen"? A horizon found from vantage ``x`` hides two pieces of surface:
the occluder's own surface going on behind its occluding point ``near``, and the shadow it
casts on the far surface next to the far point (the *cast horizon*). The near side counts
as seen once surface seen from another vantage point starts just beyond ``near``: within
:meth:`SideTests.near_gap` of it (the closest a binned scan samples an occluder to its own
tangent) lies a boundary point from elsewhere that is hidden from ``x``
(:func:`~planning.horizon_sides.hidden_points`: deeper in its shadow than the range noise can put a point,
:meth:`SideTests.shadow_tol`) or ahead of ``near`` along the grazing ray
(:func:`~planning.horizon_sides.ahead_points`: the start of a smooth occluder's hidden surface, too shallow for
the first test). The far side counts as seen once some
vantage point has reconstructed boundary points within ``probe_m`` of ``far`` that lie
hidden from ``x`` and the stretch between the far point
and the hidden surface seen nearest it is no deeper in the joint map's shadow than a bin can
resolve (:func:`~planning.horizon_sides.gap_depth`, :meth:`SideTests.gap_tol`): within ``probe_m`` of the far point
there may be seen surface that is not the shadow's continuation at all (the other face of a
wall thinner than ``probe_m``, whose chord to the far point runs through the wall, deep in
every scan's shadow). The near side counts as seen when a probe on the grazing ray just
behind ``near`` (:func:`~planning.horizon_sides.probe_point`) lies outside the arena (a wall of the arena seen
edge-on hides nothing; then the whole horizon counts as seen), the far side when there is
no far point or it lies outside. That is the paper's "remove those edges from L that are
currently visible" and, for several observers, "exclude those theta_{j,k} for which
Xi >= 0", asked of the hidden surface next to the horizon rather than of a single point: a
free-space probe behind a horizon can be visible from far away while the surface right
behind the horizon is not (a probe on the tangent ray of a disc is seen from the front of
the disc), or lie inside the occluder and never be seen at all.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from planning.horizon_sides import (
    SHADOW_TOL_PROBE_FRACTION,
    ahead_points,
    bin_width,
    gap_depth,
    hidden_points,
    probe_point,
    seen_from_outside,
)

if TYPE_CHECKING:
    from perception import Horizon, Visibility
    from planning.explored_map import ExploredMap


class SideTests:
    """The side tests of a book of horizons (see the module docstring).

    A mixin: the class using it provides ``emap`` (the explored map), ``probe_m``,
    ``shadow_tol_m``, ``shadow_tol_sigmas``, ``near_gap_m`` and ``on_body``, documented on
    :class:`planning.edge_book.EdgeBook`.
    """

    emap: ExploredMap
    probe_m: float
    shadow_tol_m: float
    shadow_tol_sigmas: float
    near_gap_m: float | None
    on_body: Callable[[Visibility, np.ndarray], np.ndarray] | None

    def _sides_seen(self, vis: Visibility, horizon: Horizon, near_pts: np.ndarray,
                    far_pts: np.ndarray, near_seers: np.ndarray) -> tuple[bool, bool]:
        """``(near side seen, cast shadow seen)`` given candidate points around each, and
        the vantage point each of ``near_pts`` was seen from (``near_seers (k, 2)``)."""
        near = np.asarray(horizon.near, dtype=float)
        probe = probe_point(vis, horizon, self.shadow_tol_m)
        if not bool(self.emap.in_bounds(np.array([near, probe])).all()):
            return True, True  # an arena wall seen edge-on hides nothing
        tol = self.shadow_tol(vis, near)
        outside = near_pts[seen_from_outside(vis, horizon, near_pts, near_seers)]
        start = np.vstack((hidden_points(vis, horizon, outside, self.probe_m, tol),
                           ahead_points(vis, near, outside, tol)))
        near_ok = start.shape[0] > 0 and float(np.min(np.hypot(*(start - near).T))) <= self.near_gap(vis, horizon)
        if horizon.far is None or not bool(self.emap.in_bounds(np.asarray(horizon.far)[None, :])[0]):
            far_ok = True
        else:
            far = np.asarray(horizon.far, dtype=float)
            hidden_far = hidden_points(vis, horizon, far_pts, self.probe_m, self.shadow_tol(vis, far), centre=far)
            far_ok = hidden_far.shape[0] > 0 and gap_depth(self.emap, far, hidden_far) <= self.gap_tol(vis)
        return near_ok, far_ok

    def shadow_tol(self, vis: Visibility, point: np.ndarray) -> float:
        """How deep in the shadow of ``vis`` a boundary point near ``point (2,)`` must lie
        to count as hidden surface, metres: ``shadow_tol_m``, or ``shadow_tol_sigmas``
        standard deviations of the sensor's range noise at the range of ``point`` from the
        vantage point of ``vis`` (at most :data:`~planning.horizon_sides.SHADOW_TOL_PROBE_FRACTION` of
        ``probe_m``) when that is larger.

        Why the noise: a noisy scan places points up to a few standard deviations behind
        the surface they lie on, and the denoised ``rho`` of ``vis`` sits on the surface;
        with a fixed tolerance below the noise, a later scan of the surface right next to a
        horizon (from the same place, even) shows such points "behind" it, and the horizon
        counts as explored while its hidden side is not. On ``fig7`` with the ``rplidar``
        noise (``sigma = 2 mm + 1 %`` of the range), 6 runs of 16 ended with under 95 % of
        the boundary seen (75 % at worst) with the 2 cm tolerance alone; see
        :data:`~planning.horizon_sides.SHADOW_TOL_PROBE_FRACTION` for the figures of the default.
        """
        cfg = vis.config
        sigma = cfg.noise_sigma_m + cfg.noise_sigma_rel * float(np.hypot(*(np.asarray(point) - vis.origin)))
        noise = min(self.shadow_tol_sigmas * sigma, SHADOW_TOL_PROBE_FRACTION * self.probe_m)
        return max(self.shadow_tol_m, noise)

    def near_gap(self, vis: Visibility, horizon: Horizon) -> float:
        """How far from the occluding point the nearest surface seen from elsewhere behind
        it (hidden from the horizon's vantage point, or ahead along its grazing ray: the
        module docstring) may lie for the near side to count as seen, metres:
        ``near_gap_m`` if given, else ``sqrt(2 rho dtheta / |kappa|)`` (at least the map's
        cell size, at most ``probe_m``) for a horizon of curvature ``kappa`` at range
        ``rho`` seen with bins of ``dtheta``.

        Why a length as well as :meth:`gap_tol`'s depth: between the tangent points of two
        views of a convex occluder the chord runs inside the surface by only its sagitta,
        so the depth test passes a stretch that neither view saw. On the Fig. 5 worlds
        (seeds 0-29, point observer) the depth test alone finished runs with up to 2 % of
        the boundary unseen, in pieces of 2-14 cm next to such tangents. Why that length:
        a ray passing a disc of radius ``1/kappa`` one bin (``rho dtheta``) off its tangent
        meets it ``sqrt(2 rho dtheta / kappa)`` along the surface from the tangent point, so
        no view samples its occluder closer to its own tangent than that; nearer
        surface is as seen as binned scans can make it (5.9 cm for the Fig. 5 blobs at 1.5 m
        with 1080 bins, every run then at >= 99.2 % of the boundary).
        """
        if self.near_gap_m is not None:
            return float(self.near_gap_m)
        res = self.emap.resolution_m
        kappa = abs(float(horizon.curvature))
        if not math.isfinite(kappa) or kappa < 1e-6:
            return res
        rho = float(np.hypot(*(np.asarray(horizon.near, dtype=float) - vis.origin)))
        return min(self.probe_m, max(res, math.sqrt(2.0 * rho * bin_width(vis) / kappa)))

    def gap_tol(self, vis: Visibility) -> float:
        """How deep a shadow between a horizon and the hidden surface seen nearest it may
        be and still count as seen (:func:`~planning.horizon_sides.gap_depth`), metres: one bin arc at the arena's
        diagonal plus ``shadow_tol_m``.

        A binned visibility function cannot resolve a shadow thinner than a bin: a sliver
        that deep lies in the bin of the occluding point, behind it, in every scan that
        comes near it, and is as seen as the map can make it. A deeper shadow is surface
        that no scan has shown, although scans from either side of it may each have seen
        hidden surface of the other's horizon close by (one stopped at its own horizon,
        another at the shadow of a third obstacle).
        """
        return bin_width(vis) * self.emap.diagonal + self.shadow_tol_m

    def _body_sides(self, vis: Visibility, horizon: Horizon) -> tuple[bool, bool]:
        """``(near is a body return, far is a body return)``."""
        if self.on_body is None:
            return False, False
        far = horizon.far
        pts = [np.asarray(horizon.near, dtype=float)]
        if far is not None:
            pts.append(np.asarray(far, dtype=float))
        flags = np.asarray(self.on_body(vis, np.array(pts)), dtype=bool)
        return bool(flags[0]), bool(flags[1]) if far is not None else False

    def _sides_seen_around(self, vis: Visibility, horizon: Horizon, own: int | None) -> tuple[bool, bool]:
        """:meth:`_sides_seen` against the map's boundary within ``probe_m`` of the horizon's
        near and far points, the points of observation ``own`` left out."""
        around_near, seers = self.emap.boundary_near_seen_from(np.asarray(horizon.near, dtype=float),
                                                               self.probe_m, exclude=own)
        around_far = (self.emap.boundary_near(np.asarray(horizon.far), self.probe_m, exclude=own)
                      if horizon.far is not None else np.zeros((0, 2)))
        return self._sides_seen(vis, horizon, around_near, around_far, seers)

    def _room_to_hide_sides(self, h: Horizon, near_seen: bool, far_seen: bool) -> bool:
        """:meth:`_room_to_hide` for horizon ``h`` with the sides seen so far."""
        if not near_seen and self.emap.open_unknown_near(np.asarray(h.near, dtype=float), self.probe_m):
            return True
        return not far_seen and h.far is not None \
            and self.emap.open_unknown_near(np.asarray(h.far, dtype=float), self.probe_m)
