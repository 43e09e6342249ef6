"""Loading pybullet through sim leaves stderr clean: its build-time banner is dropped.
(That the planar side of sim never loads it is tested with a planar run, in
``tests/fleet/test_planar_run.py``.)"""

from __future__ import annotations

import subprocess
import sys


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_loading_pybullet_through_sim_prints_nothing() -> None:
    done = _python("import sim; sim.Scene; import pybullet; print(pybullet.__name__)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "pybullet"
    assert done.stderr == ""


def test_stderr_still_works_after_the_import() -> None:
    code = "import sys, sim; sim.Tank; print('after', file=sys.stderr)"
    done = _python(code)
    assert done.returncode == 0
    assert done.stderr.strip() == "after"
