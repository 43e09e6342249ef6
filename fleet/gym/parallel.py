"""The multi-robot variant with PettingZoo's parallel API: one agent per robot.

Agents are ``robot_0 .. robot_{n-1}``. Each observes its own row of the Gymnasium
observation (:mod:`fleet.gym.observation`: ``pose`` (3,), ``rho`` (bins,), ``horizons``
(h, 2), ``horizon_mask`` (h,)) plus ``teammates`` ((n - 1, 3) float32: the others' poses, as
the fleet shares telemetry) and, with ``map_px``, the shared ``map`` image; each acts for
its own robot (``Box((2,), float64)`` target in metres, or ``Discrete(max_horizons + 1)``).
All act at once, as the fleet's turns are concurrent; an agent left out of ``actions``
holds its robot. The reward is the fleet's (:mod:`fleet.gym.core`), the same for every
agent: the boundary any robot sees is seen for all. A robot the station declares lost is
terminated alone; the others go on. Needs the ``pettingzoo`` extra.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from fleet.gym.env import ExploreEnv
from fleet.gym.settings import ActionMode


class ExploreParallelEnv(ParallelEnv):
    """See the module docstring; keyword arguments as for :class:`fleet.gym.env.ExploreEnv`."""

    metadata = {"name": "horizon_fleet_explore_v0", "render_modes": ["rgb_array"],
                "render_fps": 4}

    def __init__(self, render_mode: str | None = None, **settings: Any) -> None:
        self._env = ExploreEnv(render_mode=render_mode, **settings)
        self.render_mode = render_mode
        self.n = self._env.core.n_robots
        self.possible_agents = [f"robot_{i}" for i in range(self.n)]
        self.agents: list[str] = []
        whole = self._env.observation_space
        one = {k: spaces.Box(sp.low[0], sp.high[0], dtype=sp.dtype) for k, sp in whole.items()
               if k in ("pose", "rho", "horizons")}
        one["horizon_mask"] = spaces.MultiBinary(whole["horizon_mask"].shape[1])
        pose = whole["pose"]
        one["teammates"] = spaces.Box(np.repeat(pose.low[:1], self.n - 1, axis=0),
                                      np.repeat(pose.high[:1], self.n - 1, axis=0),
                                      dtype=np.float32)
        if "map" in whole.spaces:
            one["map"] = whole["map"]
        self._obs_space = {a: spaces.Dict(dict(one)) for a in self.possible_agents}
        act = self._env.action_space
        if self._env.settings.action is ActionMode.TARGET:
            self._act_space = {a: spaces.Box(act.low[0], act.high[0], dtype=np.float64)
                               for a in self.possible_agents}
        else:
            self._act_space = {a: spaces.Discrete(int(act.nvec[0])) for a in self.possible_agents}

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space[agent]

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space[agent]

    def _split(self, obs: dict[str, np.ndarray], agents: list[str]) -> dict[str, dict[str, np.ndarray]]:
        out = {}
        for a in agents:
            i = self.possible_agents.index(a)
            mine = {k: obs[k][i].copy() for k in ("pose", "rho", "horizons", "horizon_mask")}
            mine["teammates"] = np.delete(obs["pose"], i, axis=0)
            if "map" in obs:
                mine["map"] = obs["map"].copy()
            out[a] = mine
        return out

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self._env.reset(seed=seed, options=options)
        self.agents = [a for a, ok in zip(self.possible_agents, obs["alive"]) if ok]
        return self._split(obs, self.agents), {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, Any]):
        core = self._env.core
        if self._env.settings.action is ActionMode.TARGET:
            joint: Any = np.array([core.planner.position(r) for r in range(self.n)])
        else:
            joint = np.full(self.n, self._env.settings.max_horizons, dtype=np.int64)
        for a, act in actions.items():
            joint[self.possible_agents.index(a)] = act
        obs, reward, terminated, truncated, info = self._env.step(joint)
        acting = list(self.agents)
        lost = {a for a in acting if not obs["alive"][self.possible_agents.index(a)]}
        terms = {a: bool(terminated or a in lost) for a in acting}
        truncs = {a: bool(truncated and a not in lost) for a in acting}
        self.agents = [a for a in acting if not (terms[a] or truncs[a])]
        return (self._split(obs, acting), {a: float(reward) for a in acting}, terms, truncs,
                {a: dict(info) for a in acting})

    def render(self) -> np.ndarray | None:
        return self._env.render()

    def close(self) -> None:
        self._env.close()

    def state(self) -> np.ndarray:
        """The fleet's poses ((n, 3) float32) and visibility functions, flattened: the
        global view a centralised critic may use (no ground truth)."""
        obs = self._env.core.observation()
        return np.concatenate((obs["pose"].ravel(), obs["rho"].ravel()))
