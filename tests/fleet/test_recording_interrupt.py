"""Ctrl-C in a recording process: the file is finished and readable."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fleet.recording import Recording
from fleet.recording import entities as ent

_CHILD = textwrap.dedent("""
    import sys, itertools
    sys.path.insert(0, {root!r})
    from fleet.recording import Recorder
    from tests.fleet.test_recording_support import FakeState, small_world

    with Recorder({path!r}, world=small_world(), pose_rate_hz=0) as rec:
        for k in itertools.count():
            rec.log_robot(0, 0.01 * k, FakeState(0.001 * k, 0.0, 0.0), 0.15)
            if k == 50:
                print("logging", flush=True)
""")


def test_sigint_leaves_a_finished_recording(tmp_path):
    path = tmp_path / "recording.rrd"
    root = str(Path(__file__).resolve().parents[2])
    child = subprocess.Popen([sys.executable, "-c", _CHILD.format(root=root, path=str(path))],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "logging"
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode != 0 and "KeyboardInterrupt" in err
    recording = Recording(path)
    texts = recording.rows(ent.EVENTS).first("TextLog:text")
    assert texts[-1].startswith("run aborted: KeyboardInterrupt")
    assert recording.rows(ent.robot_base(0)).n_rows > 50
    t, x, _, _ = recording.last_poses()[0]
    assert x == pytest.approx(0.1 * t, abs=1e-6)  # the last row is whole: x = 0.1 t
