"""The first run's kernels on both cores: the helper starts only when something compiles."""

from __future__ import annotations

import subprocess
import sys

import numba
import numpy as np

import fleet.run.kernel_warm as kw
from fleet.config import RunConfig, config_to_toml
from fleet.run.planners import visibility_config
from fleet.run.runner import resolve_world


class FakeHelper:
    def __init__(self, config: RunConfig) -> None:
        self.config = config
        self.waited = 0

    def wait(self, timeout: float | None = None) -> int:
        self.waited += 1
        return 0


def _configs(config: RunConfig):
    import sim

    world = resolve_world(config.world)
    lidar = sim.LidarConfig.preset(config.lidar.value)
    return visibility_config(config, world, lidar), lidar


def test_a_warm_cache_starts_no_helper():
    config = RunConfig(world="fig7")
    vis, lidar = _configs(config)
    kw.warm_station_kernels(vis, lidar)  # now compiled or loaded in this process
    started = []
    assert kw.warm_kernels(config, vis, lidar, spawn=lambda c: started.append(FakeHelper(c))) is False
    assert started == []


def test_the_first_compile_starts_one_helper_and_the_run_waits_for_it(monkeypatch):
    @numba.njit(cache=False)
    def fresh(x):  # compiled at its first call: a cold kernel
        return x + 1.0

    def warm(vis, lidar):
        fresh(1.0)
        fresh(np.arange(3.0))  # a second compile: still one helper

    monkeypatch.setattr(kw, "warm_station_kernels", warm)
    config = RunConfig(world="fig7", seed=3)
    started: list[FakeHelper] = []

    def spawn(c):
        started.append(FakeHelper(c))
        return started[-1]

    assert kw.warm_kernels(config, None, None, spawn=spawn) is True
    assert len(started) == 1
    assert started[0].config == config and started[0].waited == 1


def test_warm_sensing_scans_with_every_robot_of_the_run():
    scans = kw.warm_sensing(RunConfig(world="fig7", robots=2))
    assert len(scans) == 2
    assert all(s.ranges.shape == (720,) for s in scans)
    assert all(np.isfinite(s.ranges).all() for s in scans)  # fig7's arena is walled


def test_the_helper_reads_its_config_on_stdin_and_says_whether_it_worked():
    ok = subprocess.run([sys.executable, "-m", "fleet.run.kernel_warm"], timeout=300,
                        input=config_to_toml(RunConfig(world="fig7")).encode(), capture_output=True)
    bad = subprocess.run([sys.executable, "-m", "fleet.run.kernel_warm"], timeout=300,
                         input=b"world = [not toml", capture_output=True)
    assert (ok.returncode, bad.returncode) == (0, 1)
