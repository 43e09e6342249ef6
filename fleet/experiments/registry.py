"""Every experiment of ``fleet reproduce``, by name, in the order ``all`` runs them.

Only names, titles, costs and where each experiment lives: listing them (``fleet reproduce
--help``, and so every start of ``fleet``) imports nothing heavy.

Costs: wall seconds measured on the idle 2-core machine with ``--jobs 2``: each
experiment's time in ``fleet reproduce all --runs 20 --jobs 2 --summary`` (4 min in all),
and, for the experiments whose run count grows with ``--runs``, a second point: fig5 took
39 s at ``--runs 20``, 137 s at 100 and 18 min 40 s at 1000 (of which Algorithm 1's 1000
runs took about 5.5 min, the random walks the rest), 23 min at 1000 once horizon
chasing looked into slits before it finished (``fleet reproduce all --runs 1000`` then took
37 min, the platform's 40 runs 64 s), 12 min 40 s at 1000 once the map's clearances were
kept up to date incrementally, 11 min 20 s (137 s at 200, 22.5 s at 20) once a batch
stopped building its generated worlds before its workers started, and 9 min 26 s (116 s
at 200) once clearances came from buckets and the map error from a grid of segments; fig3
took 3.9 s at 1000. ``fleet reproduce all --runs 1000`` then took 20 min 41 s: fig5robust
160 s, compare's 360 runs 397 s, the platform's 40 runs 48 s.
A run's share is per worker (spread over ``--jobs``). Each ``report.json`` holds the
``wall_time_s`` it really took; a loaded machine takes several times longer.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fleet.experiments.base import Cost, Experiment, scaled

#: Worlds per setting of ``compare`` and seeds per configuration of ``platform`` at ``--runs N``.
COMPARE_WORLDS = scaled(50, 2, 20)
PLATFORM_SEEDS = scaled(200, 1, 5)
#: Cases of ``appC``: four discs and three blobs, each from three starts.
APPC_CASES = 21

_P = "fleet.experiments."


def _exp(key: str, title: str, target: str, cost: Cost, explores: bool = True,
         count: Callable[[int], int] | None = None, **kwargs: Any) -> Experiment:
    """An experiment; ``count`` its fleet runs at ``--runs N`` (default: one if it explores)."""
    runs = count if count is not None else (lambda n, k=int(explores): k)
    return Experiment(key, title, _P + target, cost, explores, kwargs, runs)


_ALL = [
    _exp("fig1", "visibility of a point cloud: rho, its ENO derivatives and curvature",
         "visibility_figs:fig1", Cost(4.0), False),
    _exp("fig2", "the level-set visibility phi and its shadow boundary", "visibility_figs:fig2", Cost(1.5), False),
    _exp("fig3", "visibility from noisy data (sigma = 0.05 units), TV denoising", "noise_fig:fig3",
         Cost(0.9, 0.003, scaled(1, 1), parallel=False), False),
    _exp("fig4a", "Algorithm 1, four non-convex obstacles (7 steps), reconstruction 4d", "exploration:fig4",
         Cost(1.5), name="fig4a"),
    _exp("fig4b", "Algorithm 1, two spirals (backtracking), reconstruction 4e", "exploration:fig4",
         Cost(1.5), name="fig4b"),
    _exp("fig4c", "Algorithm 1, terrain contour, reconstruction 4f", "exploration:fig4", Cost(2.0), name="fig4c"),
    _exp("fig5", "steps to explore 12 random obstacles: Algorithm 1 against the random walk",
         "statistics:fig5", Cost(10.0, 1.11, scaled(1, 1)), count=lambda n: 2 * n),
    _exp("fig5robust", "beyond the paper: Fig. 5's Algorithm 1 runs with the robust estimators",
         "statistics:fig5_robust", Cost(5.0, 0.33, scaled(1, 1)), count=lambda n: n),
    _exp("fig6", "Algorithm 2, two observers, one obstacle (3 steps each)", "exploration:multi", Cost(1.5),
         name="fig6"),
    _exp("fig7", "Algorithm 2, two observers, three non-convex obstacles (4 steps)", "exploration:multi",
         Cost(1.5), name="fig7"),
    _exp("fig8", "Algorithm 2, three observers, four circles (3 steps)", "exploration:multi", Cost(1.5),
         name="fig8"),
    _exp("fig9", "target finding, both configurations, against the optimal path", "target:fig9", Cost(4.0), count=lambda n: 2),
    _exp("fig10", "Problem 4.1 post-processing, two circles (about 1 %)", "postprocess:postprocess",
         Cost(5.0), figure="fig10"),
    _exp("fig11", "Problem 4.1 post-processing, terrain with holes (about 23 %)", "postprocess:postprocess",
         Cost(16.0), figure="fig11"),
    _exp("fig12", "Problem 4.1 with importance weights, terrain (about 30 %)", "postprocess:postprocess",
         Cost(14.0), figure="fig12"),
    _exp("fig13", "Problem 4.2 post-processing, two circles, 26 points (about 7 %)", "postprocess:postprocess",
         Cost(12.0), figure="fig13"),
    _exp("fig14", "Problem 4.2 post-processing, terrain, 71 points (about 15 %)", "postprocess:postprocess",
         Cost(29.0), figure="fig14"),
    _exp("appA", "Appendix A: ENO error against the fan size, fitted order per degree", "eno_order:appendix_a",
         Cost(2.0), False),
    _exp("appC", "Appendix C: steps around one convex obstacle against its bound", "convex:appendix_c",
         Cost(4.0), count=lambda n: APPC_CASES),
    _exp("compare", "beyond the paper: horizon, frontier and random walk in six settings", "compare:compare",
         Cost(10.0, 2.15, lambda n: 18 * COMPARE_WORLDS(n)), count=lambda n: 18 * COMPARE_WORLDS(n)),
    _exp("platform", "ref. [9]: two tanks, physics, lossy 30 Hz radio, two sensors, modes, policies",
         "platform_runs:platform", Cost(3.0, 2.27, lambda n: 8 * PLATFORM_SEEDS(n)),
         count=lambda n: 8 * PLATFORM_SEEDS(n)),
]

#: Every experiment by name, in the order ``all`` runs them.
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in _ALL}
