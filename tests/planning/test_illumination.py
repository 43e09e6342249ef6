"""Path post-processing (Section 4): exposure goes up, every point stays free."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import worlds

from planning import HorizonConfig, HorizonPlanner, IlluminationConfig, drive, optimise_path
from planning.grid_visibility import segment_clear, signed_visibility, visible_mask
from planning.illumination import IlluminationResult, MuTerm, _Flow, resample, resample_to
from tests.planning.conftest import FAST_VIS, world_occupancy, world_sensor, world_starts

LAM = 0.15


def _explore(name: str, res: float):
    w = worlds.load_world(name)
    p = HorizonPlanner(1, HorizonConfig(bounds=w.domain, resolution_m=res, buffer_m=LAM,
                                        visibility=FAST_VIS, step_cap=80), np.random.default_rng(0))
    run = drive(p, world_sensor(w), world_starts(w))
    assert run.finished
    return w, p, run.paths[0]


def _moves_by_path(planner) -> int:
    """How many of ``planner``'s moves went by a path (several waypoints)."""
    return sum(1 for d in planner.decisions if d.moves and d.waypoints.shape[0] > 1)


def _check_free(w, path, clear):
    truth = world_occupancy(w, 0.01)
    assert not w.obstacle_union().intersects(shapely.MultiPoint(path))
    for a, b, c in zip(path[:-1], path[1:], clear):
        if c:
            assert segment_clear(truth, w.domain, 0.01, a, b)


@pytest.mark.parametrize(("name", "res", "C", "gain"), [("fig10", 0.05, 15.0, 1.0), ("fig11", 0.1, 20.0, 1.05)])
def test_problem_41_raises_exposure_and_keeps_points_free(name, res, C, gain):
    w, planner, path = _explore(name, res)
    m = planner.explored_map
    cfg = IlluminationConfig(C=C, lam=0.1, mu=1.0, n_iter=30, length_scale_m=w.scale,
                             min_clearance_m=0.1)
    out = optimise_path(path, ~m.free_mask, m.bounds, m.resolution_m, cfg, free_mask=m.free_mask)
    assert out.path.shape == path.shape
    assert np.array_equal(out.path[0], path[0]) and np.array_equal(out.path[-1], path[-1])
    assert out.exposure_ratio[0] == 1.0 and out.exposure_ratio.shape == (31,)
    assert out.exposure_ratio[-1] > gain, out.exposure_ratio
    assert not out.steady and out.times[-1] == pytest.approx(0.3)  # a fixed number of steps
    # the flow descends the functional (10)
    assert out.energy[-1] < out.energy[0]
    assert np.max(np.hypot(*(out.path - path).T)) > 0.05  # it did move
    # the jumps (segments the map does not clear) are moves made by a path: backtracks, a
    # way back along the trail (``planning.trail``)
    assert 0 < (~out.clear_segments).sum() <= _moves_by_path(planner) < len(path) / 4
    _check_free(w, out.path, out.clear_segments)
    # known-map constraint: every point free on the explored map, segments clear of it
    occ = ~m.free_mask
    for a, b, c in zip(out.path[:-1], out.path[1:], out.clear_segments):
        if c:
            assert segment_clear(occ, m.bounds, m.resolution_m, a, b)


def test_problem_42_resamples_and_stays_free():
    w, planner, path = _explore("fig10", 0.1)
    m = planner.explored_map
    cfg = IlluminationConfig(C=100.0, lam=0.001, mu=1.0, n_iter=8, ds=0.15,
                             length_scale_m=w.scale, min_clearance_m=0.1)
    out = optimise_path(path[:4], ~m.free_mask, m.bounds, m.resolution_m, cfg, free_mask=m.free_mask)
    gaps = np.hypot(*np.diff(out.initial, axis=0).T)
    # points go in on the clear segments only; a jump (a segment the explored map does not
    # clear, a backtrack between vantage points) keeps its length
    jumps = ~out.clear_segments
    assert out.initial.shape[0] > 4 and np.all(gaps[~jumps] <= 0.15 * w.scale + 1e-9)
    given = np.hypot(*np.diff(path[:4], axis=0).T)
    assert np.all(np.isin(np.round(gaps[jumps], 9), np.round(given, 9)))
    for q in path[:4]:  # gamma is a subset of gamma~
        assert np.min(np.hypot(*(out.initial - q).T)) < 1e-12
    assert out.path.shape == out.initial.shape
    assert np.all(np.isfinite(out.exposure_ratio))
    _check_free(w, out.path, out.clear_segments)


def _box_map():
    occ = np.zeros((80, 80), bool)
    occ[35:45, 35:45] = True  # a 0.5 m block in the middle of [-2, 2]^2, 5 cm cells
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return occ, (-2.0, -2.0, 2.0, 2.0), 0.05


