"""``fleet.run.run``: files, summary values, determinism, caps, failure and rerun."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import planning
import worlds
from fleet.config import OutputConfig, RunConfig, load_config
from fleet.run import WALL_CLOCK_KEYS, resolve_world, run, strip_wall_clock

DATA = Path(__file__).resolve().parents[1] / "data" / "worlds"
SMALL = "fig8"  # four circles, three observers: a short run (two steps each)


def _run(tmp_path, run_id, **kwargs):
    config = RunConfig(**{"world": SMALL, **kwargs})
    return run(config, OutputConfig(out_dir=tmp_path, run_id=run_id, no_record=True))


@pytest.fixture(scope="module")
def done_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    result = run(RunConfig(world=SMALL), OutputConfig(out_dir=out, run_id="a"))
    return result


def test_completed_run_writes_its_files(done_run):
    d = done_run.run_dir
    assert (d / "summary.json").is_file() and (d / "config.toml").is_file()
    assert (d / "recording.rrd").stat().st_size > 1000
    on_disk = json.loads((d / "summary.json").read_text())
    assert on_disk["ended"] == "finished" == done_run.ended
    assert on_disk["steps"] == done_run.summary["steps"]


def test_summary_fields_have_sane_types_and_values(done_run):
    s = done_run.summary
    world = resolve_world(SMALL)
    n = len(world.starts)
    assert s["robots"] == n
    per = s["steps"]["per_robot"]
    assert len(per) == n and all(isinstance(k, int) and k >= 1 for k in per)
    assert s["steps"]["total"] == sum(per) > n  # somebody moved
    lengths = s["path_length_m"]["per_robot"]
    assert len(lengths) == n and all(x >= 0 for x in lengths) and sum(lengths) > 0.1
    assert s["path_length_m"]["total"] == pytest.approx(sum(lengths))
    cov = s["coverage"]["boundary"]
    assert 0.9 <= cov <= 1.0  # a completed run saw (nearly) all of the boundary
    assert s["coverage"]["samples"] > 100
    iou = s["map_error"]["free_iou"]
    assert 0.5 < iou <= 1.0
    assert 0 <= s["map_error"]["mean_m"] < 0.05
    xmin, ymin, xmax, ymax = world.domain
    for pose in s["final_poses"]:
        assert xmin < pose["x"] < xmax and ymin < pose["y"] < ymax
        assert -math.pi <= pose["yaw"] < math.pi
    assert [len(v) for v in s["vantage_points"]] == per
    assert s["sim_time_s"] > 0 and s["wall_time_s"] >= 0
    assert isinstance(s["version"], str) and s["version"]
    assert set(WALL_CLOCK_KEYS) <= set(s)


def test_same_seed_gives_identical_summary_and_other_seed_differs(tmp_path):
    a = _run(tmp_path, "a", lidar="rplidar", seed=3)
    b = _run(tmp_path, "b", lidar="rplidar", seed=3)
    c = _run(tmp_path, "c", lidar="rplidar", seed=4)
    assert strip_wall_clock(a.summary) == strip_wall_clock(b.summary)
    # range noise differs between seeds, so do the vantage points and the map error
    va = np.concatenate([np.asarray(v) for v in a.summary["vantage_points"]])
    vc = np.concatenate([np.asarray(v) for v in c.summary["vantage_points"]])
    assert va.shape != vc.shape or not np.array_equal(va, vc)
    assert a.summary["map_error"]["mean_m"] != c.summary["map_error"]["mean_m"]


def test_noisy_runs_see_what_they_call_explored(tmp_path):
    """fig7 with the rplidar range noise, seed 4, ended "completed" with 75 % of the
    boundary seen: rescans of the surface next to a horizon, placed behind it by the noise,
    counted as seeing its hidden side (a fixed 2 cm shadow tolerance)."""
    result = run(RunConfig(world="fig7", lidar="rplidar", seed=4),
                 OutputConfig(out_dir=tmp_path, run_id="s4", no_record=True))
    assert result.ended == "finished"
    assert result.summary["coverage"]["boundary"] >= 0.95 > 0.754


def test_the_summary_says_why_the_planner_stopped(tmp_path, done_run):
    """A run that saw everything says finished; one whose only work left lies behind a
    door too narrow for the tank says unreachable, how much frontier is left and where, in
    the summary, the DONE event, the sweep row and the one-line report."""
    from fleet.cli.run_cmd import format_summary
    from fleet.sweep import result_row

    end = done_run.summary["planner_end"]
    assert end["reason"] == "finished" and end["work"]["clusters"] == 0
    assert done_run.summary["events"][-2]["text"] == "done: planner done (finished)"
    door = str(DATA / "narrow_door.toml")
    stuck = run(RunConfig(world=door, max_steps=60),
                OutputConfig(out_dir=tmp_path, run_id="stuck", no_record=True))
    assert stuck.ended == "unreachable"
    end = stuck.summary["planner_end"]
    work = end["work"]
    assert end["reason"] == "unreachable" and work["unreachable_clusters"] >= 1
    assert work["reachable_clusters"] == 0 and work["unreachable_frontier_m"] > 0.1
    # what is left lies beyond the wall at x = 2 m
    assert all(x > 1.9 for x, _ in work["unreachable_at"])
    texts = [e["text"] for e in stuck.summary["events"]]
    assert f"done: planner done (unreachable: {work['text']})" in texts
    row = result_row(stuck.summary)
    assert row["stop_reason"] == "unreachable"
    first = format_summary(stuck).splitlines()[0]
    assert first == f"run stuck: unreachable ({work['text']})"
    assert format_summary(done_run).splitlines()[0].endswith(": finished")
    assert stuck.summary["coverage"]["boundary"] < 0.9  # the box behind the door is unseen


def test_config_toml_reruns_to_the_same_summary(tmp_path):
    first = _run(tmp_path, "first", lidar="rplidar", seed=7, mode="sequential")
    config = load_config(first.config_path)
    assert config.seed == 7 and config.mode.value == "sequential"
    again = run(config, OutputConfig(out_dir=tmp_path, run_id="again", no_record=True))
    assert strip_wall_clock(again.summary) == strip_wall_clock(first.summary)


def test_step_cap_and_time_cap_end_the_run(tmp_path):
    capped = _run(tmp_path, "cap", max_steps=2)
    assert capped.ended == "step_cap"
    assert max(capped.summary["steps"]["per_robot"]) == 2
    timed = _run(tmp_path, "time", max_sim_time_s=0.05)
    assert timed.ended == "time_cap"
    assert timed.summary["sim_time_s"] == pytest.approx(0.05, abs=2 / 240)


def test_a_run_failing_half_way_still_writes_a_summary(tmp_path, monkeypatch):
    original = planning.HorizonPlanner.next_targets
    calls = {"n": 0}

    def failing(self, ready):
        out = original(self, ready)
        if out:
            calls["n"] += 1
            if calls["n"] == 2:
                raise RuntimeError("planner lost its map")
        return out

    monkeypatch.setattr(planning.HorizonPlanner, "next_targets", failing)
    result = _run(tmp_path, "broken")
    assert result.ended == "failed: RuntimeError: planner lost its map"
    s = json.loads(result.summary_path.read_text())
    assert s["ended"] == result.ended
    assert s["steps"]["total"] >= len(s["steps"]["per_robot"]) + 1  # it got somewhere first
    assert 0.0 < s["coverage"]["boundary"] < 1.0


def test_interrupt_writes_summary_then_reraises(tmp_path, monkeypatch):
    def interrupt(self, ready):
        raise KeyboardInterrupt

    monkeypatch.setattr(planning.HorizonPlanner, "next_targets", interrupt)
    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, "ctrlc")
    s = json.loads((tmp_path / "ctrlc" / "summary.json").read_text())
    assert s["ended"] == "interrupted"
    assert s["steps"]["per_robot"] == [1] * s["robots"]  # only the first scans happened


def test_more_robots_than_starts_are_placed_in_free_space(tmp_path):
    world = resolve_world(SMALL)
    n = len(world.starts) + 2
    result = _run(tmp_path, "many", robots=n, max_steps=1)
    starts = [v[0] for v in result.summary["vantage_points"]]
    assert len(starts) == n
    free = world.free_space()
    import shapely

    assert all(shapely.contains_xy(free, x, y) for x, y, _ in starts)
    got = np.array([s[:2] for s in starts[: len(world.starts)]])
    want = np.array([(p.x, p.y) for p in world.starts])
    assert np.abs(got - want).max() < 1e-4  # telemetry carries float32 positions


def test_unknown_world_is_a_value_error_and_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match="nosuch"):
        run(RunConfig(world="nosuch"), OutputConfig(out_dir=tmp_path / "o"))
    assert not (tmp_path / "o").exists()


def test_algorithm_1_as_printed_stops_with_its_list_and_says_work_was_left(tmp_path):
    """``stop = horizons`` ends when the list of horizons is empty, and the end names the
    reachable work it leaves; the default goes on to it. In the office test world the
    tank's list empties with frontier left in the rooms; going on, the run ends only on
    the pocket behind the north-east desk, whose 0.3 m gap no tank passes."""
    office = str(DATA / "office.toml")
    printed = run(RunConfig(world=office, stop="horizons"),
                  OutputConfig(out_dir=tmp_path, run_id="printed", no_record=True))
    assert printed.ended == "horizon_list_empty"
    assert printed.summary["planner_end"]["work"]["reachable_clusters"] >= 1
    assert 'stop = "horizons"' in printed.config_path.read_text()
    goes_on = run(RunConfig(world=office), OutputConfig(out_dir=tmp_path, run_id="on", no_record=True))
    work = goes_on.summary["planner_end"]["work"]
    assert goes_on.ended == "unreachable" and work["reachable_clusters"] == 0
    assert all(x > 3.9 and y > 3.3 for x, y in work["unreachable_at"])
    assert goes_on.summary["steps"]["total"] > printed.summary["steps"]["total"]


def test_the_perception_flag_picks_the_station_estimators():
    """``perception = robust`` gives the station the noise-robust estimators, the default
    the paper's; the choice survives config.toml."""
    import perception
    import sim
    from fleet.cli.run_cmd import config_from_args
    from fleet.cli import build_parser
    from fleet.config import config_from_toml, config_to_toml
    from fleet.run.planners import visibility_config

    world = resolve_world("fig7")
    lidar = sim.LidarConfig.preset("rplidar")
    paper = visibility_config(RunConfig(), world, lidar)
    robust_config = RunConfig(perception="robust", lidar="rplidar")
    robust = visibility_config(robust_config, world, lidar)
    assert paper.curvature_method is perception.CurvatureMethod.ENO
    assert paper.edge_test is perception.EdgeTest.EQ4
    assert robust.curvature_method is perception.CurvatureMethod.ARC_FIT
    assert robust.edge_test is perception.EdgeTest.CONFIRMED
    # the paper's path takes the sensor's figure; the robust one adds the link's rounding
    # to whole centimetres in quadrature (2 mm and 2.9 mm: 3.5 mm)
    assert paper.noise_sigma_m == lidar.sigma_m
    assert robust.noise_sigma_m == pytest.approx(math.hypot(lidar.sigma_m, 0.01 / math.sqrt(12)), rel=1e-12)
    assert robust.noise_sigma_rel == paper.noise_sigma_rel == lidar.sigma_rel
    assert config_from_toml(config_to_toml(robust_config)) == robust_config
    args = build_parser().parse_args(["run", "--perception", "robust"])
    assert config_from_args(args).perception.value == "robust"


