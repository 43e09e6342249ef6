"""Coverage against distance travelled, from a run's summary (ground truth, after the run).

After round ``j`` (every robot's ``j``-th vantage point, the starts being round 1) the
coverage is the share of the true obstacle boundary that the vantage points so far see
(:func:`fleet.metrics.seen_mask`, the summary's own definition); the distance is the fleet's
total distance travelled so far. The summary gives each robot's measured path length but
not its length per step, so each robot's length is shared among its steps in proportion to
their straight-line lengths (exact in teleport motion along straight moves; routed and
driven moves are longer than their chords, and get their share of the measured total).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import worlds
from fleet import metrics


def coverage_curve(world: worlds.World, summary: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """``(distance_m (r,), coverage (r,))`` after each of the run's ``r`` rounds."""
    paths = [np.asarray(p, dtype=float).reshape(-1, 3)[:, :2] for p in summary["vantage_points"]]
    totals = (summary.get("path_length_m") or {}).get("per_robot") or [0.0] * len(paths)
    per_step = []
    for p, total in zip(paths, totals):
        chords = np.hypot(*np.diff(p, axis=0).T) if len(p) > 1 else np.zeros(0)
        scale = float(total) / chords.sum() if chords.sum() > 0 else 0.0
        per_step.append(np.concatenate(([0.0], np.cumsum(chords * scale))))
    samples = metrics.boundary_samples(world)
    rng = (summary.get("coverage") or {}).get("sensor_range_m")
    max_range = float(rng) if rng else float("inf")
    seen = np.zeros(samples.shape[0], bool)
    rounds = max((len(p) for p in paths), default=0)
    dist, cov = [], []
    for j in range(rounds):
        new = np.array([p[j] for p in paths if j < len(p)])
        todo = ~seen
        if todo.any() and len(new):
            seen[todo] = metrics.seen_mask(world, samples[todo], new, max_range)
        dist.append(sum(float(d[min(j, len(d) - 1)]) for d in per_step))
        cov.append(float(seen.mean()) if samples.shape[0] else 1.0)
    return np.array(dist), np.array(cov)
