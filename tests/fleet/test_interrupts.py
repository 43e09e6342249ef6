"""Ctrl-C during the finalisation of a run waits until its summary is written."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

import fleet.run.runner as runner
from fleet.config import OutputConfig, RunConfig
from fleet.run.interrupts import interrupts_deferred


def test_a_ctrl_c_inside_the_block_is_raised_after_it():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the signal would be handled here, were it not held
            done.append("block finished")
        done.append("not reached")
    assert done == ["block finished"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_a_ctrl_c_while_the_summary_is_built_still_leaves_the_summary(tmp_path, monkeypatch):
    real = runner.build_summary

    def interrupted_build(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C just as the run is being finalised
        time.sleep(0.05)
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "build_summary", interrupted_build)
    with pytest.raises(KeyboardInterrupt):
        runner.run(RunConfig(world="fig8", max_steps=2), OutputConfig(out_dir=tmp_path, run_id="r",
                                                                     no_record=True, progress=False))
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert summary["ended"] == "step_cap" and summary["steps"]["total"] >= 2


def test_a_second_ctrl_c_inside_the_block_raises_at_once():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            reached.append("after the first")
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)
            reached.append("after the second")
    assert reached == ["after the first"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
