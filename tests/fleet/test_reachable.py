"""How much of the boundary a body could see at all (``fleet.reachable``), and the run
summary's ``coverage.reachable``."""

from __future__ import annotations

import numpy as np
import pytest

from fleet import metrics
from fleet.config import OutputConfig, RunConfig
from fleet.reachable import GRID_M, reach_vantages, reachable_mask
from fleet.run import run
from fleet.run.bodies import body_plan
from fleet.run.runner import resolve_world


def _share(name: str, body: str, grid_m: float = GRID_M) -> float:
    world = resolve_world(name)
    lam = body_plan(RunConfig(world=name, body=body), world).buffer_m
    starts = np.array([[s.x, s.y] for s in world.starts[:1]])
    samples = metrics.boundary_samples(world)
    return float(reachable_mask(world, lam, starts, samples, grid_m=grid_m).mean())


def test_the_reach_samples_lie_where_the_body_fits():
    world = resolve_world("fig7")
    lam = 0.25
    v = reach_vantages(world, lam, np.array([[world.starts[0].x, world.starts[0].y]]))
    assert v.shape[0] > 100
    # every sample keeps the buffer to the obstacles, the edge ones to within the chords of
    # the buffer's arcs (8 segments a quarter circle: lam (1 - cos(pi / 32)) = 1.2 mm)
    d = metrics.boundary_distance(world, v)
    assert float(d.min()) >= lam * np.cos(np.pi / 32) - 1e-6
    # no start with room: nothing to stand on
    x0, y0 = world.domain[:2]
    assert reach_vantages(world, lam, np.array([[x0, y0]])).shape == (0, 2)


@pytest.mark.parametrize(("name", "body", "low", "high"), [
    ("fig7", "tank", 1.0, 1.0),
    ("fig11", "tank", 0.44, 0.49),   # narrow gaps cut the terrain's inlets off
    ("fig11", "point", 0.98, 1.0),
])
def test_the_share_of_the_library_worlds_and_its_grid_error(name, body, low, high):
    share = _share(name, body)
    assert low <= share <= high
    # the lower estimate moves by under 0.3 % with twice as dense a grid
    assert _share(name, body, grid_m=GRID_M / 2) == pytest.approx(share, abs=0.003)


def test_samples_the_run_saw_count_and_cost_no_ray(monkeypatch):
    world = resolve_world("fig11")
    samples = metrics.boundary_samples(world)
    seen = np.zeros(samples.shape[0], dtype=bool)
    seen[::3] = True
    starts = np.array([[world.starts[0].x, world.starts[0].y]])
    out = reachable_mask(world, 0.25, starts, samples, seen)
    assert out[seen].all()
    import fleet.reachable as mod

    monkeypatch.setattr(mod, "reach_vantages", lambda *a, **k: pytest.fail("cast rays"))
    assert reachable_mask(world, 0.25, starts, samples, np.ones_like(seen)).all()


def test_the_summary_holds_coverage_against_what_the_body_can_see(tmp_path):
    out = OutputConfig(out_dir=tmp_path, no_record=True, progress=False)
    r = run(RunConfig(world="fig11", body="tank"), out)
    cov = r.summary["coverage"]
    assert cov["boundary"] <= cov["reachable"] == pytest.approx(_share("fig11", "tank"), abs=0.005)
    assert r.ended == "unreachable" and cov["boundary"] >= 0.97 * cov["reachable"]
    done = run(RunConfig(world="fig7", body="tank", seed=1), out)
    assert done.ended == "finished" and done.summary["coverage"]["reachable"] == 1.0
