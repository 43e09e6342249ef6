"""The interface every planner offers the fleet.

The fleet drives every planner the same way::

    for each robot r: planner.observe(r, first_scan[r])
    while not planner.done:
        for r, decision in planner.next_targets(ready_robots).items():
            send decision.waypoints to robot r (DONE: hold)
        ... when robot r arrives (or stops near its target), planner.observe(r, scan)

``ready`` holds the robots that have arrived and may move now. The planner applies its
mode itself: in concurrent mode it returns targets only once every live robot is ready and
has reported its scan from there; in sequential mode it returns the target of the next robot
in order (robots that have nothing to do get a DONE decision on the way). A robot that
arrives a little off its target is fine: every plan starts from the pose in the latest scan.

A planner may also offer ``done_reason`` (why it is done, e.g. ``"finished"`` or
``"nothing reachable"``) and ``left_open`` (how many listed horizons are still unexplored),
as :class:`planning.fleet_base.FleetPlanner` does; the station reports them when present.

Any class with these members is a planner the testbed can run, ours or a user's plug-in
(``fleet run --planner module:Class``, or a name registered in the entry-point group
``horizon_fleet.planners``; see :mod:`fleet.run.plugins`). A plug-in is built as
``cls(n_robots, setup, rng)`` with a :class:`fleet.run.plugins.PlannerSetup` (the arena's
bounds, the footprint, a suggested buffer, the mode, the step cap and the perception
settings; never the obstacles) and is held to what this protocol promises: ``observe``
returns a ``perception.Visibility``, ``next_targets`` a dict of ``planning.Decision`` for
ready robots whose targets and waypoints lie in the arena, ``done`` a bool,
``explored_map`` a :class:`planning.ExploredMap` (the run records and measures it) and
``steps`` a dict of counts. A broken promise or an exception ends the run with a reason
naming the plug-in (:class:`fleet.run.checked.CheckedPlanner`).
"""

from __future__ import annotations

from collections.abc import Collection
from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from perception import Scan, Visibility
    from planning.explored_map import ExploredMap
    from planning.types import Decision


@runtime_checkable
class Planner(Protocol):
    """Observations in, next vantage points per robot out."""

    def observe(self, robot: int, scan: Scan) -> Visibility:
        """Run perception on ``scan`` (taken by ``robot``), update the map; the visibility."""
        ...

    def next_targets(self, ready: Collection[int]) -> dict[int, Decision]:
        """Decisions for robots in ``ready`` that may move now (possibly none)."""
        ...

    def remove_robot(self, robot: int) -> None:
        """``robot`` is lost: its claims on open horizons return to the fleet."""
        ...

    @property
    def done(self) -> bool:
        """Nothing is left to do: no unexplored horizon is left, none that is left can be
        reached, or every robot has reached its step cap."""
        ...

    @property
    def explored_map(self) -> ExploredMap:
        ...

    @property
    def steps(self) -> dict[int, int]:
        """Vantage points observed per robot (the start counts as one)."""
        ...
