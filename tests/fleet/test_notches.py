"""Generated Fig. 5 worlds whose notches Algorithm 1's horizons leave unseen: the runs say
``finished`` only after looking into them (:mod:`planning.slits`)."""

from __future__ import annotations

import pytest

from fleet.run import OutputConfig, RunConfig, run


def _run(tmp_path, world):
    cfg = RunConfig(world=world, body="point", motion="teleport", lidar="ideal")
    return run(cfg, OutputConfig(out_dir=tmp_path, no_record=True, progress=False)).summary


@pytest.mark.parametrize("world", ["fig5@871", "fig5@649"])
def test_a_slit_is_filled_only_once_the_surface_past_its_kink_was_seen(world, tmp_path, monkeypatch):
    """Without the test past the kink (any point within 100 chord lengths then passes), these
    runs finish with the junction behind a grazing chord unseen (98.7 % and 98.9 % of the
    boundary); with it they look there first."""
    with monkeypatch.context() as m:
        m.setattr("planning.slits.KINK_FILL", 100.0)
        loose = _run(tmp_path / "loose", world)
    strict = _run(tmp_path / "strict", world)
    assert loose["ended"] == strict["ended"] == "finished"
    assert loose["coverage"]["boundary"] < 0.99 <= strict["coverage"]["boundary"]
    assert strict["steps"]["total"] > loose["steps"]["total"]
