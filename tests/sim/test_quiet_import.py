"""Importing sim leaves stderr clean: pybullet's build-time banner is dropped."""

from __future__ import annotations

import subprocess
import sys


def test_importing_sim_prints_nothing() -> None:
    done = subprocess.run([sys.executable, "-c", "import sim, pybullet; print(pybullet.__name__)"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0
    assert done.stdout.strip() == "pybullet"
    assert done.stderr == ""


def test_stderr_still_works_after_the_import() -> None:
    code = "import sys, sim; print('after', file=sys.stderr)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0
    assert done.stderr.strip() == "after"
