"""The way each robot came: a way back out of a pocket the map's grid cannot route from.

Reachability (:mod:`planning.work_left`) and paths (:func:`planning.free_space.free_path`)
are judged on the cells whose centres lie ``lambda`` from every reconstructed boundary
point, 4-connected. A straight move is judged on the segment itself
(:func:`planning.free_space.segment_is_safe`), so a robot can get through a gap a little
wider than ``2 lambda`` that no chain of cell centres passes (a cell centre can lie
``res / sqrt 2`` off the gap's middle line). Once through, the grid shows it in a pocket
cut off from the rest of the map: the work outside reads unreachable, and the run would
end ``unreachable`` with work its body can get to.

So every robot keeps its *trail*: the points it observed from and the waypoints it was
sent through, in order. The work it can reach is that of every component a point of its
trail lies in (:meth:`Trails.reach_points`), and when it can reach work only through its
trail it goes back along it (:meth:`Trails.way_back`), each leg checked again on the map as
it is now, to the latest point of the trail in a component that holds work.
"""

from __future__ import annotations

import numpy as np

from planning.explored_map import ExploredMap
from planning.free_space import free_path, segment_is_safe
from planning.work_left import reachable_components

#: Trail points closer than this to the one before them are not kept, metres.
MIN_SPACING_M = 1e-6
#: The way back keeps ``(1 - BACK_SLACK) lambda`` from seen boundary rather than ``lambda``:
#: boundary seen after the robot went by can show the gap it came through a little
#: narrower than it looked then (1.3 mm short of ``2 lambda`` on ``fig4c`` with the tank),
#: and a body's footprint lies well inside its buffer (the tank's by 5 cm).
BACK_SLACK = 0.1


class Trails:
    """The trail of each of ``n_robots`` robots (see the module docstring)."""

    def __init__(self, n_robots: int) -> None:
        self._pts: list[list[np.ndarray]] = [[] for _ in range(n_robots)]

    def add(self, robot: int, points: np.ndarray) -> None:
        """Append ``points (k, 2)`` metres to ``robot``'s trail (close repeats dropped)."""
        trail = self._pts[robot]
        for p in np.asarray(points, dtype=float).reshape(-1, 2):
            if not trail or float(np.hypot(*(p - trail[-1]))) > MIN_SPACING_M:
                trail.append(p.copy())

    def forget(self, robot: int) -> None:
        self._pts[robot] = []

    def points(self, robot: int) -> np.ndarray:
        """``(k, 2)`` ``robot``'s trail, oldest first, metres."""
        return np.array(self._pts[robot], dtype=float).reshape(-1, 2)

    def reach_points(self, robots: list[int], positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(points (m, 2), owner (m,))``: each of ``robots``' position (``positions (n,
        2)``, in that order: the first ``n`` rows) and then the points of their trails;
        ``owner`` is the index in ``robots`` each row belongs to."""
        rows = [np.asarray(positions, dtype=float).reshape(-1, 2)]
        owner = [np.arange(len(robots))]
        for i, r in enumerate(robots):
            t = self.points(r)
            rows.append(t)
            owner.append(np.full(t.shape[0], i))
        return np.vstack(rows), np.concatenate(owner).astype(np.int64)

    def way_back(self, emap: ExploredMap, robot: int, position: np.ndarray, lam: float,
                 wanted: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """``(goal (2,), waypoints (k, 2))`` back along ``robot``'s trail from
        ``position (2,)`` to its latest point whose traversable component
        (:func:`planning.work_left.reachable_components` on the map as it is now) is not
        the robot's own and holds one of the ``wanted (c, 2)`` cells; None when there is
        no such point or a leg cannot be made.

        Each leg is a safe segment at ``(1 - BACK_SLACK) lambda``, or else a path through
        free space; a trail point that boundary seen since lies within that of is asked
        only the clearance it has (the robot was there). The trail keeps the way back too
        once the robot is sent along it: consecutive points of a trail are always the
        ends of a leg it travelled.
        """
        trail = self.points(robot)
        wanted = np.asarray(wanted, dtype=np.int64).reshape(-1, 2)
        if trail.shape[0] == 0 or wanted.shape[0] == 0:
            return None
        # the components as the robot's own moves see them: only its cell added
        comp, (here,) = reachable_components(emap, np.asarray(position, dtype=float)[None, :], lam)
        cells = emap.cell_of(trail)
        labels = comp[cells[:, 0], cells[:, 1]]
        goals = set(int(v) for v in comp[wanted[:, 0], wanted[:, 1]]) - {0}
        back = [j for j in range(trail.shape[0] - 1, -1, -1) if labels[j] != here and labels[j] in goals]
        if not back:
            return None
        j = back[0]
        lam_back = (1.0 - BACK_SLACK) * lam
        legs = [np.asarray(position, dtype=float)]
        waypoints: list[np.ndarray] = []
        for p in trail[j:][::-1]:
            if float(np.hypot(*(p - legs[-1]))) <= MIN_SPACING_M:
                continue
            end = float(emap.clearance(p[None, :])[0])  # the robot was there: its clearance will do
            if segment_is_safe(emap, legs[-1], p, lam_back, end_clearance_m=end):
                waypoints.append(p)
            else:
                part = free_path(emap, legs[-1], p, lam_back, end_clearance_m=end)
                if part is None:
                    return None
                waypoints.extend(part)
            legs.append(p)
        if not waypoints:
            return None
        return trail[j].copy(), np.array(waypoints)
