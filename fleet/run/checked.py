"""A planner plug-in held to the :class:`planning.protocol.Planner` promise.

:class:`CheckedPlanner` sits between the station and a plug-in's planner and checks every
answer before the run uses it:

=================  ===========================================================================
member             what must hold (else :class:`~fleet.run.plugins.PlannerPluginError`)
=================  ===========================================================================
``observe``        returns a ``perception.Visibility``
``next_targets``   returns a dict ``{robot: planning.Decision}`` for robots in ``ready``, each
                   decision for its own robot, its target and every waypoint inside the arena
``remove_robot``   returns (anything)
``done``           a bool
``done_reason``    a str or None, where offered (a plug-in that offers none and is done
                   reports :data:`PLUGIN_DONE`: the run does not claim it ``finished``)
``left_open``      an int >= 0 or None, where offered
``explored_map``   a ``planning.ExploredMap`` (the run measures and records it)
``steps``          a dict ``{robot: int >= 0}``
=================  ===========================================================================

Any exception raised by the plug-in becomes a :class:`PlannerPluginError` too. The run then
ends as ``failed: PlannerPluginError: planner plug-in <name> ...`` with its summary written,
and ``fleet run`` exits with code 2. Once a plug-in has failed, the wrapper no longer asks it
anything: the summary reads ``done_reason`` and ``left_open`` as None and the last map that
passed the check (so a broken plug-in cannot break the summary too). The checks cost a few
comparisons per call; our own planners are not wrapped.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping
from typing import Any

import numpy as np

from fleet.run.plugins import PlannerPluginError, PlannerSetup

#: Slack on the arena bounds, metres (a target computed on the wall itself is inside).
BOUNDS_TOL_M = 1e-9

#: ``done_reason`` of a done plug-in that gives no reason of its own (the run then ends
#: ``planner_done``: only a planner that judges its map may say ``finished``).
PLUGIN_DONE = "planner done"

_MISSING = object()


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


class CheckedPlanner:
    """Delegates the planner protocol to ``inner`` (a plug-in called ``name``) and checks
    every answer; see the module docstring.

    Parameters
    ----------
    inner : object
        The plug-in's planner.
    name : str
        How the run named it (``module:Class`` or its entry-point name).
    setup : PlannerSetup
        What it was built with (the arena bounds, the robot count).
    """

    def __init__(self, inner: Any, name: str, setup: PlannerSetup) -> None:
        self.inner = inner
        self.name = name
        self.setup = setup
        self.broken: PlannerPluginError | None = None
        self._map: Any = None
        self._steps: dict[int, int] = {}

    def _fail(self, what: str) -> PlannerPluginError:
        self.broken = PlannerPluginError(f"planner plug-in {self.name} {what}")
        return self.broken

    def _call(self, what: str, fn: Callable[..., Any], *args: Any) -> Any:
        if self.broken:
            raise self.broken
        try:
            return fn(*args)
        except PlannerPluginError:
            raise
        except Exception as exc:
            raise self._fail(f"raised in {what}: {type(exc).__name__}: {exc}") from exc

    def _get(self, name: str, default: Any = None) -> Any:
        return self._call(name, lambda: getattr(self.inner, name, default))

    # -- the protocol -------------------------------------------------------------------
    def observe(self, robot: int, scan: Any) -> Any:
        from perception import Visibility

        vis = self._call(f"observe(robot {robot})", self.inner.observe, robot, scan)
        if not isinstance(vis, Visibility):
            raise self._fail(f"broke the Planner protocol: observe(robot {robot}) returned "
                             f"{type(vis).__name__}, not a perception.Visibility")
        return vis

    def next_targets(self, ready: Collection[int]) -> dict[int, Any]:
        from planning.types import Decision

        asked = sorted(int(r) for r in ready)
        out = self._call(f"next_targets({asked})", self.inner.next_targets, ready)
        where = f"broke the Planner protocol: next_targets({asked})"
        if not isinstance(out, Mapping):
            raise self._fail(f"{where} returned {type(out).__name__}, not a dict of "
                             f"robot -> planning.Decision")
        checked: dict[int, Any] = {}
        for robot, decision in out.items():
            if not _is_int(robot) or int(robot) not in asked:
                raise self._fail(f"{where} gave a decision for {robot!r}, which is not a "
                                 f"ready robot")
            if not isinstance(decision, Decision):
                raise self._fail(f"{where} gave robot {robot} a {type(decision).__name__}, "
                                 f"not a planning.Decision")
            if decision.robot != robot:
                raise self._fail(f"{where} gave robot {robot} the decision of robot "
                                 f"{decision.robot}")
            self._check_inside(robot, decision, where)
            checked[int(robot)] = decision
        return checked

    def _check_inside(self, robot: int, decision: Any, where: str) -> None:
        xmin, ymin, xmax, ymax = self.setup.bounds
        pts = np.vstack((np.asarray(decision.target, dtype=float)[None, :],
                         np.asarray(decision.waypoints, dtype=float)))
        out = ((pts[:, 0] < xmin - BOUNDS_TOL_M) | (pts[:, 0] > xmax + BOUNDS_TOL_M)
               | (pts[:, 1] < ymin - BOUNDS_TOL_M) | (pts[:, 1] > ymax + BOUNDS_TOL_M))
        if out.any():
            p = pts[int(np.flatnonzero(out)[0])]
            kind = "target" if out[0] else "waypoint"
            raise self._fail(
                f"{where} sent robot {robot} to a {kind} ({p[0]:.3f}, {p[1]:.3f}) outside the "
                f"arena x in [{xmin:g}, {xmax:g}], y in [{ymin:g}, {ymax:g}]")

    def remove_robot(self, robot: int) -> None:
        self._call(f"remove_robot({robot})", self.inner.remove_robot, robot)

    @property
    def done(self) -> bool:
        if self.broken:
            return True
        value = self._get("done")
        if not isinstance(value, (bool, np.bool_)):
            raise self._fail(f"broke the Planner protocol: done is {type(value).__name__}, "
                             f"not a bool")
        return bool(value)

    @property
    def done_reason(self) -> str | None:
        if self.broken:
            return None
        value = self._get("done_reason", _MISSING)
        if value is _MISSING:
            return PLUGIN_DONE if self.done else None
        if value is not None and not isinstance(value, str):
            raise self._fail(f"broke the Planner protocol: done_reason is "
                             f"{type(value).__name__}, not a str or None")
        return value

    @property
    def left_open(self) -> int | None:
        if self.broken:
            return None
        value = self._get("left_open")
        if value is not None and not (_is_int(value) and value >= 0):
            raise self._fail(f"broke the Planner protocol: left_open is {value!r}, not an "
                             f"int >= 0 or None")
        return None if value is None else int(value)

    @property
    def explored_map(self) -> Any:
        from planning.explored_map import ExploredMap

        if self.broken:
            return self._map
        value = self._get("explored_map")
        if not isinstance(value, ExploredMap):
            raise self._fail(f"broke the Planner protocol: explored_map is "
                             f"{type(value).__name__}, not a planning.ExploredMap")
        self._map = value
        return value

    @property
    def steps(self) -> dict[int, int]:
        if self.broken:
            return dict(self._steps)
        value = self._get("steps")
        if not isinstance(value, Mapping) or not all(
                _is_int(k) and _is_int(v) and v >= 0 for k, v in value.items()):
            raise self._fail(f"broke the Planner protocol: steps is {str(value)[:80]}, not a "
                             f"dict of robot -> vantage points observed")
        self._steps = {int(k): int(v) for k, v in value.items()}
        return dict(self._steps)
