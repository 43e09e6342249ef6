"""``fleet replay``: a telemetry log alone rebuilds vantages, the explored map, a recording."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fleet.cli import main
from fleet.recording import Recording, mapgrid
from fleet.recording.replay import ReplayConfig, decode_telemetry, replay_tlog
from fleet.recording.tlog_read import load_tlog, read_tlog
from perception import visibility
from planning import ExploredMap
from tests.fleet.test_replay_support import write_scripted_tlog


@pytest.fixture(scope="module")
def scripted(tmp_path_factory):
    path = tmp_path_factory.mktemp("tlog") / "telemetry.tlog"
    info = write_scripted_tlog(path)
    return path, info


def _live_map(world, vantages, resolution_m=0.05):
    m = ExploredMap(world.domain, resolution_m)
    scans = sorted(((s.t_s, r, s) for r, ss in vantages.items() for s in ss), key=lambda e: e[:2])
    for _, _, scan in scans:
        m.add(visibility(scan))
    return m


def test_vantages_are_the_scans_the_station_would_observe(scripted):
    path, info = scripted
    tele = decode_telemetry(path)
    got = {r: [s.pose for rr, s in tele.vantages if rr == r] for r in (0, 1)}
    want = {r: [s.pose for s in ss] for r, ss in info["vantages"].items()}
    # robot 0: A, B, and the stall point; robot 1: D and E, not the stop half way.
    assert [len(got[0]), len(got[1])] == [3, 2]
    for r in (0, 1):
        assert np.allclose(np.array(got[r])[:, :2], np.array(want[r])[:, :2], atol=1e-6)
    assert np.allclose(np.array(got[0])[:, :2], [[-1.5, -1.5], [-1.5, 0.0], [-0.5, 1.6]], atol=1e-5)
    assert np.allclose(np.array(got[1])[:, :2], [[1.5, -1.5], [1.5, 1.5]], atol=1e-5)
    assert tele.decoder_counts["scans_incomplete"] == 0
    # robot 1 was sent E twice (after its stop half way): a resend is not a new target.
    assert len(tele.targets[0]) == 2 and len(tele.targets[1]) == 1


def test_replay_reproduces_the_map_of_the_observed_scans(scripted, tmp_path):
    path, info = scripted
    world = info["world"]
    result = replay_tlog(path, out_dir=tmp_path / "out", world=world)
    live = _live_map(world, info["vantages"])
    rec_free = result.explored_map.free_mask
    assert mapgrid.iou(rec_free, live.free_mask) >= 0.999
    assert mapgrid.iou(result.explored_map.occupied_mask, live.occupied_mask) >= 0.99
    assert 0.2 < result.summary["explored_fraction"] < 1.0
    summary = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert summary["steps"] == {"0": 3, "1": 2} and summary["total_steps"] == 5
    recording = Recording(tmp_path / "out" / "recording.rrd")
    assert recording.vantage_steps() == summary["steps"]
    _, step, grid = recording.maps()[-1]
    assert step == 5
    assert np.array_equal(grid.codes, mapgrid.encode(result.explored_map))
    last = recording.last_poses()
    assert last[1][1:3] == pytest.approx((1.5, 1.5), abs=1e-5)
    fractions = recording.rows("metrics/explored_fraction").first("Scalars:scalars")
    assert len(fractions) == 5
    assert all(b >= a for a, b in zip(fractions, fractions[1:]))  # the map never shrinks
    assert fractions[-1] == pytest.approx(result.explored_map.explored_fraction(), abs=1e-12)
    assert recording.rows("metrics/steps/0").first("Scalars:scalars") == [1.0, 2.0, 3.0]


def test_bounds_from_the_data_cover_every_pose_and_hit(scripted, tmp_path):
    path, info = scripted
    result = replay_tlog(path, out_dir=None, config=ReplayConfig(margin_m=0.1))
    xmin, ymin, xmax, ymax = result.bounds
    # every hit lies inside the walls at +-2 m; the data reach them, the margin pads them.
    assert xmin == pytest.approx(-2.1, abs=0.051) and xmax == pytest.approx(2.1, abs=0.051)
    assert ymin == pytest.approx(-2.1, abs=0.051) and ymax == pytest.approx(2.1, abs=0.051)
    assert result.recording is None
    assert sum(len(v) for v in result.vantages.values()) == 5


def test_cli_writes_recording_and_summary(scripted, tmp_path, capsys):
    path, _ = scripted
    out = tmp_path / "cli"
    assert main(["replay", str(path), "--out", str(out)]) == 0
    assert (out / "recording.rrd").is_file()
    data = json.loads((out / "replay.json").read_text())
    assert data["steps"] == {"0": 3, "1": 2}
    assert "vantage steps robot 0: 3, robot 1: 2" in capsys.readouterr().err


def test_cli_names_bad_input(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "missing.tlog")]) == 2
    assert "no such telemetry log" in capsys.readouterr().err
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"\x00" * 8 + b"\x42garbage")
    assert main(["replay", str(junk), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "record 0 at byte 0" in err and "0x42" in err


def test_tlog_cut_short_reads_up_to_the_cut(scripted, tmp_path):
    path, _ = scripted
    data = path.read_bytes()
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(data[: len(data) - 5])
    full = sum(1 for _ in read_tlog(path))
    partial = sum(1 for _ in read_tlog(cut))
    assert partial == full - 1


@pytest.mark.parametrize("keep", [0, 3, 8, 9, 10, 20])
def test_a_log_cut_anywhere_in_its_last_record_reads_every_whole_record(scripted, tmp_path, keep):
    """kill -9 cuts the last record where it likes: after some of its stamp, right after
    the stamp (the case that was refused), in the packet's header or its body."""
    path, _ = scripted
    whole = load_tlog(path)
    last = whole.records[-1]
    data = path.read_bytes()
    start = len(data) - len(bytes(last.msg.get_msgbuf())) - 8
    cut = tmp_path / "cut.tlog"
    cut.write_bytes(data[:start + keep])
    got = load_tlog(cut)
    assert len(got.records) == len(whole.records) - 1 and got.dropped_bytes == keep
    assert [r.us for r in got.records] == [r.us for r in whole.records[:-1]]


def test_replay_of_a_crashed_run_says_so_and_how_much_was_dropped(scripted, tmp_path, capsys):
    path, _ = scripted
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "config.toml").write_text('[run]\nworld = "fig7"\nrobots = 2\n')
    data = path.read_bytes()
    (run_dir / "telemetry.tlog").write_bytes(data[:-11])  # killed in the middle of a record
    assert main(["replay", str(run_dir), "--no-record"]) == 0
    err = capsys.readouterr().err
    assert "has no summary.json: the run crashed" in err
    assert "last record was cut short" in err and "bytes dropped" in err
    summary = json.loads((run_dir / "replay" / "replay.json").read_text())
    assert summary["run"] == "crashed" and 0 < summary["dropped_bytes"] < 300
