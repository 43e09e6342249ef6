"""An agent that is one of our planners (or any ``planning.Planner``), driving an environment.

:class:`PlannerAgent` feeds its planner the scans the fleet observed since the last step,
in the order the environment's planner observed them, asks it for the next targets of the
ready robots, and gives them as a TARGET action (a robot its planner holds, or has nothing
for, is given its own position: a hold). Its planner sees what it would see under
``fleet run``, so its vantage points are those of ``fleet run --planner kind`` in the same
world with the same seed, and its return measures our planners with the environment's
reward. Its planner's paths go with the action (:meth:`ExploreCore.offer_routes`), so its
robots move along them as under ``fleet run``.

The environment's end is its own (:mod:`fleet.gym.commanded`), so the vantage points are
``fleet run``'s up to it, and the episode may end first: the horizon planner lists a
horizon again when the step past it did not show its hidden side
(``planning.edge_book.EdgeBook.reopen_if_unseen``), while the environment keeps a horizon
listed only until it counts as seen. Measured on the generated worlds of reset seeds 0-4
(40-step cap): the horizon, frontier and random-walk episodes give ``fleet run``'s vantage
points to the end, and its end (before ``planning.edge_book`` let a re-listed horizon count
as work only while unknown space is open near it, seed 0 ended ``finished`` one move
before the horizon planner, which then ended ``unreachable``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class PlannerAgent:
    """Drive ``env`` (a TARGET-action :class:`~fleet.gym.env.ExploreEnv`, unwrapped or not)
    with a planner.

    Parameters
    ----------
    env : gymnasium.Env
    kind : str or object
        ``"horizon"``, ``"frontier"``, ``"random"`` or a plug-in name: built anew for each
        episode by :meth:`ExploreEnv.build_planner`; or a factory ``kind(env) -> planner``.
    """

    def __init__(self, env: Any, kind: Any = "horizon") -> None:
        from fleet.gym.settings import ActionMode

        self.env = env.unwrapped
        if self.env.settings.action is not ActionMode.TARGET:
            raise ValueError("a PlannerAgent gives TARGET actions: make the env with action='target'")
        self.kind = kind
        self.planner: Any = None

    def reset(self) -> None:
        """Call after each ``env.reset``: a fresh planner for the new episode."""
        self.planner = self.kind(self.env) if callable(self.kind) else \
            self.env.build_planner(self.kind)

    def act(self) -> np.ndarray:
        """The action for the current step: ``(n, 2)`` targets, metres."""
        if self.planner is None:
            raise RuntimeError("call PlannerAgent.reset() after env.reset()")
        core = self.env.core
        for robot, scan in core.new_scans():
            self.planner.observe(robot, scan)
        live = core.planner.live
        action = np.array([core.planner.position(r) for r in range(core.n_robots)])
        if self.planner.done:
            return action
        routes = {}
        for robot, decision in self.planner.next_targets(frozenset(live)).items():
            action[robot] = np.asarray(decision.target, dtype=float)
            if decision.moves:
                routes[robot] = decision.waypoints
        core.offer_routes(routes)
        return action
