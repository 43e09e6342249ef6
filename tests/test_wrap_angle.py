"""wrap_angle keeps the convention [-pi, pi) at its edges, where a bare remainder fails."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from perception import wrap_angle
from sim.tank import wrap


def test_just_below_minus_pi_wraps_below_plus_pi() -> None:
    a = np.nextafter(-math.pi, -4.0)
    assert (a + math.pi) % (2 * math.pi) - math.pi == math.pi  # the bare formula's failure
    w = float(wrap_angle(a))
    assert -math.pi <= w < math.pi
    assert -math.pi <= wrap(float(a)) < math.pi


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_range_and_equivalence(a: float) -> None:
    w = float(wrap_angle(a))
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)
    assert wrap(a) == w
