"""Reading the hit fractions out of pybullet's result tuples by their memory."""

from __future__ import annotations

from operator import itemgetter

import numpy as np
import pybullet as p
import pytest

import sim.result_tuples as rt
from sim.result_tuples import LAYOUT_OK, read_field


def python_read(outer, field):
    return np.fromiter(map(itemgetter(field), outer), dtype=float, count=len(outer))


def walk(outer, field=2):
    """The compiled walk alone: ``(items it read, what it wrote)``."""
    out = np.full(len(outer), np.nan)
    done = rt._walk(id(outer), len(outer), field, rt._TUPLE_TYPE, rt._FLOAT_TYPE, out)
    return done, out


def test_this_interpreter_takes_the_compiled_walk():
    # CI runs CPython: were the layout check to fail here, read_field would read through
    # Python only and the walk would go unused.
    assert LAYOUT_OK


def test_pybullet_fractions_bit_for_bit():
    client = p.connect(p.DIRECT)
    try:
        cube = p.createCollisionShape(p.GEOM_BOX, halfExtents=[1.0, 1.0, 1.0], physicsClientId=client)
        p.createMultiBody(0, cube, physicsClientId=client)
        rng = np.random.default_rng(5)
        n = 700
        starts = np.column_stack([np.full(n, -5.0), rng.uniform(-1.5, 1.5, n), np.zeros(n)])
        ends = starts + [10.0, 0.0, 0.0]
        res = p.rayTestBatch(starts, ends, physicsClientId=client)
        expected = python_read(res, 2)
        # The walk itself reads every item, and read_field gives the same.
        done, walked = walk(res)
        assert done == n
        assert walked.tobytes() == expected.tobytes()
        out = np.full(n, np.nan)
        read_field(res, 2, out)
        assert out.tobytes() == expected.tobytes()
        # A real mix: hits on the face x = -1 (fraction 0.4) and misses (exactly 1).
        inside = np.abs(starts[:, 1]) < 1.0
        assert 300 < np.count_nonzero(inside) < n - 100
        np.testing.assert_allclose(out[inside], 0.4, atol=1e-6)
        assert np.all(out[~inside] == 1.0)
    finally:
        p.disconnect(client)


Hit = type("Hit", (tuple,), {})
Fraction = type("Fraction", (float,), {})


@pytest.mark.parametrize("odd", [
    (0, 1, 7),  # an int where the float should be
    Hit((0, 1, 9.5)),  # a tuple subclass
    (0, 1, Fraction(2.5)),  # a float subclass
    (0, 1),  # too short
    [0, 1, 3.5],  # a list
], ids=["int", "tuple-subclass", "float-subclass", "short", "list"])
@pytest.mark.parametrize("at", [0, 5, 11])
def test_the_walk_stops_at_the_first_item_it_cannot_read(odd, at):
    items = [(0, 1, 0.25 * i) for i in range(12)]
    items[at] = odd
    outer = tuple(items)
    done, walked = walk(outer)
    assert done == at
    np.testing.assert_array_equal(walked[:at], [0.25 * i for i in range(at)])
    assert np.all(np.isnan(walked[at:]))  # nothing written from there on


def test_from_the_first_odd_item_python_reads_the_rest():
    outer = tuple((0, 1, 0.25 * i, (0.0,)) for i in range(12))
    odd = list(outer)
    odd[5] = (0, 1, 7)
    odd[8] = Hit((0, 1, 9.5))
    out = read_field(tuple(odd), 2, np.empty(12))
    np.testing.assert_array_equal(out, [0.0, 0.25, 0.5, 0.75, 1.0, 7.0, 1.5, 1.75, 9.5, 2.25, 2.5, 2.75])
    assert read_field([(0, 0, 1.5), (0, 0, np.float64(2.5))], 2, np.empty(2)).tolist() == [1.5, 2.5]
    assert read_field((), 2, np.empty(0)).shape == (0,)


def test_a_tuple_too_short_is_python_s_error_and_a_wrong_out_is_refused():
    with pytest.raises(IndexError):
        read_field(((0, 0, 1.0), (0, 0)), 2, np.empty(2))
    good = ((0, 0, 1.0), (0, 0, 2.0))
    with pytest.raises(ValueError, match=r"expected writable contiguous float64 \(2,\)"):
        read_field(good, 2, np.empty(3))
    with pytest.raises(ValueError, match="float32"):
        read_field(good, 2, np.empty(2, dtype=np.float32))
    with pytest.raises(ValueError, match="contiguous"):
        read_field(good, 2, np.empty(4)[::2])
    frozen = np.empty(2)
    frozen.setflags(write=False)
    with pytest.raises(ValueError, match="writable"):
        read_field(good, 2, frozen)


def test_without_the_layout_everything_is_read_through_python(monkeypatch):
    outer = tuple((0, 1, 0.1 * i) for i in range(50))
    fast = read_field(outer, 2, np.empty(50))
    monkeypatch.setattr(rt, "LAYOUT_OK", False)

    def no_walk(*args):
        raise AssertionError("the compiled walk ran without the layout")

    monkeypatch.setattr(rt, "_walk", no_walk)
    slow = rt.read_field(outer, 2, np.empty(50))
    assert slow.tobytes() == fast.tobytes() == python_read(outer, 2).tobytes()
