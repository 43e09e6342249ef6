"""The way back along a robot's trail, out of a pocket the map's grid cannot route from
(``planning.trail``)."""

from __future__ import annotations

import numpy as np
import pytest

from perception import visibility
from planning import ExploredMap
from planning.free_space import free_path, segment_is_safe
from planning.trail import Trails
from planning.work_left import reachable_components
from tests.planning.conftest import FAST_VIS, Scene

LAM = 0.15
RES = 0.1
HALF_GAP = LAM + 0.005  # the gap is 1 cm wider than 2 lambda, centred on a cell edge
A = np.array([0.0, -1.0])
B = np.array([0.0, 1.0])


def _scene() -> Scene:
    left = np.array([[-2.0, -0.3], [-HALF_GAP, -0.3], [-HALF_GAP, 0.3], [-2.0, 0.3]])
    right = np.array([[HALF_GAP, -0.3], [2.0, -0.3], [2.0, 0.3], [HALF_GAP, 0.3]])
    return Scene(polygons=[left, right])


def _map() -> ExploredMap:
    scene = _scene()
    m = ExploredMap(scene.domain, RES)
    for p in (A, B):
        m.add(visibility(scene.sensor(720)(0, np.array([p[0], p[1], 0.0])), FAST_VIS))
    return m


def test_a_gap_a_segment_passes_and_no_chain_of_cells_does():
    m = _map()
    assert segment_is_safe(m, B, A, LAM)
    # every cell centre in the gap lies res/2 off its middle line: 1 cm + 5 cm too close
    comp, (a, b) = reachable_components(m, np.array([A, B]), LAM)
    assert a > 0 and b > 0 and a != b
    assert free_path(m, B, A + [0.3, 0.0], LAM) is None


def test_the_way_back_leads_along_the_trail_to_the_component_with_work():
    m = _map()
    trails = Trails(1)
    trails.add(0, np.array([A, [0.0, -0.5], [0.0, 0.5], B]))
    trails.add(0, B[None, :])  # a repeat is not kept
    assert trails.points(0).shape == (4, 2)
    work_cell = m.cell_of(np.array([[0.5, -1.0]]))  # on A's side
    back = trails.way_back(m, 0, B, LAM, work_cell)
    assert back is not None
    goal, waypoints = back
    # the latest trail point on A's side, by the trail's own legs, in reverse
    np.testing.assert_allclose(goal, [0.0, -0.5])
    np.testing.assert_allclose(waypoints, [[0.0, 0.5], [0.0, -0.5]])
    # work on the robot's own side, or on no side at all, needs no way back
    assert trails.way_back(m, 0, B, LAM, m.cell_of(np.array([[0.5, 1.0]]))) is None
    assert trails.way_back(m, 0, B, LAM, np.zeros((0, 2), dtype=int)) is None
    assert Trails(1).way_back(m, 0, B, LAM, work_cell) is None


def test_reach_points_list_positions_first_then_each_trail():
    trails = Trails(3)
    trails.add(0, np.array([[0.0, 0.0], [1.0, 0.0]]))
    trails.add(2, np.array([[5.0, 5.0]]))
    pts, owner = trails.reach_points([0, 2], np.array([[1.0, 0.0], [5.0, 5.0]]))
    np.testing.assert_allclose(pts, [[1, 0], [5, 5], [0, 0], [1, 0], [5, 5]])
    assert owner.tolist() == [0, 1, 0, 0, 1]
    trails.forget(0)
    assert trails.points(0).shape == (0, 2)


@pytest.mark.parametrize("perception", ["paper", "robust"])
def test_fig4c_tank_comes_back_out_of_the_pocket_it_drove_into(tmp_path, perception):
    """fig4c with the tank (teleport, ideal LIDAR): the robot went through a gap 1.3 mm
    wider than its buffer needs, which the grid cannot route back through; it ended
    ``unreachable`` with 57 % of the boundary seen, of the 79 % its body can see."""
    from fleet.config import OutputConfig, RunConfig
    from fleet.run import run

    r = run(RunConfig(world="fig4c", body="tank", perception=perception),
            OutputConfig(out_dir=tmp_path, no_record=True, progress=False))
    cov = r.summary["coverage"]
    assert r.ended == "unreachable"
    assert cov["reachable"] == pytest.approx(0.795, abs=0.01)
    assert cov["boundary"] >= 0.97 * cov["reachable"]  # 0.71 of it before the way back


def test_frontier_reaches_through_its_trail_and_drops_it_when_the_way_back_is_closed():
    from planning import BaselineConfig, FrontierPlanner, RandomWalkPlanner

    scene = _scene()
    cfg = BaselineConfig(bounds=scene.domain, resolution_m=RES, buffer_m=LAM, step_cap=20, visibility=FAST_VIS)
    sensor = scene.sensor(720)
    for cls, follows in ((FrontierPlanner, True), (RandomWalkPlanner, False)):
        p = cls(1, cfg, np.random.default_rng(0))
        for q in (A, B):  # observed at A, then through the gap at B
            p.observe(0, sensor(0, np.array([q[0], q[1], 0.0])))
        pts, owner = p._reach_points()
        assert pts.shape[0] == (3 if follows else 1) and owner.tolist() == [0] * pts.shape[0]
    # a way back that cannot be made (a trail point far inside an obstacle): the trail
    # starts again where the robot is, and work only it reached is out of reach
    p = FrontierPlanner(1, cfg, np.random.default_rng(0))
    p.observe(0, sensor(0, np.array([B[0], B[1], 0.0])))
    p.trails.forget(0)
    p.trails.add(0, np.array([[0.0, -1.0], [-1.0, 0.0], B]))
    work = p.work_left()
    assert any(0 in i.robots for i in work.reachable)  # through the trail
    assert p._way_back(0, work, "test") is None
    np.testing.assert_allclose(p.trails.points(0), [B])