def test_exposure_force_is_the_gradient_of_the_exposure_term():
    """The shadow-line integral against central differences of lambda/2 int (I - C)^2."""
    occ, bounds, res = _box_map()
    cfg = IlluminationConfig(C=15, lam=0.1, mu=0.0, length_scale_m=2.0)
    flow = _Flow(occ, bounds, res, ~occ, np.ones(occ.shape), cfg)
    pts = [np.array([-1.5, -0.3]), np.array([1.2, 1.4]), np.array([1.5, -1.2])]

    def fit(points):
        illum = np.sum([flow.seen(p) for p in points], axis=0).astype(float)
        return 0.5 * cfg.lam * float(np.sum((illum - cfg.C) ** 2 * flow.free) * flow.dx)

    seen = [flow.seen(p) for p in pts]
    force = flow.exposure_force(pts[0], seen[0], np.sum(seen, axis=0).astype(float))
    h = 0.2  # the raster needs a step of several cells
    fd = []
    for e in (np.array([h, 0.0]), np.array([0.0, h])):
        up, down = list(pts), list(pts)
        up[0], down[0] = pts[0] + e, pts[0] - e
        fd.append(-(fit(up) - fit(down)) / (2 * h / flow.L))
    assert np.hypot(*force) > 0.3
    assert np.allclose(force, fd, atol=0.15 * np.hypot(*force)), (force, fd)


def test_flow_stops_at_its_steady_state_and_the_literal_mu_term_contracts():
    occ, bounds, res = _box_map()
    path = np.array([[-1.6, -1.6], [-1.5, 0.6], [0.0, 1.5], [1.5, 1.5]])
    base = dict(C=15.0, lam=0.1, mu=1.0, length_scale_m=2.0, min_clearance_m=0.1, t_max=3.0)
    out = optimise_path(path, occ, bounds, res, IlluminationConfig(**base))
    assert isinstance(out, IlluminationResult) and out.steady and out.times[-1] < 3.0
    # at the steady state nothing moves any more
    tail = int(round(0.1 / 0.01))
    assert out.exposure_ratio[-1] == pytest.approx(out.exposure_ratio[-tail], abs=2e-3)
    assert np.all(np.diff(out.energy) <= 1e-9 + 0.02 * np.abs(out.energy[:-1]))
    literal = optimise_path(path, occ, bounds, res, IlluminationConfig(**base, mu_term=MuTerm.LITERAL, n_iter=40))
    shorter = np.hypot(*np.diff(literal.path, axis=0).T).sum() < np.hypot(*np.diff(out.path, axis=0).T).sum()
    assert shorter  # the literal term pulls every point back towards the previous one


def test_resample_to_keeps_the_given_points_and_the_count():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 3.0], [0.0, 3.0]])
    out = resample_to(path, 10, np.array([True, True, False]))
    assert out.shape == (10, 2)
    for q in path:
        assert np.min(np.hypot(*(out - q).T)) < 1e-12
    gaps = np.hypot(*np.diff(out, axis=0).T)
    assert gaps[-1] == pytest.approx(1.0)  # nothing inserted on the segment that is a jump
    assert np.allclose(gaps[:-1], 0.5)  # 1 + 3 units shared as 2 + 6 gaps of 0.5
    uneven = resample_to(path, 6, np.array([True, True, True]))  # 5 gaps over 1 + 3 + 1 units
    assert uneven.shape == (6, 2) and np.allclose(np.hypot(*np.diff(uneven, axis=0).T), [1, 1, 1, 1, 1])


def test_grid_visibility_of_a_box_shadow():
    occ = np.zeros((40, 40), bool)
    occ[18:22, 18:22] = True  # a 0.4 m block at the centre of [-2, 2]^2
    b = (-2.0, -2.0, 2.0, 2.0)
    vis = visible_mask(occ, b, 0.1, np.array([-1.5, 0.0]), 720)
    assert vis[20, 5] and not vis[20, 30] and not vis[19, 20]
    phi = signed_visibility(occ, b, 0.1, np.array([-1.5, 0.0]), 720)
    assert phi[20, 5] > 0 > phi[20, 30]


def test_resample_spacing():
    pts = resample(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.5]]), 0.3)
    assert pts.shape[0] == 4 + 2 + 1
    assert np.all(np.hypot(*np.diff(pts, axis=0).T) <= 0.3 + 1e-12)


def test_optimise_path_rejects_a_point_in_an_obstacle():
    occ = np.zeros((20, 20), bool)
    occ[8:12, 8:12] = True
    with pytest.raises(ValueError, match=r"path\[1\]"):
        optimise_path(np.array([[-0.9, -0.9], [0.0, 0.0], [0.9, 0.9]]), occ, (-1, -1, 1, 1), 0.1)
