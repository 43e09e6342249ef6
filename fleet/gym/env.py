"""``horizon_fleet/Explore-v0``: visibility-based exploration as a Gymnasium environment.

At each step the agent chooses the next vantage point of every robot; the testbed then
runs underneath exactly as ``fleet run`` does (vehicles, simulated MAVLink link, station,
perception, recording, summary) until every robot has observed from there. See
:mod:`fleet.gym.observation` for the observation, :class:`fleet.gym.settings.ActionMode`
for the two action spaces, :mod:`fleet.gym.core` for the reward and
:mod:`fleet.gym.commanded` for how targets are reached and when an episode ends.

==================  ==========================================================================
action mode         space
==================  ==========================================================================
``target``          ``Box((n, 2), float64)`` in the arena, metres: each robot's next target
                    (its own position, within ``hold_radius_m``, holds it). Rescale with
                    ``gymnasium.wrappers.RescaleAction`` for a ``[-1, 1]`` action.
``horizon``         ``MultiDiscrete([max_horizons + 1] * n)``: index ``k`` sends the robot past
                    the ``k``-th listed horizon of its view (``observation["horizons"]``,
                    nearest first); ``max_horizons``, or an index with no horizon, holds it.
==================  ==========================================================================
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from fleet.gym.core import ExploreCore
from fleet.gym.observation import observation_space
from fleet.gym.settings import ActionMode, EnvSettings


class ExploreEnv(gymnasium.Env):
    """The exploration environment; keyword arguments are those of
    :class:`~fleet.gym.settings.EnvSettings`, plus ``render_mode`` (``"rgb_array"`` or None).

    ``info`` of ``reset`` and ``step`` holds: ``reward``, ``new_boundary_m``,
    ``path_length_m`` (this step, all robots), ``moved`` ((n,) bool), ``steps`` ((n,) int,
    vantage points so far), ``left_open`` (listed horizons), ``explored_fraction``,
    ``boundary_coverage`` (ground truth, for evaluation only: the agent must not use it),
    ``end_reason`` (the planner's ``done_reason``) and ``sim_time_s``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **settings: Any) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.settings = EnvSettings(**settings)
        self.core = ExploreCore(self.settings)
        n = self.core.n_robots
        xmin, ymin, xmax, ymax = self.core.bounds
        s = self.settings
        if s.action is ActionMode.TARGET:
            lo = np.tile(np.array([xmin, ymin], dtype=np.float64), (n, 1))
            hi = np.tile(np.array([xmax, ymax], dtype=np.float64), (n, 1))
            self.action_space = spaces.Box(lo, hi, dtype=np.float64)
        else:
            self.action_space = spaces.MultiDiscrete([s.max_horizons + 1] * n)
        self.observation_space = observation_space(n, self.core.bounds, self.core.max_range_m,
                                                   s.obs_bins, s.max_horizons, s.map_px)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """A new episode: the world (generated, or the fixed one) and the run's seed are
        drawn from the environment's generator, seeded by ``seed``."""
        super().reset(seed=seed)
        return self.core.reset(self.np_random)

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        reward, terminated, truncated, info = self.core.step(action)
        return self.core.observation(), float(reward), terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """``(h, w, 3)`` uint8 top-down map (:mod:`fleet.gym.render`) in ``rgb_array``
        mode; None otherwise."""
        if self.render_mode != "rgb_array":
            return None
        return self.core.render()

    def close(self) -> None:
        self.core.close()

    # -- for agents built on our planners (fleet.gym.PlannerAgent) ------------------------
    def new_scans(self) -> list[tuple[int, Any]]:
        """``(robot, perception.Scan)`` the fleet observed since the last step, in order."""
        return self.core.new_scans()

    def build_planner(self, kind: str) -> Any:
        """Our planner ``kind`` set up as ``fleet run --planner kind`` would for this
        episode (:meth:`fleet.gym.core.ExploreCore.build_planner`)."""
        return self.core.build_planner(kind)
