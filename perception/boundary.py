"""Reconstruction of the visible parts of the obstacles' boundaries (Section 2.2).

Each continuous piece of the visibility function is a visible stretch of some occluding
surface; sampling its ENO interpolant between its first and last originator and mapping
``(theta, rho(theta))`` to the world gives that stretch as a polyline. The polylines are
the map's obstacle outlines and what the map error is measured on.
"""

from __future__ import annotations

import math

import numpy as np

from perception.binning import DATA
from perception.visibility import Visibility


def visible_boundaries(vis: Visibility, *, samples_per_bin: int = 2) -> list[np.ndarray]:
    """The visible boundary pieces as ENO-smoothed world polylines.

    Parameters
    ----------
    vis : Visibility
    samples_per_bin : int
        Polyline vertices per bin width of angle (>= 1).

    Returns
    -------
    list of (k, 2) float64
        One polyline per continuous piece, counter-clockwise about the vantage point,
        world metres. A piece with a single originator gives a one-vertex polyline.
    """
    if isinstance(samples_per_bin, bool) or not isinstance(samples_per_bin, int) or samples_per_bin < 1:
        raise ValueError(f"samples_per_bin must be an int >= 1, got {samples_per_bin!r}")
    m = vis.n_bins
    if not np.any(vis.piece >= 0):
        return []
    d = vis.bin_width_rad
    out: list[np.ndarray] = []
    n_pieces = int(vis.piece.max()) + 1
    # Order the bins of each piece by walking from its start (the bin whose predecessor
    # is not in the piece), so that pieces across the -pi/pi cut stay in one polyline.
    for pid in range(n_pieces):
        bins = np.flatnonzero(vis.piece == pid)
        if bins.size == 0:
            continue
        member = np.zeros(m, bool)
        member[bins] = True
        starts = bins[~member[(bins - 1) % m]]
        start = int(starts[0]) if starts.size else 0
        order = (start + np.arange(bins.size)) % m
        own = order[vis.state[order] == DATA]
        if own.size == 0:
            continue
        angles = np.unwrap(vis.node_angle[own])
        if own.size == 1:
            theta = angles[:1]
        else:
            span = angles[-1] - angles[0]
            n = max(2, int(math.ceil(span / d * samples_per_bin)) + 1)
            theta = np.linspace(angles[0], angles[-1], n)
        r = vis.rho_at(theta)
        pts = vis.origin + np.column_stack((r * np.cos(theta), r * np.sin(theta)))
        out.append(pts)
    return out


def boundary_points(vis: Visibility, *, samples_per_bin: int = 2) -> np.ndarray:
    """All vertices of :func:`visible_boundaries` stacked, ``(k, 2)`` world metres."""
    pieces = visible_boundaries(vis, samples_per_bin=samples_per_bin)
    return np.concatenate(pieces) if pieces else np.zeros((0, 2))
