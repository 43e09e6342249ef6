"""The paper's experiments (Landa & Tsai; ref. [9]'s platform), rerun on the testbed.

``fleet reproduce NAME`` runs one, ``fleet reproduce all`` every one in the order below,
``fleet reproduce all --summary`` also writes ``docs/RESULTS.md``. Each experiment is a
function ``(Context) -> report`` that carries out ordinary runs (fanned out through the
sweep backends) or pure computations, measures what the paper reports, and draws the
figures the paper draws; every number of a report is measured, and the paper's numbers
appear only as the reference of a :class:`~fleet.experiments.claims.Claim`.

=========  =========================================================================
name       what
=========  =========================================================================
fig1       the visibility function of a point cloud, its ENO derivatives and curvature
fig2       the level-set visibility phi and its shadow boundary
fig3       visibility from noisy data (sigma = 0.05 units), TV denoising
fig4a-c    Algorithm 1 on non-convex obstacles, two spirals, a terrain contour, each
           with the level-set reconstruction of what was explored (Figs. 4d-f)
fig5       steps to explore twelve random non-convex obstacles, Algorithm 1 against the
           random walk (capped at 400 steps), by how the runs ended, with coverage
fig6-8     Algorithm 2: two, two and three observers, stage by stage
fig9       target finding, both configurations, against the optimal path on the map
fig10-14   path post-processing: Problem 4.1 (two circles, terrain, weighted terrain)
           and Problem 4.2 (two circles, terrain)
appA       the ENO error against the fan size, the fitted order per degree
appC       steps around one convex obstacle against the bound of Appendix C
compare    horizon chasing, frontier and random walk side by side (beyond the paper)
platform   ref. [9]: two tanks, physics, a lossy 30 Hz radio, limited and rplidar sensors
=========  =========================================================================
"""

from __future__ import annotations

from functools import partial

from fleet.experiments import exploration as _x
from fleet.experiments import postprocess as _pp
from fleet.experiments.base import Context, Cost, Experiment, Outcome, end_class, explored, scaled
from fleet.experiments.claims import Claim, Rule, Check, Verdict
from fleet.experiments.compare import WORLDS as _COMPARE_WORLDS
from fleet.experiments.compare import compare
from fleet.experiments.convex import appendix_c
from fleet.experiments.eno_order import appendix_a
from fleet.experiments.noise_fig import fig3
from fleet.experiments.platform_runs import SEEDS as _PLATFORM_SEEDS
from fleet.experiments.platform_runs import platform
from fleet.experiments.runner import reproduce
from fleet.experiments.scenes import true_occupancy
from fleet.experiments.statistics import fig5
from fleet.experiments.target import fig9
from fleet.experiments.visibility_figs import fig1, fig2

# Costs: wall seconds measured by `fleet reproduce all --runs 2 --jobs 2` on the 2-core
# machine while other work loaded it about fourfold (its CPU time was a quarter of its wall
# time); a run's share is per worker (spread over --jobs). Each report.json holds the
# wall_time_s it really took. fig5's per-run figure is one world with both planners, the
# random walk's 400 steps taking most of it.
_ALL = [
    Experiment("fig1", "visibility of a point cloud: rho, its ENO derivatives and curvature", fig1, Cost(6.0)),
    Experiment("fig2", "the level-set visibility phi and its shadow boundary", fig2, Cost(3.0)),
    Experiment("fig3", "visibility from noisy data (sigma = 0.05 units), TV denoising", fig3,
               Cost(2.0, 0.1, scaled(1, 1), parallel=False)),
    Experiment("fig4a", "Algorithm 1, four non-convex obstacles (7 steps), reconstruction 4d",
               partial(_x.fig4, name="fig4a"), Cost(8.0), explores=True),
    Experiment("fig4b", "Algorithm 1, two spirals (backtracking), reconstruction 4e",
               partial(_x.fig4, name="fig4b"), Cost(8.0), explores=True),
    Experiment("fig4c", "Algorithm 1, terrain contour, reconstruction 4f",
               partial(_x.fig4, name="fig4c"), Cost(8.0), explores=True),
    Experiment("fig5", "steps to explore 12 random obstacles: Algorithm 1 against the random walk", fig5,
               Cost(20.0, 360.0, scaled(1, 1)), explores=True),
    Experiment("fig6", "Algorithm 2, two observers, one obstacle (3 steps each)",
               partial(_x.multi, name="fig6"), Cost(6.0), explores=True),
    Experiment("fig7", "Algorithm 2, two observers, three non-convex obstacles (4 steps)",
               partial(_x.multi, name="fig7"), Cost(10.0), explores=True),
    Experiment("fig8", "Algorithm 2, three observers, four circles (3 steps)",
               partial(_x.multi, name="fig8"), Cost(10.0), explores=True),
    Experiment("fig9", "target finding, both configurations, against the optimal path", fig9,
               Cost(40.0), explores=True),
    Experiment("fig10", "Problem 4.1 post-processing, two circles (about 1 %)",
               partial(_pp.postprocess, figure="fig10"), Cost(10.0), explores=True),
    Experiment("fig11", "Problem 4.1 post-processing, terrain with holes (about 23 %)",
               partial(_pp.postprocess, figure="fig11"), Cost(30.0), explores=True),
    Experiment("fig12", "Problem 4.1 with importance weights, terrain (about 30 %)",
               partial(_pp.postprocess, figure="fig12"), Cost(20.0), explores=True),
    Experiment("fig13", "Problem 4.2 post-processing, two circles, 26 points (about 7 %)",
               partial(_pp.postprocess, figure="fig13"), Cost(45.0), explores=True),
    Experiment("fig14", "Problem 4.2 post-processing, terrain, 71 points (about 15 %)",
               partial(_pp.postprocess, figure="fig14"), Cost(150.0), explores=True),
    Experiment("appA", "Appendix A: ENO error against the fan size, fitted order per degree",
               appendix_a, Cost(7.0)),
    Experiment("appC", "Appendix C: steps around one convex obstacle against its bound", appendix_c,
               Cost(40.0), explores=True),
    Experiment("compare", "beyond the paper: horizon, frontier and random walk in six settings",
               compare, Cost(60.0, 110.0, lambda n: 18 * _COMPARE_WORLDS(n)), explores=True),
    Experiment("platform", "ref. [9]: two tanks, physics, lossy 30 Hz radio, two sensors, modes, policies",
               platform, Cost(5.0, 16.0, lambda n: 8 * _PLATFORM_SEEDS(n)), explores=True),
]

#: Every experiment by name, in the order ``all`` runs them.
EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in _ALL}

__all__ = ["Claim", "Context", "Cost", "EXPERIMENTS", "Experiment", "Outcome", "Rule", "Check",
           "Verdict", "end_class", "explored", "reproduce", "scaled", "true_occupancy"]
