"""The first run after an install says that it compiles kernels, and how far it has got."""

from __future__ import annotations

import io
import types

import numba

from fleet.kernel_feedback import LABEL, kernel_feedback


def _kernel(module: str):
    """A fresh jitted function that numba counts as defined in ``module``."""
    ns = types.ModuleType(module)
    exec("def f(x):\n    return x + 1\n", ns.__dict__)
    ns.f.__module__ = module
    return numba.njit(ns.f)


def test_compiles_are_counted_and_shown_as_lines_in_a_pipe():
    out = io.StringIO()
    ours, theirs = _kernel("perception.fake_kernels"), _kernel("elsewhere.kernels")
    with kernel_feedback(stream=out) as seen:
        assert ours(1) == 2 and ours(2) == 3  # compiled once, then called
        assert ours(1.5) == 2.5  # a second signature is a second compilation
        assert theirs(1) == 2  # not the project's: not counted
    assert seen.compiled == ["perception.fake_kernels.f"] * 2
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert lines[0].startswith(f"{LABEL}: 0 compiled [00:")
    assert lines[0].endswith("now perception.fake_kernels.f]")
    assert lines[-1].startswith(f"{LABEL}: 2 compiled [")
    assert "later runs load them at once" in lines[-1]


def test_nothing_is_shown_when_nothing_compiles_or_when_quiet():
    out = io.StringIO()
    with kernel_feedback(stream=out) as seen:
        pass
    assert seen.compiled == [] and out.getvalue() == ""
    quiet = io.StringIO()
    k = _kernel("sim.fake_kernels")
    with kernel_feedback(enabled=False, stream=quiet) as seen:
        assert k(3) == 4
    assert seen.compiled == ["sim.fake_kernels.f"] and quiet.getvalue() == ""
