"""The testbed as Gymnasium (and PettingZoo) environments: an agent chooses the vantage points.

``import fleet.gym`` registers ``horizon_fleet/Explore-v0``
(:class:`fleet.gym.env.ExploreEnv`) with Gymnasium::

    import gymnasium
    import fleet.gym

    env = gymnasium.make("horizon_fleet/Explore-v0", world="fig6", render_mode="rgb_array")
    obs, info = env.reset(seed=0)

:func:`parallel_env` gives the multi-robot variant with PettingZoo's parallel API, one agent
per robot. :class:`PlannerAgent` drives an environment with one of our planners. Needs the
``gym`` extra (``pip install "horizon-fleet[gym]"``; PettingZoo: the ``pettingzoo`` extra).
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - the extra is not installed
    raise ImportError("fleet.gym needs Gymnasium: pip install \"horizon-fleet[gym]\"") from exc

from fleet.gym.env import ExploreEnv
from fleet.gym.planner_agent import PlannerAgent
from fleet.gym.settings import ActionMode, EnvSettings

#: The id under which :class:`ExploreEnv` is registered.
ENV_ID = "horizon_fleet/Explore-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="fleet.gym.env:ExploreEnv")


def parallel_env(**settings):
    """The PettingZoo parallel environment (:class:`fleet.gym.parallel.ExploreParallelEnv`)."""
    from fleet.gym.parallel import ExploreParallelEnv

    return ExploreParallelEnv(**settings)


__all__ = ["ENV_ID", "ActionMode", "EnvSettings", "ExploreEnv", "PlannerAgent", "parallel_env"]
