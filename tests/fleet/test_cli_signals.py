"""Ctrl-C at any moment and a full disk: one line on stderr, exit 130 and exit 2."""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from fleet.tlog import TlogWriter
from tests.fleet.sweep_support import children

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _fleet() -> str:
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    assert exe is not None
    return exe


def _lines(text: str) -> list[str]:
    return [line for line in text.strip().splitlines() if line.strip()]


def test_ctrl_c_while_the_command_starts_is_one_line_and_exit_130():
    """A SIGINT while the verbs are being loaded (imports that take seconds on a loaded
    machine) ended in a KeyboardInterrupt traceback and exit -2."""
    script = textwrap.dedent("""
        import os, signal, time
        import fleet.cli as cli
        def slow_start():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(30)
        cli.build_parser = slow_start
        cli.main(["run"])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)
    assert done.returncode == 130
    assert _lines(done.stderr) == ["fleet: interrupted"]


def test_ctrl_c_once_a_verb_runs_is_one_line_and_exit_130(tmp_path, capsys, monkeypatch):
    """Once the verb runs, a Ctrl-C is the verb's to finish (a run writes its summary,
    tests/fleet/test_interrupts.py), then the dispatcher's one line."""
    import fleet.run
    from fleet.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(fleet.run, "run", interrupted)
    before = signal.getsignal(signal.SIGINT)
    assert main(["run", "--world", "fig1", "--out", str(tmp_path)]) == 130
    assert _lines(capsys.readouterr().err) == ["fleet run: interrupted"]
    assert signal.getsignal(signal.SIGINT) is before  # the caller's handler is back


def test_ctrl_c_of_a_sweep_whose_workers_start_is_one_line_and_exit_130(tmp_path):
    """The terminal signals the whole process group, the workers still starting as well:
    they end silently, the sweep writes its table and says one line."""
    sweep = subprocess.Popen([_fleet(), "sweep", "--world", "fig8", "--max-steps", "2",
                              "--seeds", "0:2", "--jobs", "2", "--out", str(tmp_path),
                              "--sweep-id", "s"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and sweep.poll() is None and \
            len([p for p, cmd in children(sweep.pid) if "spawn_main" in cmd]) < 2:
        time.sleep(0.005)
    os.killpg(sweep.pid, signal.SIGINT)
    _, err = sweep.communicate(timeout=90)
    assert sweep.returncode == 130, err
    assert _lines(err) == ["fleet sweep: interrupted"]
    rows = json.loads((tmp_path / "s" / "results.json").read_text())["rows"]
    assert [r["ended"] for r in rows] == ["interrupted", "interrupted"]


def test_a_tlog_that_cannot_be_written_names_its_file():
    with pytest.raises(OSError) as info:
        with TlogWriter("/dev/full") as tlog:  # every write: no space left on device
            for i in range(2000):
                tlog.write(i * 0.01, bytes(100))
    assert info.value.errno == errno.ENOSPC and info.value.filename == "/dev/full"


def _full_disk_run(tmp_path, *flags):
    """``fleet run`` with its output folder on a 1 MiB filesystem (a tmpfs in a user and
    mount namespace: no root needed), which the run fills as it goes. (With 64 KiB the disk
    can fill while rerun 0.47 hands the recording's first data to its file sink, and
    ``RecordingStream.set_sinks`` then never returns: a full disk at the very start hangs
    the run, a limit of the recording library this test leaves aside.)"""
    unshare = shutil.which("unshare")
    if unshare is None:
        pytest.skip("unshare (util-linux) is needed to mount a small filesystem")
    probe = subprocess.run([unshare, "--user", "--map-root-user", "--mount", "true"],
                           capture_output=True)
    if probe.returncode != 0:
        pytest.skip("user namespaces are not available here")
    mnt = tmp_path / "small"
    mnt.mkdir()
    cmd = (f"mount -t tmpfs -o size=1m tmpfs {mnt} && exec {_fleet()} run --world fig7 "
           f"--out {mnt} {' '.join(flags)}")
    return subprocess.run([unshare, "--user", "--map-root-user", "--mount", "sh", "-c", cmd],
                          capture_output=True, text=True, timeout=180), mnt


def test_a_full_disk_is_one_line_naming_the_file_and_exit_2(tmp_path):
    done, mnt = _full_disk_run(tmp_path, "--quiet")  # no progress lines: the error alone
    assert done.returncode == 2, done.stderr
    lines = _lines(done.stderr)
    assert len(lines) == 1, lines  # rerun's own lines and a warning came first
    m = re.fullmatch(r"fleet run: error: (\S+): No space left on device", lines[0])
    assert m is not None, lines
    assert m.group(1).startswith(str(mnt)) and os.path.basename(m.group(1)) in (
        "recording.rrd", "telemetry.tlog", "summary.json")
