"""How a planner judges the work left on its map (:mod:`planning.work_left`)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class WorkConfig:
    """Settings of the work-left analysis, shared by every planner.

    Attributes
    ----------
    seal_m : float or None
        Unknown cells this close to a reconstructed boundary point are sealed (the inside of
        an obstacle), metres. Default: two map cells plus two standard deviations of the
        sensor's range noise at half the arena's diagonal (:meth:`seal`), so that the
        scatter of a noisy surface does not open its inside.
    min_unknown_cells : int
        Open unknown components smaller than this many cells are below the map's
        resolution and are no work.
    """

    seal_m: float | None = None
    min_unknown_cells: int = 4

    def __post_init__(self) -> None:
        if self.seal_m is not None and not (self.seal_m >= 0 and math.isfinite(self.seal_m)):
            raise ValueError(f"WorkConfig.seal_m must be >= 0 and finite, got {self.seal_m!r}")
        if isinstance(self.min_unknown_cells, bool) or not isinstance(self.min_unknown_cells, int) \
                or self.min_unknown_cells < 1:
            raise ValueError(f"WorkConfig.min_unknown_cells must be an integer >= 1, got {self.min_unknown_cells!r}")

    def seal(self, resolution_m: float, sigma_m: float, sigma_rel: float, half_diagonal_m: float) -> float:
        """The sealing distance, metres (see :attr:`seal_m`)."""
        if self.seal_m is not None:
            return float(self.seal_m)
        return 2.0 * resolution_m + 2.0 * (sigma_m + sigma_rel * half_diagonal_m)
