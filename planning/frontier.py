"""Frontier-based exploration baseline (after Yamauchi 1997).

Every step goes to see the nearest unknown space next to known free space: the frontier
of :mod:`planning.work_left` (free cells beside open unknown cells, clustered), from the
traversable cell that shows the most of a cluster for the shortest path through known
free space (:mod:`planning.cover`). Frontier cells still unknown-adjacent after a robot has
observed from where it was sent to see them are tried and not offered again (they cannot be
seen from where the body can go). Exploration ends when no reachable cluster is left.

Yamauchi's robot drives to the frontier itself; here the vantage point may be any
traversable cell with a straight line of free cells to the frontier, which is what a range
sensor needs and what lets a body of buffer ``lambda`` see into gaps it cannot enter.
"""

from __future__ import annotations

from planning.fleet_base import BaselinePlanner
from planning.types import Decision


class FrontierPlanner(BaselinePlanner):
    """Frontier exploration; see the module docstring."""

    def _finished(self) -> bool:
        return not self._has_reachable_work()

    def _decide(self, r: int) -> Decision:
        d = self._cover(r, "frontier step")
        if d is not None:
            return d
        return self._hold(r, f"no frontier a move can be planned to ({self.work_left().describe()})")
