"""Ground-truth metrics on hand-made worlds with hand-computed answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from fleet import metrics
from worlds import Obstacle, ObstacleKind, Pose2, World


def _world(*boxes) -> World:
    obstacles = tuple(
        Obstacle(f"box{i}", ObstacleKind.BOX, shapely.box(*b)) for i, b in enumerate(boxes)
    )
    return World("hand", (-3.0, -3.0, 3.0, 3.0), obstacles, (Pose2(0.0, 2.5),))


UNIT_BOX = (-0.5, -0.5, 0.5, 0.5)


def test_samples_are_about_one_centimetre_apart_on_the_boundary():
    w = _world(UNIT_BOX)
    s = metrics.boundary_samples(w)
    assert s.shape == (400, 2)
    d = np.asarray(shapely.distance(shapely.points(s), shapely.box(*UNIT_BOX).exterior))
    assert d.max() < 1e-12


@pytest.mark.parametrize(
    ("vantages", "expected"),
    [
        ([[0.0, 2.5]], 0.25),  # one face
        ([[2.5, 2.5]], 0.50),  # two faces from the corner diagonal
        ([[0.0, 2.5], [0.0, -2.5]], 0.50),  # two opposite faces
        ([[2.5, 0.0], [0.0, 2.5], [-2.5, 0.0], [0.0, -2.5]], 1.0),
    ],
)
def test_coverage_of_a_box_counts_the_faces_seen(vantages, expected):
    cov = metrics.boundary_coverage(_world(UNIT_BOX), np.array(vantages))
    assert cov == pytest.approx(expected, abs=0.005)


def test_tracked_coverage_rises_face_by_face_to_the_whole_run_figure():
    tracker = metrics.CoverageTracker(_world(UNIT_BOX))
    got = [tracker.add(np.array(v)) for v in ([0.0, 2.5], [0.0, 2.5], [2.5, 0.0], [0.0, -2.5], [-2.5, 0.0])]
    assert got == pytest.approx([0.25, 0.25, 0.5, 0.75, 1.0], abs=0.005)
    assert tracker.seen.sum() == 400
    assert metrics.CoverageTracker(_world()).add(np.zeros(2)) == 1.0  # nothing to see


def test_sensor_range_limits_coverage():
    # From (0, 2) with range 1.55 m, the top face y = 0.5 is seen for |x| <= sqrt(1.55^2 - 1.5^2).
    half = math.sqrt(1.55**2 - 1.5**2)
    cov = metrics.boundary_coverage(_world(UNIT_BOX), np.array([[0.0, 2.0]]), max_range_m=1.55)
    assert cov == pytest.approx(2 * half / 4.0, abs=0.005)


def test_occluder_hides_part_of_the_face_behind_it():
    # A thin box [-1, 0] x [1.1, 1.2] between the vantage (0.1, 2.5) and the unit box.
    # Unit box top face seen for x > 0.1 - 0.1 / 0.7 (the ray's x at y = 1.1 must be > 0);
    # the thin box shows its top (1 m) and its right end (0.1 m). Total boundary 4 + 2.2 m.
    w = _world(UNIT_BOX, (-1.0, 1.1, 0.0, 1.2))
    seen_top = 0.5 - (0.1 - 0.1 / 0.7)
    expected = (seen_top + 1.0 + 0.1) / 6.2
    cov = metrics.boundary_coverage(w, np.array([[0.1, 2.5]]))
    assert cov == pytest.approx(expected, abs=0.005)


def test_no_vantage_sees_nothing_and_no_obstacle_is_full():
    assert metrics.boundary_coverage(_world(UNIT_BOX), np.zeros((0, 2))) == 0.0
    empty = World("empty", (-1.0, -1.0, 1.0, 1.0), (), (Pose2(0.0, 0.0),))
    assert metrics.boundary_coverage(empty, np.array([[0.0, 0.0]])) == 1.0


def test_map_error_distances_and_iou():
    w = _world(UNIT_BOX)
    # Two points 0.1 m and 0.3 m from the box, one on it.
    pts = np.array([[0.0, 0.6], [0.8, 0.0], [0.5, 0.2]])
    # A 2 x 2 grid of 3 m cells: every cell centre (+-1.5, +-1.5) is in true free space.
    centres = np.array([[[-1.5, -1.5], [1.5, -1.5]], [[-1.5, 1.5], [1.5, 1.5]]])
    free = np.array([[True, False], [True, True]])
    err = metrics.map_error(w, pts, free, centres)
    assert err.mean_m == pytest.approx(0.4 / 3, abs=1e-12)
    assert err.max_m == pytest.approx(0.3, abs=1e-12)
    assert err.n_points == 3
    assert err.free_iou == pytest.approx(0.75)


def test_domain_walls_count_as_true_boundary_for_map_error():
    w = _world(UNIT_BOX)
    d = metrics.boundary_distance(w, np.array([[2.9, 0.0], [0.0, -3.0]]))
    assert d == pytest.approx([0.1, 0.0], abs=1e-12)


def test_path_length():
    assert metrics.path_length([[0, 0], [3, 4], [3, 0]]) == pytest.approx(9.0)
    assert metrics.path_length([[1, 1]]) == 0.0
