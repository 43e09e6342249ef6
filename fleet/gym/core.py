"""The exploration task under both environment APIs (Gymnasium and PettingZoo).

:class:`ExploreCore` owns the episode (:mod:`fleet.gym.episode`), turns the agent's orders
into :class:`~fleet.gym.commanded.Command` s, and measures each step.

Reward, per step and shared by the fleet, in metres:

.. math::

    r_t = h \\, |B_t \\setminus B_{t-1}| - c \\, \\sum_i \\ell_{i,t}

where :math:`B_t` is the set of explored-map cells (side :math:`h`, 5 cm) that have held a
reconstructed boundary point (a scan hit) at some time up to step :math:`t` -- so
:math:`h |B_t \\setminus B_{t-1}|` is the newly seen boundary length, counted in cells --
:math:`\\ell_{i,t}` the length of robot :math:`i`'s path this step (from where it stood along
the waypoints sent to where it observed next) and :math:`c` ``path_cost_per_m``. Both terms
come from the planner's own map and the robots' reported poses, so a real fleet could
compute them; counting cells overestimates a boundary running diagonally across the grid by
up to :math:`\\sqrt 2` against one along it, the same for every agent. Ground-truth boundary
coverage (:func:`fleet.metrics.seen_mask`) is reported in ``info`` only.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from fleet.config import OutputConfig, PluginRef, RunConfig
from fleet.run import ends
from fleet.gym.commanded import Command, CommandedPlanner, exploration_over
from fleet.gym.episode import Episode, Event
from fleet.gym.observation import encode
from fleet.gym.settings import ActionMode, EnvSettings

#: How a run of the environment's planner is named in its summary and ``config.toml``.
AGENT_PLANNER = PluginRef("gym-agent")

#: A generated world for each reset: ``fig5@<k>``, ``k`` drawn below this.
SEED_SPACE = 2**31


def pass_point(edge: Any, lam: float) -> np.ndarray:
    """``(2,)`` where the HORIZON action sends a robot for ``edge``: ``1.5 lambda`` beside
    the occluding point on the free side of the grazing ray and ``lambda`` beyond it along
    the ray, metres (the first point Algorithm 1's routed pass tries, rounded)."""
    ray = edge.near - edge.vantage
    ray = ray / max(float(np.hypot(*ray)), 1e-12)
    free = np.array([ray[1], -ray[0]]) if int(edge.horizon.side) > 0 else np.array([-ray[1], ray[0]])
    return edge.near + 1.5 * lam * free + lam * ray


class ExploreCore:
    """One exploration task; see the module docstring. Not thread-safe."""

    def __init__(self, settings: EnvSettings) -> None:
        from fleet.run import resolve_world
        from fleet.run.bodies import body_plan, fit_world, lidar_config

        self.settings = settings
        probe_config = RunConfig(world=settings.world or "fig5@0", body=settings.body)
        probe = resolve_world(probe_config.world)
        self.body = body_plan(probe_config, probe)
        # bounds and starts of every episode (a generated world as the run enlarges it)
        probe = fit_world(probe, self.body)
        self.n_robots = settings.robots or max(1, len(probe.starts))
        self.bounds = tuple(float(v) for v in probe.domain)
        self.lidar = lidar_config(self.body, settings.lidar.value)
        self.max_range_m = float(self.lidar.max_range_m)
        #: what the picture draws for a robot: its footprint, or the point's buffer
        self.footprint_radius_m = float(self.body.footprint_radius_m or self.body.buffer_m)
        self.episode: Episode | None = None
        self.episodes = 0
        self._tmp: tempfile.TemporaryDirectory | None = None
        self._args: tuple = ()
        self._truth: np.ndarray | None = None
        self._routes: dict[int, np.ndarray] = {}

    # ---------------------------------------------------------------- episodes
    def _make_planner(self, handoff: Any, config: RunConfig, world: Any, n: int, body: Any,
                      rng: Any, visibility: Any) -> CommandedPlanner:
        from planning.config import HorizonConfig
        from fleet.run.planners import planner_step_cap

        self._args = (world, n, body, visibility)
        cfg = HorizonConfig(bounds=tuple(float(v) for v in world.domain), buffer_m=body.buffer_m,
                            teammates_visible=body.visible, step_cap=planner_step_cap(config),
                            visibility=visibility)
        return CommandedPlanner(n, cfg, handoff.ask, self.settings.hold_radius_m,
                                footprint_radius_m=body.footprint_radius_m)

    def _output(self) -> OutputConfig:
        s = self.settings
        if s.out_dir is not None:
            return OutputConfig(out_dir=s.out_dir, no_record=not s.record, progress=False)
        if self._tmp is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="fleet-gym-")
        return OutputConfig(out_dir=Path(self._tmp.name), run_id=f"episode-{self.episodes}",
                            no_record=True, progress=False)

    def reset(self, rng: np.random.Generator) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start a new episode with a world and a run seed drawn from ``rng``."""
        self.stop()
        s = self.settings
        world = s.world if s.world is not None else f"fig5@{int(rng.integers(SEED_SPACE))}"
        config = RunConfig(world=world, robots=self.n_robots, seed=int(rng.integers(SEED_SPACE)),
                           motion=s.motion, scene=s.scene, body=s.body, lidar=s.lidar,
                           link=s.link, planner=AGENT_PLANNER, max_steps=s.max_steps,
                           max_sim_time_s=s.max_sim_time_s)
        self.episodes += 1
        self.episode = Episode(config, self._output(), self._make_planner)
        self._truth = None
        event = self.episode.start()
        if self.planner is None:  # pragma: no cover - the run ended before it had a planner
            raise RuntimeError(f"the episode's run ended at once: {self._ended()}")
        self._ever = self.planner.explored_map.occupied_mask
        self._vantages: list[list[np.ndarray]] = [[] for _ in range(self.n_robots)]
        self._samples = self._boundary_samples()
        self._seen = np.zeros(self._samples.shape[0], dtype=bool)
        self.step_count = 0
        self.return_ = 0.0
        info = self._measure(np.zeros(self.n_robots, bool), np.zeros(self.n_robots))
        info.update(reward=0.0)
        #: ``(terminated, truncated)`` when the run ended before its first decision
        self._ended_at_reset = self._check_event(event) if event is Event.ENDED else None
        return self.observation(), info

    def stop(self) -> None:
        """End the current episode (its run writes its summary) and drop its temporary
        folder."""
        if self.episode is not None:
            self.episode.stop()
            if self.settings.out_dir is None and self.episode.result is not None:
                shutil.rmtree(self.episode.result.run_dir, ignore_errors=True)
            self.episode = None

    def close(self) -> None:
        self.stop()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    @property
    def planner(self) -> CommandedPlanner | None:
        return None if self.episode is None else self.episode.planner

    @property
    def config(self) -> RunConfig:
        """The run configuration of the current episode."""
        if self.episode is None:
            raise RuntimeError("no episode yet: reset the environment")
        return self.episode.config

    # ---------------------------------------------------------------- stepping
    def commands(self, action: Any) -> dict[int, Command]:
        """The orders an action gives (see :class:`~fleet.gym.settings.ActionMode`)."""
        planner = self._live_planner()
        n = self.n_robots
        a = np.asarray(action)
        if self.settings.action is ActionMode.TARGET:
            a = a.astype(float)
            if a.shape != (n, 2) or not np.all(np.isfinite(a)):
                raise ValueError(f"a TARGET action is ({n}, 2) finite metres, got shape "
                                 f"{a.shape}" + ("" if a.shape != (n, 2) else " with NaN/inf"))
            routes, self._routes = self._routes, {}
            return {r: Command(a[r].copy(), self._route_to(routes.get(r), a[r]))
                    for r in planner.live}
        if a.shape != (n,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"a HORIZON action is ({n},) integers, got {a.dtype} {a.shape}")
        out = {}
        for r in planner.live:
            edges = planner.open_horizons(r)
            k = int(a[r])
            out[r] = Command(pass_point(edges[k], planner.config.lam)
                             if 0 <= k < min(len(edges), self.settings.max_horizons) else None)
        return out

    def offer_routes(self, routes: dict[int, np.ndarray]) -> None:
        """Paths (``{robot: (k, 2) waypoints, metres}``) for the next step's TARGET action:
        a robot whose target there is the last waypoint of its path takes that path instead
        of the one the environment would plan. For planner agents (whose paths keep the
        buffer on a map equal to the environment's): the environment does not check them
        against its map. Forgotten after the step."""
        self._routes = {int(r): np.asarray(w, dtype=float).reshape(-1, 2).copy()
                        for r, w in routes.items()}

    def _route_to(self, route: np.ndarray | None, target: np.ndarray) -> np.ndarray | None:
        xmin, ymin, xmax, ymax = self.bounds
        if route is None or route.shape[0] == 0 or not np.all(np.isfinite(route)):
            return None
        inside = np.all((route[:, 0] >= xmin) & (route[:, 0] <= xmax)
                        & (route[:, 1] >= ymin) & (route[:, 1] <= ymax))
        return route if inside and math.dist(route[-1], target) <= 1e-9 else None

    def step(self, action: Any) -> tuple[float, bool, bool, dict[str, Any]]:
        """Send the orders of ``action``; returns ``(reward, terminated, truncated, info)``
        once every robot has observed from its new vantage point (or the run has ended)."""
        if self._ended_at_reset is not None and self.episode is not None and self.step_count == 0:
            self.step_count += 1  # nothing to explore from the start: one empty last step
            info = self._measure(np.zeros(self.n_robots, bool), np.zeros(self.n_robots))
            info.update(reward=0.0)
            return (0.0, *self._ended_at_reset, info)
        commands = self.commands(action)
        planner = self._live_planner()
        before = planner.poses[:, :2].copy()
        event = self.episode.send(commands)  # type: ignore[union-attr]
        self.step_count += 1
        moved = np.array([p is not None for p in planner.sent])
        path = np.zeros(self.n_robots)
        for r, wps in enumerate(planner.sent):
            if wps is not None:
                end = planner.poses[r, :2] if r in planner.live else wps[-1]
                pts = np.vstack((before[r], wps[:-1], end))
                path[r] = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
        info = self._measure(moved, path)
        reward = info["new_boundary_m"] - self.settings.path_cost_per_m * float(path.sum())
        self.return_ += reward
        info.update(reward=reward)
        terminated, truncated = self._check_event(event)
        return reward, terminated, truncated, info

    def _live_planner(self) -> CommandedPlanner:
        if self.episode is None or self.planner is None:
            raise RuntimeError("no episode yet: reset the environment")
        if self.episode.over:
            raise RuntimeError("the episode is over: reset the environment")
        return self.planner

    def _ended(self) -> str:
        result = self.episode.result if self.episode is not None else None
        return "not started" if result is None else result.ended

    def _check_event(self, event: Event) -> tuple[bool, bool]:
        """``(terminated, truncated)``; raises when the run under the episode failed."""
        if event is Event.DECIDE:
            return False, False
        ended = self._ended()
        if ended == ends.INTERRUPTED:
            raise KeyboardInterrupt
        if ended.startswith(ends.FAILED):
            raise RuntimeError(f"the run under the environment {ended} "
                               f"({self.episode.result.run_dir})")  # type: ignore[union-attr]
        capped = ended in (ends.STEP_CAP, ends.TIME_CAP)
        over = not capped and exploration_over(self.planner.done_reason)  # type: ignore[union-attr]
        return over, not over

    # ---------------------------------------------------------------- measuring
    def _boundary_samples(self) -> np.ndarray:
        from fleet import metrics

        return metrics.boundary_samples(self.episode.world)  # type: ignore[union-attr]

    def _measure(self, moved: np.ndarray, path: np.ndarray) -> dict[str, Any]:
        from fleet import metrics

        planner = self.planner
        emap = planner.explored_map  # type: ignore[union-attr]
        hits = emap.occupied_mask
        new = hits & ~self._ever
        self._ever |= hits
        scans = planner.new_scans  # type: ignore[union-attr]
        for r, scan in scans:
            self._vantages[r].append(np.asarray(scan.pose[:2], dtype=float))
        if scans and self._samples.shape[0]:
            xy = np.array([scan.pose[:2] for _, scan in scans], dtype=float)
            self._seen |= metrics.seen_mask(self.episode.world, self._samples, xy,  # type: ignore[union-attr]
                                            self.max_range_m)
        coverage = float(self._seen.mean()) if self._samples.shape[0] else 1.0
        return {
            "new_boundary_m": float(new.sum()) * emap.resolution_m,
            "path_length_m": float(path.sum()),
            "moved": moved.copy(),
            "steps": np.array([planner.steps[r] for r in range(self.n_robots)]),  # type: ignore[union-attr]
            "left_open": int(planner.left_open),  # type: ignore[union-attr]
            "explored_fraction": float(emap.explored_fraction()),
            "boundary_coverage": coverage,
            "end_reason": planner.done_reason,  # type: ignore[union-attr]
            "sim_time_s": max((float(s.t_s) for _, s in scans), default=math.nan),
        }

    def observation(self) -> dict[str, np.ndarray]:
        s = self.settings
        return encode(self.planner, self.n_robots, s.obs_bins, s.max_horizons, self.max_range_m,
                      s.map_px)

    def render(self) -> np.ndarray:
        from fleet.gym.render import render_map

        planner = self.planner
        if planner is None:
            raise RuntimeError("nothing to render before the first reset")
        if self._truth is None:
            import worlds

            self._truth = worlds.occupancy_grid(self.episode.world, planner.config.resolution_m)[0]  # type: ignore[union-attr]
        alive = np.array([r in planner.live for r in range(self.n_robots)])
        return render_map(planner.explored_map, self._truth, planner.poses, alive,
                          [np.array(v).reshape(-1, 2) for v in self._vantages],
                          self.footprint_radius_m)

    # ---------------------------------------------------------------- planner agents
    def new_scans(self) -> list[tuple[int, Any]]:
        """``(robot, Scan)`` observed since the last step, in the order the planner
        observed them."""
        return list(self.planner.new_scans) if self.planner is not None else []

    def build_planner(self, kind: str) -> Any:
        """Our planner ``kind`` (``horizon``, ``frontier``, ``random`` or a plug-in) set up
        exactly as ``fleet run --planner kind`` would set it up for this episode, with a
        fresh generator from the episode's seed."""
        from fleet.run.planners import make_planner
        from fleet.run.seeds import RunRandom

        if not self._args:
            raise RuntimeError("no episode yet: reset the environment")
        world, n, body, visibility = self._args
        config = self.config.replace(planner=kind)
        return make_planner(config, world, n, body, RunRandom.from_seed(config.seed).planner,
                            visibility)