def test_robust_curvature_at_a_discs_tangents_from_scans_the_link_has_carried():
    """The ideal sensor's scans reach the station rounded to whole centimetres
    (``OBSTACLE_DISTANCE``); counted as noise, the rounding sizes the robust fits, and the
    curvature at fig6's disc (radius 0.6 m: 1.667/m) reads within 20 % at every tangent
    horizon seen from 20 seeded poses."""
    import sim
    from fleet.mavlink_profile import messages_to_sectors, scan_to_messages
    from fleet.run.planners import visibility_config
    from perception import Scan, visibility

    world = resolve_world("fig6")
    lidar = sim.LidarConfig.preset("ideal")
    cfg = visibility_config(RunConfig(world="fig6", perception="robust"), world, lidar)
    caster = worlds.ray_caster(world)
    rng = np.random.default_rng(3)
    angles = np.linspace(-math.pi, math.pi, lidar.n_beams, endpoint=False)
    centre = np.array([0.0, 0.5])
    kappas = []
    for _ in range(20):
        pose = np.array([rng.uniform(-1.8, 1.8), rng.uniform(-1.8, -0.7), rng.uniform(-3.0, 3.0)])
        exact = Scan(angles=angles, ranges=caster.cast(pose[:2], angles + pose[2]), pose=pose, max_range_m=lidar.max_range_m)
        got = messages_to_sectors(scan_to_messages(exact))
        vis = visibility(Scan(angles=got.angles, ranges=got.ranges, pose=pose, max_range_m=got.max_range_m), cfg)
        kappas += [h.curvature for h in vis.horizons if np.hypot(*(np.asarray(h.near) - centre)) < 0.62]
    kappas = np.array(kappas)
    assert kappas.size >= 30
    assert np.all(np.abs(kappas * 0.6 - 1.0) <= 0.2), np.round(kappas, 2)
