"""A real ``fleet run`` (fig7, two robots, noisy LIDAR, lossy link): its recording agrees
with its summary, and replaying its telemetry.tlog alone rebuilds its explored map."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fleet.recording import Recording, mapgrid
from fleet.recording import entities as ent
from fleet.recording.replay import ReplayConfig, perception_settings_of_run, replay_tlog
from fleet.run import LinkFaults, OutputConfig, RunConfig, run


@pytest.fixture(scope="module")
def fig7_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("logs")
    config = RunConfig(world="fig7", robots=2, seed=3, lidar="rplidar", max_steps=6,
                       link=LinkFaults(loss=0.02, latency_s=0.02))
    result = run(config, OutputConfig(out_dir=out, run_id="fig7-replay"))
    return result


def test_recording_agrees_with_the_summary(fig7_run):
    summary = fig7_run.summary
    recording = Recording(fig7_run.recording)
    per_robot = summary["steps"]["per_robot"]
    assert recording.vantage_steps() == {str(r): n for r, n in enumerate(per_robot)}
    assert sum(per_robot) >= 4
    # The run logs poses at 10 Hz of sim time and measures its final poses at the end, so
    # the last logged pose is at most 0.1 s older: a settled robot moves < 1 mm in that time.
    last = recording.last_poses()
    for final in summary["final_poses"]:
        t, x, y, yaw = last[final["robot"]]
        assert summary["sim_time_s"] - t <= 0.1 + 1e-9
        assert (x, y) == pytest.approx((final["x"], final["y"]), abs=1e-3)
        assert math.remainder(yaw - final["yaw"], 2 * math.pi) == pytest.approx(0.0, abs=1e-3)


def test_replay_of_the_tlog_rebuilds_the_live_map(fig7_run, tmp_path):
    import worlds

    live = Recording(fig7_run.recording)
    _, _, live_map = live.maps()[-1]
    tlog = fig7_run.run_dir / "telemetry.tlog"
    config = ReplayConfig(visibility=perception_settings_of_run(fig7_run.run_dir))
    assert config.visibility is not None
    result = replay_tlog(tlog, out_dir=tmp_path / "replay", world=worlds.load_world("fig7"),
                         config=config)
    assert result.summary["steps"] == live.vantage_steps()
    codes = mapgrid.encode(result.explored_map)
    assert codes.shape == live_map.codes.shape
    assert mapgrid.iou(codes == mapgrid.FREE, live_map.free_mask) >= 0.99
    assert mapgrid.iou(codes != mapgrid.UNKNOWN, ~live_map.unknown_mask) >= 0.99
    replayed = Recording(tmp_path / "replay" / "recording.rrd")
    assert replayed.vantage_steps() == live.vantage_steps()
    # the same perception and mapping code on the same scans: identical rows
    a, b = live.summary()["entities"], replayed.summary()["entities"]
    for robot in range(2):
        for path in (ent.perception_polygon(robot), ent.perception_horizons(robot),
                     ent.perception_rho(robot, "raw"), ent.perception_rho(robot, "tv"),
                     ent.perception_rho(robot, "eno"), ent.robot_lidar_raw(robot),
                     ent.robot_lidar_denoised(robot)):
            assert a["/" + path]["hash"] == b["/" + path]["hash"], path
    assert a["/map/grid"]["hash"] == b["/map/grid"]["hash"]
    # the maps come at the same sim times and steps as live
    assert np.allclose([(t, s) for t, s, _ in replayed.maps()],
                       [(t, s) for t, s, _ in live.maps()], atol=1e-6)
    for robot, points in enumerate(fig7_run.summary["vantage_points"]):
        got = result.vantages[robot]
        assert got.shape == (len(points), 3)
        assert np.allclose(got[:, :2], np.array(points)[:, :2], atol=1e-6)


def test_cli_on_the_run_folder_compares_with_the_live_recording(fig7_run, tmp_path, capsys):
    from fleet.cli import main

    out = tmp_path / "cli-replay"
    assert main(["replay", str(fig7_run.run_dir), "--world", "fig7", "--out", str(out)]) == 0
    data = json.loads((out / "replay.json").read_text())
    assert data["live_free_iou"] >= 0.99
    assert data["live_steps"] == data["steps"]
    assert "IoU" in capsys.readouterr().err


def test_two_runs_with_the_same_seed_record_the_same_content(fig7_run, tmp_path):
    from fleet.recording.readback import summarize

    again = run(RunConfig(world="fig7", robots=2, seed=3, lidar="rplidar", max_steps=6,
                          link=LinkFaults(loss=0.02, latency_s=0.02)),
                OutputConfig(out_dir=tmp_path, run_id="fig7-replay"))
    first, second = summarize(fig7_run.recording), summarize(again.recording)
    assert first == second
    assert first["entities"]  # a summary with content, not two empty ones
    other = run(RunConfig(world="fig7", robots=2, seed=4, lidar="rplidar", max_steps=6,
                          link=LinkFaults(loss=0.02, latency_s=0.02)),
                OutputConfig(out_dir=tmp_path, run_id="fig7-other"))
    assert summarize(other.recording) != first
