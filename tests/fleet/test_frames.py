from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fleet.frames import (
    body_to_world,
    enu_to_ned,
    frd_offset_to_ned,
    ned_to_enu,
    yaw_enu_to_ned,
    yaw_ned_to_enu,
)

finite = st.floats(-1e4, 1e4, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite), min_size=1, max_size=20), st.floats(-10, 10))
def test_enu_ned_round_trip_is_identity(points, yaw):
    p = np.array(points)
    assert np.array_equal(ned_to_enu(enu_to_ned(p)), p)
    assert np.array_equal(ned_to_enu(enu_to_ned(p[:, :2])), p[:, :2])
    back = yaw_ned_to_enu(yaw_enu_to_ned(yaw))
    assert abs(math.remainder(float(back) - yaw, 2 * math.pi)) < 1e-9
    assert -math.pi <= float(back) < math.pi


def test_axes_and_headings_map_as_documented():
    # east in ENU is +y (east) in NED; up is -z (down)
    assert enu_to_ned(np.array([1.0, 0.0, 2.0])).tolist() == [0.0, 1.0, -2.0]
    assert enu_to_ned(np.array([0.0, 3.0])).tolist() == [3.0, 0.0]
    # facing east (ENU yaw 0) is heading 90 deg; facing north (ENU yaw pi/2) is heading 0
    assert abs(float(yaw_enu_to_ned(0.0)) - math.pi / 2) < 1e-12
    assert abs(float(yaw_enu_to_ned(math.pi / 2))) < 1e-12
    # facing west: heading -90 deg (= 270)
    assert abs(float(yaw_enu_to_ned(math.pi)) + math.pi / 2) < 1e-12


def test_body_offsets_rotate_with_heading():
    # facing north, 1 m forward and 1 m left in ENU body axes is (-1, 1) in the world
    assert np.allclose(body_to_world(np.array([1.0, 1.0]), math.pi / 2), [-1.0, 1.0])
    # heading 90 deg (east): 2 m forward, 1 m right is 1 m south, 2 m east
    n, e = frd_offset_to_ned(2.0, 1.0, math.pi / 2)
    assert abs(n + 1.0) < 1e-12 and abs(e - 2.0) < 1e-12


def test_bad_shapes_are_named():
    import pytest

    with pytest.raises(ValueError, match="shape"):
        enu_to_ned(np.zeros((3, 4)))
