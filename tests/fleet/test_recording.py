"""The recorder, read back with rerun.chunk.RrdReader: paths, steps, poses, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fleet.recording import NullRecorder, Recorder, RecorderError, Recording, summarize
from fleet.recording import colors, mapgrid
from fleet.recording import entities as ent
from fleet.recording import recorder as recorder_mod
from tests.fleet.test_recording_support import scripted_run, small_world


def _record(path, **kwargs):
    run_kwargs = {k: kwargs.pop(k) for k in ("seed", "n_steps", "fail_at_step") if k in kwargs}
    with Recorder(path, world=small_world(), **kwargs) as rec:
        info = scripted_run(rec, **run_kwargs)
    return info


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("run-a") / "recording.rrd"
    info = _record(path)
    return path, info, Recording(path)


def test_documented_paths_exist_and_nothing_else(recorded):
    path, _, recording = recorded
    paths = set(recording.entity_paths)
    expected = {"/" + p.lstrip("/") for p in ent.static_paths()}
    expected |= {f"/{p}" for r in (0, 1) for p in ent.robot_paths(r)}
    expected |= {f"/{ent.MAP_GRID}", f"/{ent.EVENTS}", f"/{ent.WORLD_TARGET}",
                 "/metrics/coverage", "/metrics/open_horizons", "/metrics/planned_length/0",
                 "/metrics/planned_length/1", "/metrics/path_length/0", "/metrics/path_length/1",
                 "/metrics/open_horizons/0",
                 "/link/0/loss", "/link/0/latency_ms",
                 "/perception/0/edge", "/robots/1/target", "/robots/1/path"}
    assert expected <= paths, sorted(expected - paths)
    undocumented = [p for p in paths if not ent.is_documented(p)]
    assert undocumented == []


def test_vantage_steps_on_step_timeline_equal_what_was_logged(recorded):
    _, info, recording = recorded
    summary = recording.summary()
    assert summary["vantage_steps"] == {str(r): n for r, n in info["steps"].items()}
    assert summary["vantage_steps"] == {"0": 4, "1": 4}
    # The step timeline counts the fleet's vantage steps: 2 robots x 4 steps -> 1..8.
    assert summary["timelines"]["step"]["min"] == 1
    assert summary["timelines"]["step"]["max"] == 8
    assert summary["timelines"]["sim_time"]["max"] == pytest.approx(info["t_end"], abs=1e-9)
    assert set(summary["timelines"]) == {ent.SIM_TIME, ent.STEP}  # no wall clock, no ticks


def test_last_logged_poses_equal_final_poses(recorded):
    _, info, recording = recorded
    last = recording.last_poses()
    assert sorted(last) == [0, 1]
    for robot, (t, x, y, yaw) in info["final_poses"].items():
        lt, lx, ly, lyaw = last[robot]
        assert lt == pytest.approx(t, abs=1e-9)
        assert lx == pytest.approx(x, abs=1e-5) and ly == pytest.approx(y, abs=1e-5)
        assert math.remainder(lyaw - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)


def test_pose_and_scan_rates_are_limited(recorded):
    _, info, recording = recorded
    # 120 ticks of 0.05 s = 6 s per robot: at 10 Hz that is 60 pose rows on sim_time
    # (+ 4 vantage rows on step only). Scans are offered every 0.15 s and kept when 0.5 s
    # have passed since the last kept one, so every 0.6 s: 3 + 2 + 2 + 2, and the 4 vantage
    # scans (t = 1.5, 3, 4.5, 6) are always kept.
    base = recording.rows(ent.robot_base(0))
    on_time = np.isfinite(base.times[ent.SIM_TIME])
    assert 58 <= on_time.sum() <= 62
    assert np.count_nonzero(~on_time & np.isfinite(base.times[ent.STEP])) == 4
    raw = recording.rows(ent.robot_lidar_raw(0))
    t = raw.times[ent.SIM_TIME]
    assert raw.n_rows == 9 + 4
    vantage = np.isin(np.round(t, 6), [1.5, 3.0, 4.5, 6.0])
    assert vantage.sum() == 4
    assert np.all(np.diff(t)[~vantage[1:]] >= 0.5 - 1e-9)


def test_lidar_decimation_keeps_every_kth_beam(tmp_path):
    full = Recording(_save(tmp_path / "a.rrd", lidar_decimation=1))
    third = Recording(_save(tmp_path / "b.rrd", lidar_decimation=3))
    n_full = [len(p) for p in full.rows(ent.robot_lidar_raw(1)).values("Points3D:positions")]
    n_third = [len(p) for p in third.rows(ent.robot_lidar_raw(1)).values("Points3D:positions")]
    assert len(n_full) == len(n_third)
    # 330 of 360 beams return; every third beam: 110 of 120 kept beams return.
    assert set(n_full) == {330} and set(n_third) == {110}


def _save(path, **kwargs):
    _record(path, **kwargs)
    return path


def test_same_sequence_gives_equal_summaries_and_other_data_does_not(tmp_path):
    a = summarize(_save(tmp_path / "x" / "recording.rrd", seed=5))
    b = summarize(_save(tmp_path / "y" / "recording.rrd", seed=5))
    c = summarize(_save(tmp_path / "z" / "recording.rrd", seed=6))
    assert a == b
    assert a["rows"] > 300
    assert c["entities"].keys() == a["entities"].keys()
    assert c["content_hash"] != a["content_hash"]  # LIDAR noise differs with the seed


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_run_raising_half_way_leaves_a_readable_file(tmp_path, error, monkeypatch):
    path = tmp_path / "recording.rrd"
    given = {}
    if error is KeyboardInterrupt:
        real = recorder_mod.Recorder.log_map

        def interrupted(self, step, t_s, explored_map):
            real(self, step, t_s, explored_map)
            if self.fleet_step == 4:  # the second round of two robots
                raise KeyboardInterrupt

        monkeypatch.setattr(recorder_mod.Recorder, "log_map", interrupted)
    with pytest.raises(error):
        with Recorder(path, world=small_world()) as rec:
            given = rec._tracks  # what the recorder was last given, per robot
            scripted_run(rec, fail_at_step=2 if error is RuntimeError else None)
    recording = Recording(path)
    steps = {"0": 2, "1": 2}
    assert recording.vantage_steps() == steps
    texts = recording.rows(ent.EVENTS).first("TextLog:text")
    assert texts[-1].startswith(f"run aborted: {error.__name__}")
    for robot, track in given.items():
        t, x, y, _ = track.latest
        lt, lx, ly, _ = recording.last_poses()[robot]
        assert (lt, lx, ly) == pytest.approx((t, x, y), abs=1e-5)
    assert len(recording.maps()) == 2


def test_map_grid_round_trips(recorded):
    _, info, recording = recorded
    maps = recording.maps()
    assert [s for _, s, _ in maps] == [2, 4, 6, 8]
    t, step, grid = maps[-1]
    truth = info["map"]
    assert np.array_equal(grid.codes, mapgrid.encode(truth))
    assert np.array_equal(grid.free_mask, truth.free_mask & ~truth.occupied_mask)
    assert grid.origin == pytest.approx(truth.bounds[:2])
    assert grid.resolution_m == pytest.approx(truth.resolution_m)
    assert 0.05 < grid.free_mask.mean() < 0.9


def test_horizon_colours_follow_explored_flags(tmp_path):
    from perception import visibility
    from tests.fleet.test_recording_support import FakeState, fake_scan

    path = tmp_path / "h.rrd"
    scan = fake_scan(np.array([0.0, 0.0]), 0.0, 1.0, np.random.default_rng(1))
    vis = visibility(scan)
    k = len(vis.horizons)
    assert k >= 2
    flags = np.arange(k) % 2 == 0
    with Recorder(path, world=small_world()) as rec:
        rec.log_robot(0, 1.0, FakeState(0.0, 0.0, 0.0), 0.15)
        rec.log_visibility(0, 0, 1.0, vis, explored=flags)
        with pytest.raises(ValueError, match="explored flags"):
            rec.log_visibility(0, 1, 1.0, vis, explored=flags[:-1])
    got = Recording(path).rows(ent.perception_horizons(0)).values("Points3D:colors")[0]
    rgb = [((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255) for c in got]
    want = [tuple(colors.EXPLORED if f else colors.UNEXPLORED) for f in flags]
    assert rgb == want


def test_blueprint_and_properties_hold_no_wall_clock(recorded):
    from fleet.recording.blueprint_read import blueprint_views

    path, _, recording = recorded
    assert recording.has_blueprint
    views = blueprint_views(path)
    assert views["3-D scene"] == "3D" and views["Map (top-down)"] == "3D"
    assert views["rho(theta) robot 0"] == views["rho(theta) robot 1"] == "2D"
    assert views["Decisions and events"] == "TextLog"
    assert sorted(n for n, c in views.items() if c == "TimeSeries") == [
        "Distance driven and planned (m)", "Exploration (fraction)", "Link latency (ms)",
        "Link loss (fraction)", "Open horizons (count)", "Vantage steps (count)"]
    props = recording.rows("/__properties")
    assert sorted(props.columns) == ["RecordingInfo:name"]
    assert props.first("RecordingInfo:name") == [path.parent.name]


def test_range_colours_run_near_to_far():
    c = colors.range_colors(np.array([0.0, 1.0, 2.0, np.inf, 5.0]), 2.0)
    assert c.dtype == np.uint8 and c.shape == (5, 3)
    assert tuple(c[0]) == (48, 18, 59)
    assert tuple(c[2]) == tuple(c[3]) == tuple(c[4]) == (122, 4, 3)
    assert tuple(c[1]) == (163, 253, 60)  # the middle anchor


def test_bad_options_raise_before_anything_is_written(tmp_path, monkeypatch):
    world = small_world()
    with pytest.raises(RecorderError, match="connect URL"):
        Recorder(tmp_path / "a.rrd", world=world, connect="http://localhost:9876")
    with pytest.raises(RecorderError, match="lidar_decimation"):
        Recorder(tmp_path / "a.rrd", world=world, lidar_decimation=0)
    with pytest.raises(RecorderError, match="nothing to record"):
        Recorder(None, world=world)
    monkeypatch.setattr(recorder_mod, "find_viewer", lambda: None)
    with pytest.raises(RecorderError, match="pip install rerun-sdk"):
        Recorder(tmp_path / "b.rrd", world=world, spawn=True)
    assert not (tmp_path / "a.rrd").exists() and not (tmp_path / "b.rrd").exists()


def test_closed_recorder_refuses_and_bad_values_name_themselves(tmp_path):
    rec = Recorder(tmp_path / "c.rrd", world=small_world())
    with pytest.raises(ValueError, match="log level"):
        rec.log_event(0.0, "x", level="LOUD")
    with pytest.raises(ValueError, match="sim time"):
        rec.log_metrics(float("nan"), coverage=0.1)
    with pytest.raises(ValueError, match="robot id"):
        rec.log_robot(-1, 0.0, (0.0, 0.0, 0.0))
    rec.close()
    rec.close()  # idempotent
    with pytest.raises(RecorderError, match="closed"):
        rec.log_event(1.0, "late")
    assert Recording(tmp_path / "c.rrd").rows(ent.WORLD_OBSTACLES).n_rows == 1


def test_null_recorder_takes_a_whole_run_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with NullRecorder(tmp_path / "never.rrd", world=small_world()) as rec:
        info = scripted_run(rec)
    assert info["steps"] == {0: 4, 1: 4}
    assert rec.closed and list(tmp_path.iterdir()) == []


def test_trail_stays_bounded_and_spans_the_whole_drive(tmp_path):
    from tests.fleet.test_recording_support import FakeState

    path = tmp_path / "trail.rrd"
    with Recorder(path, world=small_world()) as rec:
        for k in range(2001):  # a 100 m zig-zag, 0.05 m a tick of 0.1 s
            x = -1.9 + 0.05 * (k % 76) if (k // 76) % 2 == 0 else 1.85 - 0.05 * (k % 76)
            y = -1.9 + 0.05 * (k // 76) * 0.1
            rec.log_robot(0, 0.1 * k, FakeState(x, y, 0.0), 0.15)
    rows = Recording(path).rows(ent.robot_trail(0))
    strips = rows.first("LineStrips3D:strips")
    assert max(len(s) for s in strips) <= recorder_mod.TRAIL_MAX_POINTS + 2
    assert 95 <= rows.n_rows <= 102  # every 2 s of 200 s, and once more on close
    last = np.asarray(strips[-1])
    assert last[0][:2] == pytest.approx([-1.9, -1.9], abs=1e-6)
    assert last[-1][:2] == pytest.approx([x, y], abs=1e-5)


def test_station_events_become_text_lines_and_decisions(tmp_path):
    from fleet.station import EventKind, StationEvent
    from planning import Decision, DecisionKind

    path = tmp_path / "events.rrd"
    d = Decision(1, np.array([0.5, 0.5]), np.array([[0.5, 0.5]]), DecisionKind.BACKTRACK,
                 "back to the vantage point that saw an open horizon", step=3)
    with Recorder(path, world=small_world()) as rec:
        rec.log_station_event(StationEvent(2.0, EventKind.COMMAND_RETRY, 0, "SET_MODE try 2"))
        rec.log_station_event(StationEvent(3.0, EventKind.DECISION, 1, "backtrack", decision=d))
        rec.log_station_event(StationEvent(4.5, EventKind.LOST, 0, "no heartbeat for 3.1 s",
                                           level="WARN"))
    recording = Recording(path)
    events = recording.rows(ent.EVENTS)
    texts = events.first("TextLog:text")
    assert texts[0] == "robot 0: command_retry: SET_MODE try 2"
    assert texts[1].startswith("step 0: robot 1, its step 3: backtrack -> (0.50, 0.50)")
    assert texts[2] == "robot 0: lost: no heartbeat for 3.1 s"
    assert events.first("TextLog:level") == ["INFO", "INFO", "WARN"]
    assert events.times[ent.SIM_TIME].tolist() == [2.0, 3.0, 4.5]
    target = recording.rows(ent.robot_target(1)).first("Points3D:positions")[0]
    assert target[:2] == pytest.approx([0.5, 0.5])


def test_wall_clock_timeline_only_when_asked(tmp_path):
    from tests.fleet.test_recording_support import FakeState

    for flag, want in ((False, {ent.SIM_TIME}), (True, {ent.SIM_TIME, "log_time"})):
        path = tmp_path / f"wall-{flag}.rrd"
        with Recorder(path, world=small_world(), log_wall_clock=flag) as rec:
            rec.log_robot(0, 0.5, FakeState(0.0, 0.0, 0.0), 0.15)
        assert set(Recording(path).summary()["timelines"]) == want


def test_recorder_derives_path_length_and_open_horizons(recorded):
    _, info, recording = recorded
    # each robot is given 120 poses (0.01, 0.01) m apart: 119 legs from the first one
    length = [v for v in recording.rows(ent.metric("path_length", 0)).first("Scalars:scalars")
              if v is not None]  # the static row styles the series
    assert length[-1] == pytest.approx(119 * math.hypot(0.01, 0.01), rel=1e-9)
    assert all(b >= a for a, b in zip(length, length[1:]))
    open_h = [v for v in recording.rows(ent.metric("open_horizons", 1)).first("Scalars:scalars")
              if v is not None]
    n_h = [len(h) for h in recording.rows(ent.perception_horizons(1)).values("Points3D:positions")]
    assert len(open_h) == 4 and all(0 <= o <= n for o, n in zip(open_h, n_h))


def test_default_horizon_flags_are_the_planners_test(tmp_path):
    from perception import visibility
    from planning import ExploredMap
    from tests.fleet.test_recording_support import FakeState, fake_scan

    world = small_world()
    explored = ExploredMap(world.domain, 0.05)
    rng = np.random.default_rng(4)
    scans = [fake_scan(np.array(p), 0.0, 1.0 + i, rng) for i, p in enumerate([(-1.0, -1.0), (-0.6, -0.9)])]
    vis = [visibility(s) for s in scans]
    path = tmp_path / "flags.rrd"
    with Recorder(path, world=world) as rec:
        for i, v in enumerate(vis):
            explored.add(v)
            rec.log_robot(0, 1.0 + i, FakeState(*scans[i].pose), 0.15)
            rec.log_map(i + 1, 1.0 + i, explored)
            rec.log_visibility(0, i + 1, 1.0 + i, v)
    want = [explored.horizon_seen(vis[1], h) for h in vis[1].horizons]
    assert 0 < sum(want) < len(want)  # the second view has an explored and an open horizon
    got = Recording(path).rows(ent.perception_horizons(0)).values("Points3D:colors")[1]
    explored_rgb = tuple(colors.EXPLORED)
    assert [((c >> 24) & 255, (c >> 16) & 255, (c >> 8) & 255) == explored_rgb for c in got] == want
    opened = [v for v in Recording(path).rows(ent.metric("open_horizons", 0)).first(
        "Scalars:scalars") if v is not None]
    assert opened[1] == len(want) - sum(want)
