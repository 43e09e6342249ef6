"""Random walk (Fig. 5 control) and frontier exploration (Yamauchi 1997)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import worlds

from planning import BaselineConfig, DecisionKind, FrontierPlanner, RandomWalkPlanner, drive
from tests.planning.conftest import FAST_VIS, Scene, world_sensor, world_starts

LAM = 0.15


def test_random_walk_stops_at_its_cap():
    scene = Scene(discs=[(-0.7, 0.6, 0.35), (0.8, -0.5, 0.4), (0.9, 1.2, 0.3)])
    cfg = BaselineConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=12,
                         visibility=FAST_VIS)
    p = RandomWalkPlanner(1, cfg, np.random.default_rng(5))
    res = drive(p, scene.sensor(360), [(-1.6, -1.6, 0.0)])
    assert res.finished
    # stopped by the cap, with reachable unknown space left
    assert p.steps[0] == 12 and p.done_reason == "step cap" and p.work_left().reachable
    moves = [d for d in res.decisions if d.moves]
    assert all(d.kind is DecisionKind.RANDOM for d in moves)
    assert len(moves) == 11
    # every draw lay in the region visible from where the robot stood, lambda from walls
    for path in res.paths:
        assert not scene.inside(path).any()
        assert np.all(scene.distance(path) >= LAM - 1e-9)


def test_random_walk_is_reproducible_and_uses_the_rng():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    cfg = BaselineConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=6, visibility=FAST_VIS)
    runs = []
    for seed in (1, 1, 2):
        p = RandomWalkPlanner(1, cfg, np.random.default_rng(seed))
        runs.append(drive(p, scene.sensor(360), [(-1.6, -1.6, 0.0)]).paths[0])
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])


@pytest.mark.parametrize("name", ["fig1", "fig4a", "fig6", "fig7", "fig8", "fig9", "fig10"])
def test_frontier_baseline_completes_on_library_worlds(name):
    w = worlds.load_world(name)
    cfg = BaselineConfig(bounds=w.domain, resolution_m=0.1, buffer_m=LAM, step_cap=80, visibility=FAST_VIS)
    p = FrontierPlanner(len(w.starts), cfg, np.random.default_rng(0))
    res = drive(p, world_sensor(w, 360), world_starts(w))
    assert res.finished and max(p.steps.values()) < 80
    assert p.done_reason in ("finished", "unreachable") and not p.work_left().reachable
    m = p.explored_map
    # what is left unknown and touches free space is only what no footprint could see from
    assert m.explored_fraction() > 0.6
    for path in res.paths:
        assert np.all(m.clearance(path[1:]) >= LAM - 1e-9)


def test_random_walk_lists_horizons_only_when_its_stopping_test_needs_them(monkeypatch):
    """The walk's book of horizons waits while the map shows reachable frontier; the walk
    then stops where a walk whose book takes every observation as it comes stops."""
    from planning.edge_book import EdgeBook

    class EagerWalk(RandomWalkPlanner):
        def _after_observe(self, robot, vis):
            self.book.prune(vis)
            self.book.ingest(robot, vis)

        def _book_now(self):
            return self.book

    calls = []
    ingest = EdgeBook.ingest

    def counted(self, robot, vis, index=None):
        calls.append(index)
        return ingest(self, robot, vis, index)

    scene = Scene(discs=[(-0.7, 0.6, 0.35), (0.8, -0.5, 0.4), (0.9, 1.2, 0.3)])
    cfg = BaselineConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, step_cap=200,
                         visibility=FAST_VIS)
    sense = scene.sensor(360)
    eager = EagerWalk(1, cfg, np.random.default_rng(5))
    drive(eager, sense, [(-1.6, -1.6, 0.0)])
    monkeypatch.setattr(EdgeBook, "ingest", counted)
    lazy = RandomWalkPlanner(1, cfg, np.random.default_rng(5))
    lazy.observe(0, sense(0, np.array([-1.6, -1.6, 0.0])))
    assert not lazy.done and lazy.work_left().reachable
    assert calls == []  # frontier left: the book was not needed
    res = drive(lazy, sense, [(-1.6, -1.6, 0.0)])
    assert res.finished and lazy.done_reason == eager.done_reason == "finished"
    # every observation was listed once, with its own map index, in order
    assert calls == list(range(len(lazy.explored_map.visibilities)))
    assert lazy.steps == eager.steps and 20 < lazy.steps[0] < 200
    assert lazy.left_open == eager.left_open == 0
