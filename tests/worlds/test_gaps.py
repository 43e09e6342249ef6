"""worlds.gaps: the gaps a body cannot pass and the room it cannot get to, and
``fleet worlds check --body`` warning about both."""

from __future__ import annotations

from pathlib import Path

import pytest

import worlds
from fleet.cli import main
from worlds.gaps import fit_report, narrow_gaps, reachable_space

DATA = Path(__file__).parents[1] / "data" / "worlds"
TANK_BUFFER_M = 0.245


def test_a_door_narrower_than_two_buffers_is_named_with_its_width_and_place():
    world = worlds.load_world(DATA / "narrow_door.toml")
    gaps = narrow_gaps(world, TANK_BUFFER_M)
    assert len(gaps) == 1
    (gap,) = gaps
    assert {gap.a, gap.b} == {"wall_low", "wall_high"}
    assert gap.width_m == pytest.approx(0.30, abs=1e-6)
    assert gap.at[0] == pytest.approx(1.95, abs=0.06) and gap.at[1] == pytest.approx(1.5, abs=0.05)
    assert narrow_gaps(world, 0.1) == []  # a 0.2 m body passes


def test_the_room_behind_the_door_is_cut_off_for_the_tank_only():
    world = worlds.load_world(DATA / "narrow_door.toml")
    everywhere = reachable_space(world, TANK_BUFFER_M, start=(float("inf"), float("inf")))
    from_start = reachable_space(world, TANK_BUFFER_M)
    cut = everywhere.difference(from_start)
    assert cut.area / everywhere.area == pytest.approx(0.444, abs=0.01)
    assert cut.centroid.x > 2.0  # beyond the wall at x = 2 m
    lines = fit_report(world, TANK_BUFFER_M)
    assert len(lines) == 2 and "0.300 m" in lines[0] and "44.4 %" in lines[1]
    wide = worlds.load_world(DATA / "wide_door.toml")
    assert fit_report(wide, TANK_BUFFER_M) == []


@pytest.mark.parametrize("seed", range(6))
def test_generated_fig5_worlds_admit_the_body_they_are_made_for(seed):
    for buffer_m in (0.1, TANK_BUFFER_M):
        world = worlds.fig5_world(seed, clearance_m=buffer_m)
        assert narrow_gaps(world, buffer_m) == []


def test_check_warns_for_the_body_and_still_exits_zero(capsys):
    door = str(DATA / "narrow_door.toml")
    assert main(["worlds", "check", "--body", "tank", door, "fig7"]) == 0
    cap = capsys.readouterr()
    out = cap.out.splitlines()
    assert len(out) == 3 and all(line.startswith(f"{door}: warning: ") for line in out)
    assert "narrower than the body needs (0.491 m)" in out[0]
    # the room behind the door is out of reach, and so is the half of the boundary in it
    share = float(out[2].split("at most ")[1].split(" %")[0])
    assert out[2].endswith("of the obstacle boundary from where it can go from start 0")
    assert 45.0 < share < 60.0
    assert f"{door}: ok (3 warning(s) for the tank)" in cap.err and "fig7: ok\n" in cap.err
    assert main(["worlds", "check", "--body", "point", door]) == 0
    assert capsys.readouterr().out == ""
