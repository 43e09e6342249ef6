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
fig5robust Fig. 5's Algorithm 1 runs with the testbed's robust estimators (beyond the paper)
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

from typing import Any

from fleet.experiments.base import Context, Cost, Experiment, Outcome, end_class, explored, scaled
from fleet.experiments.claims import Check, Claim, Rule, Verdict
from fleet.experiments.registry import EXPERIMENTS
from fleet.experiments.runner import reproduce

__all__ = ["Check", "Claim", "Context", "Cost", "EXPERIMENTS", "Experiment", "Outcome", "Rule",
           "Verdict", "end_class", "explored", "reproduce", "scaled", "true_occupancy"]


def __getattr__(name: str) -> Any:
    if name == "true_occupancy":  # numpy and the worlds: only when asked for
        from fleet.experiments.scenes import true_occupancy

        return true_occupancy
    raise AttributeError(f"module 'fleet.experiments' has no attribute {name!r}")
