"""``fleet view``: resolving the recording, finding the viewer, never hanging."""

from __future__ import annotations

import stat
import time

import pytest

from fleet.cli import main
from fleet.cli.errors import UsageError
from fleet.cli.view_cmd import resolve_recording
from fleet.recording import Recorder, viewer
from tests.fleet.test_recording_support import small_world


@pytest.fixture()
def run_dir(tmp_path):
    folder = tmp_path / "logs" / "small-s0"
    with Recorder(folder / "recording.rrd", world=small_world()) as rec:
        rec.log_event(0.5, "hello")
    return folder


@pytest.fixture()
def no_viewer(monkeypatch, tmp_path):
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    monkeypatch.setattr(viewer, "_scripts_dirs", lambda: [empty])
    return empty


def test_resolves_run_folder_and_file_and_names_what_is_wrong(run_dir, tmp_path):
    assert resolve_recording(run_dir) == run_dir / "recording.rrd"
    assert resolve_recording(run_dir / "recording.rrd") == run_dir / "recording.rrd"
    with pytest.raises(UsageError, match="no such file"):
        resolve_recording(tmp_path / "missing")
    (tmp_path / "empty-run").mkdir()
    with pytest.raises(UsageError, match="has no recording.rrd"):
        resolve_recording(tmp_path / "empty-run")
    bogus = tmp_path / "bogus.rrd"
    bogus.write_text("not a recording")
    with pytest.raises(UsageError, match="not a rerun recording"):
        resolve_recording(bogus)


def test_without_a_viewer_says_how_to_get_one_and_exits_2(run_dir, no_viewer, capsys):
    assert viewer.find_viewer() is None
    assert main(["view", str(run_dir)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "pip install rerun-sdk" in err[0]


def test_with_a_viewer_on_path_it_is_started_on_the_file(run_dir, no_viewer, capsys):
    out = no_viewer / "args.txt"
    fake = no_viewer / "rerun"
    fake.write_text(f"#!/bin/sh\necho \"$@\" > {out}\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    assert viewer.find_viewer() == fake
    assert main(["view", str(run_dir)]) == 0
    deadline = time.monotonic() + 10.0
    while not (out.exists() and out.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert out.read_text().strip() == str(run_dir / "recording.rrd")
    assert "opened" in capsys.readouterr().err


def test_missing_target_is_one_line_exit_2(tmp_path, no_viewer, capsys):
    assert main(["view", str(tmp_path / "nope")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
