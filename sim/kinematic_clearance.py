"""How far a kinematic body may drive or turn among the static obstacles (no pybullet here).

Worked out once a leg, when the body is sent to a new target, from the world's true
geometry (obstacle polygons, exact circles, the domain walls as exact lines), by the
compiled loops of :mod:`sim.kinematic_geometry` (a few microseconds a leg; the shapely
version of the lane's gap, :meth:`StaticClearance.drive_gap_shapely`, is their reference):

- :meth:`StaticClearance.drive_gap`: the distance from the front bumper to the nearest
  static obstacle or wall in the *lane* ahead (the band ``|lateral| <= lane`` from the
  bumper forward), the geometric twin of the controller's safety check on the LIDAR's
  returns (:mod:`sim.safety_kernel`). The nearest point of an obstacle in the band is a
  vertex of their intersection, so the gap is exact; the walls are a convex rectangle,
  which the band's front edge meets first at one of its two ends.
- :meth:`StaticClearance.turn_allowance`: how far the footprint may turn in place before
  it comes within the clearance of an obstacle or wall. When the disc that holds the
  footprint at every heading is clear, the whole turn; else the headings are tried in
  steps of :data:`TURN_STEP_RAD` (a corner of the default tank moves 0.85 mm a step) and
  the turn stops at the last clear one.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon

from sim.free_space import TELEPORT_CLEARANCE_M
from sim.kinematic_geometry import disc_clear, lane_gap_static, wall_ray
from worlds import World

#: Heading step (rad) of the sampled turn near an obstacle.
TURN_STEP_RAD = math.radians(0.25)


class StaticClearance:
    """The static part of a kinematic fleet's collision checks, for one world.

    Parameters
    ----------
    world : worlds.World
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self._geoms = [o.geometry for o in world.obstacles]
        self._tree = shapely.STRtree(self._geoms)
        x0, y0, x1, y1 = world.domain
        c = TELEPORT_CLEARANCE_M
        self._inner = shapely.box(x0 + c, y0 + c, x1 - c, y1 - c)
        # the compiled loops' arrays: ring edges tagged with their obstacle, exact circles
        starts, ends, owner, circles = [], [], [], []
        k = -1  # the obstacle (polygon) the edges belong to
        for ob in world.obstacles:
            if ob.circle is not None:
                circles.append(ob.circle)
                continue
            k += 1
            for poly in getattr(ob.geometry, "geoms", [ob.geometry]):
                for ring in (poly.exterior, *poly.interiors):
                    xy = np.asarray(ring.coords, dtype=float)
                    starts.append(xy[:-1])
                    ends.append(xy[1:])
                    owner.extend([k] * (len(xy) - 1))
        self._p = np.ascontiguousarray(np.concatenate(starts) if starts else np.empty((0, 2)))
        self._q = np.ascontiguousarray(np.concatenate(ends) if ends else np.empty((0, 2)))
        self._owner = np.asarray(owner, dtype=np.int64)
        self._n_owners = max(1, k + 1)
        self._circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        self._domain = np.asarray(world.domain, dtype=float)
        self._parity = np.zeros((self._n_owners, 2), dtype=bool)

    def drive_gap(self, x: float, y: float, yaw: float, half_length_m: float, lane_m: float,
                  reach_m: float) -> float:
        """Distance (m) from the front bumper to the nearest obstacle or wall in the lane.

        Parameters
        ----------
        x, y, yaw : float
            Body pose, metres and radians.
        half_length_m : float
            Body centre to front bumper, metres (0 for a point).
        lane_m : float
            Half width of the lane, metres.
        reach_m : float
            Length of the lane ahead of the bumper, metres: nothing beyond it counts.

        Returns
        -------
        float
            The least ``forward - half_length_m`` over the obstacles and walls in the lane
            (0 when one reaches the bumper), ``inf`` when the lane is clear.
        """
        return float(lane_gap_static(float(x), float(y), float(yaw), float(half_length_m),
                                     float(lane_m), float(reach_m), self._p, self._q, self._owner,
                                     self._n_owners, self._circles, self._domain, self._parity))

    def drive_gap_shapely(self, x: float, y: float, yaw: float, half_length_m: float,
                          lane_m: float, reach_m: float) -> float:
        """:meth:`drive_gap` by shapely on the obstacles' polygons (circles as polygons):
        the reference the compiled loop is tested against."""
        c, s = math.cos(yaw), math.sin(yaw)
        hl = half_length_m
        best = math.inf
        for lat in (-lane_m, lane_m):
            px, py = x + c * hl - s * lat, y + s * hl + c * lat
            best = min(best, wall_ray(px, py, c, s, *self.world.domain))
        far = min(reach_m, best)
        if not self._geoms or far <= 0.0:
            return best if best <= reach_m else math.inf
        box = [(hl, lane_m), (hl + far, lane_m), (hl + far, -lane_m), (hl, -lane_m)]
        lane = Polygon([(x + c * bx - s * by, y + s * bx + c * by) for bx, by in box])
        for k in self._tree.query(lane, predicate="intersects"):
            part = self._geoms[int(k)].intersection(lane)
            if part.is_empty:
                continue
            xy = shapely.get_coordinates(part.boundary if part.geom_type != "Point" else part)
            if len(xy):
                ahead = (xy[:, 0] - x) * c + (xy[:, 1] - y) * s - hl
                best = min(best, max(0.0, float(ahead.min())))
        return best if best <= reach_m else math.inf

    def turn_allowance(self, x: float, y: float, yaw: float, turn_rad: float,
                       half_length_m: float, half_width_m: float) -> float:
        """How far (rad, magnitude) a footprint at ``(x, y, yaw)`` may turn by ``turn_rad``
        (signed) before it comes within :data:`~sim.free_space.TELEPORT_CLEARANCE_M` of an
        obstacle or leaves the domain by it; ``abs(turn_rad)`` when nothing is in the way."""
        total = abs(turn_rad)
        radius = math.hypot(half_length_m, half_width_m)
        if total == 0.0 or radius == 0.0:
            return total
        # the disc that holds the footprint at any heading
        if disc_clear(float(x), float(y), radius, 2 * TELEPORT_CLEARANCE_M, self._p, self._q,
                      self._circles, self._domain):
            return total
        steps = np.arange(1, math.ceil(total / TURN_STEP_RAD) + 1) * TURN_STEP_RAD
        steps[-1] = total
        yaws = yaw + math.copysign(1.0, turn_rad) * steps
        cs, sn = np.cos(yaws), np.sin(yaws)
        bx = np.array([half_length_m, -half_length_m, -half_length_m, half_length_m])
        by = np.array([half_width_m, half_width_m, -half_width_m, -half_width_m])
        px = x + cs[:, None] * bx - sn[:, None] * by
        py = y + sn[:, None] * bx + cs[:, None] * by
        polys = shapely.polygons(np.stack((px, py), axis=-1))
        bad = ~shapely.contains(self._inner, polys)
        if self._geoms:
            hit, _ = self._tree.query(polys, predicate="dwithin", distance=TELEPORT_CLEARANCE_M)
            bad[hit] = True
        first = int(np.argmax(bad)) if bad.any() else -1
        if first < 0:
            return total
        return 0.0 if first == 0 else float(steps[first - 1])
