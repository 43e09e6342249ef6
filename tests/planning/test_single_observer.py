"""Algorithm 1 with one observer: termination, coverage, step counts, safety, policies."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning import DecisionKind, EdgePolicy, HorizonConfig, HorizonPlanner, drive
from planning.free_space import segment_samples
from tests.planning.conftest import (
    FAST_VIS,
    Scene,
    coverage,
    curvature_sign_changes,
    free_start,
    random_convex_scene,
    star_polygon,
)

LAM = 0.15
#: one bin of arc (1 degree) at the arena diagonal: the angular resolution of Xi
COVER_TOL = math.radians(1.0) * math.hypot(4.0, 4.0)


def _config(scene: Scene, **kw) -> HorizonConfig:
    kw.setdefault("resolution_m", 0.1)
    return HorizonConfig(bounds=scene.domain, buffer_m=LAM, visibility=FAST_VIS, **kw)


class SafetyLog:
    """Checks each decision against the map as it was when the decision was made: every
    leg keeps ``lambda`` or, when it starts closer (the start, or a vantage point passed on
    the way, lay closer than that to a boundary seen since), the clearance at its start."""

    def __init__(self, planner: HorizonPlanner, scene: Scene) -> None:
        self.planner, self.scene = planner, scene
        self.worst_target = math.inf
        self.worst_segment = math.inf
        self.crossed = 0

    def __call__(self, d, pose) -> None:
        if not d.moves:
            return
        m = self.planner.explored_map
        self.worst_target = min(self.worst_target, float(m.clearance(d.target[None, :])[0]))
        a = pose[:2]
        for b in d.waypoints:
            s = segment_samples(a, b, 0.01)
            need = min(LAM, float(m.clearance(a[None, :])[0]))
            self.worst_segment = min(self.worst_segment, float(np.min(m.clearance(s)) - need))
            self.crossed += int(self.scene.inside(s).any())
            a = b


@pytest.mark.parametrize("start", [(-1.5, -1.2, 0.0), (1.6, 0.3, 2.0), (0.2, 1.7, -1.0)])
def test_single_disc_takes_three_to_five_vantage_points(start):
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    p = HorizonPlanner(1, _config(scene), np.random.default_rng(0))
    res = drive(p, scene.sensor(), [start])
    assert res.finished
    assert (p.done_reason, p.left_open) == ("finished", 0)
    assert 3 <= p.steps[0] <= 5, p.steps
    assert p.steps[0] == res.paths[0].shape[0]
    assert coverage(scene, p.explored_map, tol=0.02) == 1.0


def test_fifty_convex_layouts_terminate_and_see_every_boundary():
    """Appendix C: disjoint (strictly) convex obstacles -- here discs -- are all seen."""
    complete, worst, steps = 0, 1.0, []
    for seed in range(50):
        rng = np.random.default_rng(seed)
        scene = random_convex_scene(rng, 4, polygons=False)
        start = free_start(scene, rng, 0.25)
        p = HorizonPlanner(1, _config(scene, step_cap=60), np.random.default_rng(seed))
        log = SafetyLog(p, scene)
        res = drive(p, scene.sensor(360), [start], on_decision=log)
        assert res.finished and p.steps[0] < 60, (seed, p.steps)
        assert not p.open_edges
        cov = coverage(scene, p.explored_map, tol=COVER_TOL)
        complete += cov == 1.0
        worst = min(worst, cov)
        steps.append(p.steps[0])
        # safety against the map at decision time, and against the truth
        assert log.worst_target >= LAM - 1e-9, seed
        assert log.worst_segment >= -1e-9, seed
        assert log.crossed == 0, seed
        for path in res.paths:
            assert not scene.inside(path).any()
    assert complete == 50, (complete, worst)
    assert 5 <= np.mean(steps) <= 20


@pytest.mark.parametrize("lobes", [2, 3, 4, 5])
def test_star_obstacle_takes_about_three_plus_m_steps(lobes):
    poly = star_polygon(0.0, 0.0, 0.7, lobes, 0.3)
    assert curvature_sign_changes(poly) == 2 * lobes
    scene = Scene(polygons=[poly])
    counts = []
    for start in [(-1.6, -1.6, 0.0), (1.6, -1.2, 0.0), (0.0, 1.7, 0.0)]:
        p = HorizonPlanner(1, _config(scene), np.random.default_rng(0))
        res = drive(p, scene.sensor(), [start])
        assert res.finished
        counts.append(p.steps[0])
        assert coverage(scene, p.explored_map, tol=COVER_TOL) >= 0.99
    # the paper's count of 3 + m for 2 m sign changes of the curvature, or fewer
    assert 3 <= np.mean(counts) <= 3 + lobes + 1, counts


@pytest.mark.parametrize("policy", list(EdgePolicy))
def test_every_edge_policy_completes(policy):
    scene = Scene(discs=[(-0.7, 0.6, 0.35), (0.8, -0.5, 0.4)])
    p = HorizonPlanner(1, _config(scene, policy=policy), np.random.default_rng(3))
    res = drive(p, scene.sensor(), [(-1.6, -1.6, 0.0)])
    assert res.finished
    assert coverage(scene, p.explored_map, tol=COVER_TOL) == 1.0
    kinds = {d.kind for d in res.decisions}
    assert kinds <= {DecisionKind.HALF_STEP, DecisionKind.OVERSHOOT, DecisionKind.APPROACH,
                     DecisionKind.BACKTRACK, DecisionKind.DONE}


def test_rightmost_policy_takes_the_clockwise_end_first():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    p = HorizonPlanner(1, _config(scene, policy=EdgePolicy.RIGHTMOST), np.random.default_rng(0))
    res = drive(p, scene.sensor(), [(0.0, -1.6, math.pi / 2)])
    first = res.decisions[0]
    assert first.edge is not None and first.edge.side == 1
    # the first move goes round the disc's right (east) side: counter-clockwise about it
    assert first.target[0] > 0


def test_half_step_always_switch_inserts_x_half_before_every_overshoot():
    scene = Scene(discs=[(0.0, 0.0, 0.5)])
    p = HorizonPlanner(1, _config(scene, half_step_only_when_approaching=False), np.random.default_rng(0))
    res = drive(p, scene.sensor(), [(-1.5, -1.2, 0.0)])
    kinds = [d.kind for d in res.decisions if d.moves]
    assert DecisionKind.APPROACH not in kinds
    for i, k in enumerate(kinds):
        if k is DecisionKind.OVERSHOOT:
            assert kinds[i - 1] is DecisionKind.HALF_STEP
    assert kinds.count(DecisionKind.HALF_STEP) == kinds.count(DecisionKind.OVERSHOOT)
    # the default variant needs fewer vantage points on the same disc
    q = HorizonPlanner(1, _config(scene), np.random.default_rng(0))
    drive(q, scene.sensor(), [(-1.5, -1.2, 0.0)])
    assert q.steps[0] < p.steps[0]


@pytest.mark.parametrize("distance", [1.08, 2.04])
def test_x_half_only_when_approaching_a_cast_horizon(distance):
    """A fresh horizon is gone past in one move; one whose occluder's hidden surface has been
    seen already, with only the shadow it casts on the far surface left (a cast horizon),
    gets the intermediate point x_{k+1/2} at r1 first."""
    scene = Scene(discs=[(0.0, 0.0, 0.4)])
    start = np.array([-distance, 0.0]) @ np.array([[1.0, 1.0], [-1.0, 1.0]]) / math.sqrt(2.0)
    fresh = HorizonPlanner(1, _config(scene), np.random.default_rng(0))
    fresh.observe(0, scene.sensor()(0, np.array([*start, 0.0])))
    d = fresh.next_targets({0})[0]
    assert d.edge is not None and d.kind is DecisionKind.APPROACH
    r1 = float(d.edge.near_range) - math.tan(math.pi / 3) * 0.4
    assert np.hypot(*(d.target - start)) > r1 + LAM  # one move through x_{k+1/2} on to x_{k+1}
    cast = HorizonPlanner(1, _config(scene), np.random.default_rng(0))
    cast.observe(0, scene.sensor()(0, np.array([*start, 0.0])))
    for edge in cast.open_edges:
        edge.near_seen, edge.far_seen = True, False
    d = cast.next_targets({0})[0]
    assert d.kind is DecisionKind.HALF_STEP
    assert np.hypot(*(d.target - start)) == pytest.approx(r1, abs=0.1)


def test_tolerates_arriving_off_target():
    """Physics motion stops a little off the target; plans start from the scanned pose."""
    scene = Scene(discs=[(-0.7, 0.6, 0.35), (0.8, -0.5, 0.4)])
    rng = np.random.default_rng(7)
    p = HorizonPlanner(1, _config(scene), np.random.default_rng(0))

    def arrive(robot, target):
        return target + rng.normal(0.0, 0.03, 2)

    res = drive(p, scene.sensor(), [(-1.6, -1.6, 0.0)], arrive=arrive)
    assert res.finished
    assert coverage(scene, p.explored_map, tol=COVER_TOL) == 1.0
    assert not scene.inside(res.paths[0]).any()


def test_step_cap_stops_the_run():
    scene = random_convex_scene(np.random.default_rng(1), 5)
    p = HorizonPlanner(1, _config(scene, step_cap=3), np.random.default_rng(0))
    res = drive(p, scene.sensor(360), [(-1.7, -1.7, 0.0)])
    assert res.finished and p.steps[0] == 3
    assert p.open_edges  # not explored, stopped by the cap
    assert (p.done_reason, p.left_open) == ("step cap", len(p.open_edges))


def test_noisy_scans_still_finish_safely():
    """Range noise (sigma 1 cm, denoised by perception's TV step) does not break the run."""
    from perception import Scan, VisibilityConfig

    sigma = 0.01
    vc = VisibilityConfig(n_bins=360, noise_sigma_m=sigma)
    covs = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        scene = random_convex_scene(rng, 4)
        start = free_start(scene, rng, 0.25)
        clean = scene.sensor(720)
        noise = np.random.default_rng(1000 + seed)

        def sense(robot, pose, clean=clean, noise=noise):
            s = clean(robot, pose)
            return Scan(angles=s.angles, ranges=s.ranges + noise.normal(0.0, sigma, s.ranges.shape), pose=s.pose)

        cfg = HorizonConfig(bounds=scene.domain, resolution_m=0.1, buffer_m=LAM, visibility=vc, step_cap=60)
        p = HorizonPlanner(1, cfg, np.random.default_rng(seed))
        res = drive(p, sense, [start])
        assert res.finished and p.steps[0] < 60
        assert not scene.inside(res.paths[0]).any()
        assert np.all(scene.distance(res.paths[0][1:]) >= LAM - 3 * sigma)
        covs.append(coverage(scene, p.explored_map, tol=COVER_TOL))
    assert np.mean(covs) >= 0.97 and min(covs) >= 0.9, covs
