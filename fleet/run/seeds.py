"""One seeded random generator per run, split into named, independent children.

The root :class:`numpy.random.SeedSequence` of seed ``s`` is spawned into one child per
name of :data:`STREAMS`, in that fixed order, so that adding a consumer of one stream never
changes the numbers another stream draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STREAMS = ("lidar", "link", "placement", "planner")


@dataclass(frozen=True)
class RunRandom:
    """The run's generators, one per concern.

    Attributes
    ----------
    lidar : numpy.random.Generator
        Range noise of every simulated LIDAR.
    link : numpy.random.Generator
        Loss, latency jitter and corruption of the simulated link.
    placement : numpy.random.Generator
        Start poses of robots beyond the world's own starts.
    planner : numpy.random.Generator
        Random choices of the planner (random policy, random walk).
    """

    lidar: np.random.Generator
    link: np.random.Generator
    placement: np.random.Generator
    planner: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> RunRandom:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
        return cls(**{name: np.random.default_rng(c) for name, c in zip(STREAMS, children)})
