"""Teammates' bodies block beams (as in the physics scene) but are not horizons to chase."""

from __future__ import annotations

import math

import numpy as np

from perception import Scan
from planning import HorizonConfig, HorizonPlanner
from tests.planning.conftest import Scene

BODY_R = 0.15  # a teammate's body as the sensor sees it, metres
ANGLES = np.linspace(-math.pi, math.pi, 720, endpoint=False)


def _scan(scene: Scene, pose) -> Scan:
    pose = np.asarray(pose, dtype=float)
    return Scan(angles=ANGLES, ranges=scene.cast(pose[:2], ANGLES + pose[2]), pose=pose)


def _near_points(planner: HorizonPlanner, *, by_teammate: bool) -> np.ndarray:
    return np.array([e.near for e in planner.open_edges
                     if e.by_teammate is by_teammate]).reshape(-1, 2)


def test_a_teammate_silhouette_is_marked_and_chosen_last() -> None:
    teammate = np.array([0.0, 0.0])
    seen_by_0 = Scene(discs=[(0.0, 0.0, BODY_R), (0.0, 1.2, 0.3)])
    cfg = HorizonConfig(bounds=(-2.0, -2.0, 2.0, 2.0), footprint_radius_m=BODY_R)

    fleet = HorizonPlanner(2, cfg, np.random.default_rng(0))
    fleet.observe(1, _scan(Scene(discs=[(0.0, 1.2, 0.3), (-1.0, 0.0, BODY_R)]), (*teammate, 0.0)))
    fleet.observe(0, _scan(seen_by_0, (-1.0, 0.0, 0.0)))
    marked = _near_points(fleet, by_teammate=True)
    other = _near_points(fleet, by_teammate=False)
    assert len(marked) >= 1 and len(other) >= 1  # the real obstacle still casts horizons
    assert np.all(np.hypot(*(marked - teammate).T) <= cfg.lam)
    assert np.all(np.hypot(*(other - teammate).T) > cfg.lam)
    first = fleet.next_targets({0, 1})
    chosen = [d.edge for d in first.values() if d.edge is not None]
    assert chosen and all(np.hypot(*(np.asarray(h.near) - teammate)) > cfg.lam for h in chosen)

    alone = HorizonPlanner(1, cfg, np.random.default_rng(0))
    alone.observe(0, _scan(seen_by_0, (-1.0, 0.0, 0.0)))
    assert len(_near_points(alone, by_teammate=True)) == 0  # no teammates, nothing marked
