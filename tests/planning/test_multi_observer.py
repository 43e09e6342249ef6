"""Algorithm 2: joint visibility, exclusion of seen horizons, orthogonal move, both modes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import worlds

from planning import DecisionKind, HorizonConfig, HorizonPlanner, Mode, drive
from tests.planning.conftest import (
    FAST_VIS,
    Scene,
    coverage,
    world_boundary_samples,
    world_sensor,
    world_starts,
)

LAM = 0.15
COVER_TOL = math.radians(1.0) * math.hypot(4.0, 4.0)


def _config(bounds, **kw) -> HorizonConfig:
    kw.setdefault("resolution_m", 0.1)
    return HorizonConfig(bounds=bounds, buffer_m=LAM, visibility=FAST_VIS, **kw)


def _check_claims(planner):
    """No two robots are sent to the same horizon; targets keep their separation."""
    seen: list[tuple] = []

    def hook(d, pose):
        if d.moves:
            seen.append((d.robot, d.kind, None if d.edge is None else d.edge, d.target.copy()))
    return hook, seen


def test_fig6_two_observers_about_three_steps_each():
    w = worlds.load_world("fig6")
    p = HorizonPlanner(2, _config(w.domain), np.random.default_rng(0))
    res = drive(p, world_sensor(w), world_starts(w))
    assert res.finished
    steps = p.steps
    assert all(2 <= s <= 5 for s in steps.values()), steps
    # observer 1 (robot 0), closer to the disc, sees no new horizon and moves orthogonally
    first0 = next(d for d in res.decisions if d.robot == 0)
    assert first0.kind is DecisionKind.ORTHOGONAL
    v = np.asarray(w.starts[1].xy) - np.asarray(w.starts[0].xy)
    move = first0.target - np.asarray(w.starts[0].xy)
    assert abs(float(v @ move)) / (np.hypot(*v) * np.hypot(*move)) < 1e-6
    b = world_boundary_samples(w)
    assert np.mean(p.explored_map.xi(b) >= -COVER_TOL) == 1.0


def _three_obstacles() -> Scene:
    tri = np.array([[-0.9, 0.5], [-0.3, 0.6], [-0.7, 1.2]])
    box = np.array([[0.4, -1.1], [1.1, -1.1], [1.1, -0.6], [0.4, -0.6]])
    return Scene(discs=[(0.3, 0.6, 0.35)], polygons=[tri, box])


@pytest.mark.parametrize("mode", list(Mode))
def test_two_modes_complete_with_distinct_horizons_and_separation(mode):
    scene = _three_obstacles()
    p = HorizonPlanner(2, _config(scene.domain, mode=mode), np.random.default_rng(0))
    rounds: list[dict] = []
    orig = p.next_targets

    def spy(ready):
        out = orig(ready)
        if out:
            rounds.append(out)
        return out

    p.next_targets = spy  # type: ignore[method-assign]
    res = drive(p, scene.sensor(), [(-1.6, -1.6, 0.0), (1.6, 1.6, 0.0)])
    assert res.finished
    assert coverage(scene, p.explored_map, tol=COVER_TOL) >= 0.95  # box faces seen edge-on
    for out in rounds:
        moving = [d for d in out.values() if d.moves]
        if mode is Mode.SEQUENTIAL:
            assert len(moving) <= 1
        edges = [id(d.edge) for d in moving if d.edge is not None and d.kind is not DecisionKind.BACKTRACK]
        assert len(edges) == len(set(edges))
        for i in range(len(moving)):
            for j in range(i + 1, len(moving)):
                assert np.hypot(*(moving[i].target - moving[j].target)) >= LAM


def _shared_scene() -> Scene:
    return Scene(discs=[(0.0, 0.0, 0.5), (1.0, 1.1, 0.3), (-1.0, 1.2, 0.3)])


def test_sequential_and_concurrent_explore_differently():
    """Both modes explore the whole scene, and from most starts they take different paths
    (in sequential mode each robot plans with the scans of the moves before it)."""
    scene = _shared_scene()
    differ = 0
    for starts in ([(-1.3, -0.3, 0.0), (-1.3, 0.4, 0.0)], [(0.0, -1.2, 0.0), (0.0, -1.8, 0.0)],
                   [(-1.6, -1.6, 0.0), (1.6, -1.6, 0.0)]):
        paths = {}
        for mode in Mode:
            p = HorizonPlanner(2, _config(scene.domain, mode=mode), np.random.default_rng(0))
            res = drive(p, scene.sensor(), starts)
            assert res.finished
            assert coverage(scene, p.explored_map, tol=COVER_TOL) == 1.0
            paths[mode] = res.paths
        a, c = paths[Mode.CONCURRENT], paths[Mode.SEQUENTIAL]
        differ += not all(x.shape == y.shape and np.allclose(x, y) for x, y in zip(a, c))
    assert differ >= 2


def test_fig6_sequential_takes_about_three_steps_each():
    w = worlds.load_world("fig6")
    p = HorizonPlanner(2, _config(w.domain, mode=Mode.SEQUENTIAL), np.random.default_rng(0))
    res = drive(p, world_sensor(w), world_starts(w))
    assert res.finished
    assert all(2 <= s <= 4 for s in p.steps.values()), p.steps
    assert np.mean(p.explored_map.xi(world_boundary_samples(w)) >= -COVER_TOL) == 1.0


def test_concurrent_waits_for_every_live_robot():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    p = HorizonPlanner(2, _config(scene.domain), np.random.default_rng(0))
    sense = scene.sensor()
    p.observe(0, sense(0, np.array([-1.5, -1.5, 0.0])))
    p.observe(1, sense(1, np.array([1.5, 1.5, 0.0])))
    assert p.next_targets({0}) == {}
    out = p.next_targets({0, 1})
    assert set(out) == {0, 1}
    # nobody may move again before observing
    assert p.next_targets({0, 1}) == {}


def test_removed_robot_returns_its_horizons():
    scene = _three_obstacles()
    p = HorizonPlanner(2, _config(scene.domain), np.random.default_rng(0))
    sense = scene.sensor()
    p.observe(0, sense(0, np.array([-1.6, -1.6, 0.0])))
    p.observe(1, sense(1, np.array([1.6, 1.6, 0.0])))
    out = p.next_targets({0, 1})
    claimed = [e for e in p.open_edges if e.claimed_by == 1]
    p.remove_robot(1)
    assert all(e.claimed_by is None for e in claimed)
    assert p.live == [0]
    # robot 0 carries on alone and finishes
    d = out[0]
    pose = np.array([d.target[0], d.target[1], 0.0])
    p.observe(0, sense(0, pose))
    for _ in range(60):
        if p.done:
            break
        nxt = p.next_targets({0})
        if 0 not in nxt or not nxt[0].moves:
            continue
        pose = np.array([nxt[0].target[0], nxt[0].target[1], 0.0])
        p.observe(0, sense(0, pose))
    assert p.done
    with pytest.raises(ValueError, match="removed"):
        p.observe(1, sense(1, pose))
