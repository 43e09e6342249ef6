"""Importing sim leaves stderr clean (pybullet's build-time banner is dropped), and the
planar side of sim never loads pybullet at all."""

from __future__ import annotations

import subprocess
import sys

import pytest


def _python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("code", [
    "import sim; sim.Scene; import pybullet; print(pybullet.__name__)",
    "import sim.raybatch, pybullet; print(pybullet.__name__)",
])
def test_loading_pybullet_through_sim_prints_nothing(code: str) -> None:
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "pybullet"
    assert done.stderr == ""


def test_stderr_still_works_after_the_import() -> None:
    code = "import sys, sim; sim.Tank; print('after', file=sys.stderr)"
    done = _python(code)
    assert done.returncode == 0
    assert done.stderr.strip() == "after"


def test_the_planar_scene_and_everything_it_uses_leave_pybullet_unloaded() -> None:
    """``import sim`` and the pybullet-free names, a planar scene with a tank, a point and
    their scans: pybullet never enters ``sys.modules``; asking for ``sim.Scene`` loads it."""
    code = """
import sys
import numpy as np
import sim, sim.planar
from sim import (PlanarScene, Lidar, LidarConfig, TankConfig, TankState, TeleportError, Motion,
                 WaypointController, ControllerStatus, SceneConfig, PointBody, PlanarTank, check_gui)
import fleet.sim_body
import worlds
w = worlds.load_world("fig7")
with PlanarScene(w) as scene:
    lidars = [Lidar(scene.add_tank(w.starts[0])), Lidar(scene.add_point(w.starts[1]))]
    scene.step(24)
    scans = scene.scan(lidars, np.random.default_rng(0))
print(len(scans), "pybullet" in sys.modules)
sim.Scene
print("pybullet" in sys.modules)
"""
    done = _python(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["2", "False", "True"]
    assert done.stderr == ""
