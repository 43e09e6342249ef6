"""Progress on stderr: a bar on a terminal, finite plain lines in a pipe, none when quiet."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import time

from fleet.progress import Display, LineStream, RunProgress, display_for, runs_progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_display_follows_the_stream_and_quiet():
    assert display_for(None, io.StringIO()) is Display.LINES
    assert display_for(True, io.StringIO()) is Display.LINES
    assert display_for(None, _Tty()) is Display.BAR
    assert display_for(False, _Tty()) is Display.OFF


def test_line_stream_turns_redraws_into_lines_and_drops_repeats():
    out = io.StringIO()
    s = LineStream(out)
    s.write("\ra: 1 [00:01]   ")
    s.write("\ra: 2 [00:02]")
    s.write("\ra: 2 [00:02]\n")
    assert out.getvalue() == "a: 1 [00:01]\na: 2 [00:02]\n"
    assert s.lines == 2


def test_run_progress_in_a_pipe_is_paced_lines_with_steps_and_sim_time():
    out = io.StringIO()
    p = RunProgress("run x", stream=out, delay_s=0.0, line_interval_s=0.05)
    t0 = time.monotonic()
    for i in range(40):
        p.update(0.5 * i, i // 4, max_steps=100)
        time.sleep(0.005)
    elapsed = time.monotonic() - t0
    p.close()
    text = out.getvalue()
    lines = text.splitlines()
    assert "\r" not in text and text.endswith("\n")
    # One line per 0.05 s at most (the first at once), and the last state once more.
    assert 2 <= len(lines) <= elapsed / 0.05 + 2, (elapsed, lines)
    assert lines[-1].startswith("run x: 9 steps [") and lines[-1].endswith(", sim 19.5 s]")
    assert "/100" not in text  # the step cap is no total to count to


def test_a_short_run_in_a_pipe_prints_nothing_and_quiet_prints_nothing():
    out = io.StringIO()
    p = RunProgress("run x", stream=out, delay_s=60.0)
    p.update(1.0, 1)
    p.close()
    assert out.getvalue() == ""
    tty = _Tty()
    q = RunProgress("run x", stream=tty, enabled=False, delay_s=0.0)
    q.update(1.0, 1, force=True)
    q.close()
    assert tty.getvalue() == ""


def test_runs_progress_counts_finished_and_failed_with_eta():
    out = io.StringIO()
    with runs_progress("sweep s", 4, stream=out, delay_s=0.0) as bar:
        time.sleep(0.2)  # drawn before the first run ends: the elapsed time runs
        for ok in (True, False, True, True):
            bar.done(ok)
    assert (bar.finished, bar.failed) == (3, 1)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("sweep s: 0/4 runs (0 %) [00:00<?, finished 0, failed 0]")
    assert lines[-1].startswith("sweep s: 4/4 runs (100 %) [")
    assert lines[-1].endswith(", finished 3, failed 1]")
    assert "\r" not in out.getvalue()
    tty = _Tty()
    with runs_progress("sweep s", 2, stream=tty, delay_s=0.0) as bar:
        time.sleep(0.2)
        bar.done()
    assert "\r" in tty.getvalue() and "1/2" in tty.getvalue()  # a bar, redrawn in place


def test_runs_progress_is_silent_before_its_delay_and_after_an_error():
    out = io.StringIO()
    try:
        with runs_progress("sweep s", 3, stream=out, delay_s=30.0):
            raise ValueError("cannot reach the cluster")
    except ValueError:
        pass
    assert out.getvalue() == ""  # the error line stands alone


def test_a_sweep_in_a_pipe_reports_progress_lines_and_none_with_quiet(tmp_path):
    """The verb end to end: two short runs on one worker; stderr is a pipe."""
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    argv = [exe, "sweep", "--world", "fig7", "--planner",
            "random", "--max-steps", "1", "--seeds", "0:2", "--jobs", "1", "--out", str(tmp_path)]
    loud = subprocess.run(argv + ["--sweep-id", "loud"], capture_output=True, text=True,
                          timeout=240)
    assert loud.returncode == 0, loud.stderr
    lines = loud.stderr.splitlines()
    assert "\r" not in loud.stderr
    # Lines come from the 5th second on (then at most one per 10 s, and the last state).
    if lines:
        assert all(line.startswith("fleet sweep: ") and " runs (" in line for line in lines)
        assert lines[-1].startswith("fleet sweep: 2/2 runs (100 %)")
        assert lines[-1].endswith("finished 2, failed 0]")
    quiet = subprocess.run(argv + ["--sweep-id", "quiet", "--quiet"], capture_output=True,
                           text=True, timeout=240)
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr
    assert "sweep quiet: 2 runs" in quiet.stdout


def test_station_feedback_says_who_answered_from_the_station_events(capsys):
    import logging

    from fleet.cli.feedback import station_feedback

    station_log = logging.getLogger("fleet.station")
    with station_feedback(2, "udpin:0.0.0.0:14550", None):
        station_log.info("t=%.2f robot %s %s: %s", 0.5, 0, "discovered", "system 1 type 10")
        station_log.info("t=%.2f robot %s %s: %s", 0.6, 0, "discovered", "system 1 type 10")
        station_log.info("t=%.2f robot %s %s: %s", 0.9, 1, "discovered", "system 2 type 10")
    lines = capsys.readouterr().err.splitlines()
    assert lines == ["fleet station: robot 0 answered (system 1 type 10); waiting for 1 more",
                     "fleet station: robot 1 answered (system 2 type 10); all answered"]
    assert station_log.level == logging.NOTSET and not station_log.handlers  # left as found
    with station_feedback(2, "udpin:0.0.0.0:14550", False):
        station_log.info("t=%.2f robot %s %s: %s", 0.5, 0, "discovered", "system 1 type 10")
    assert capsys.readouterr().err == ""
