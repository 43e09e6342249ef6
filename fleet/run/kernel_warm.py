"""The first run after an install compiles its kernels on both cores.

numba compiles a kernel on its first call, one at a time in a process (its compiler holds
a lock), and keeps it in its on-disk cache; the first run after an install spent about a
minute compiling, a minute in which the second core of this 2-core machine idled. The
perception pipeline is most of it (``perception.pipeline.pipeline_kernel``: 37 s of 53 s,
measured with an empty cache on ``fig7``); the scene's ray casts and the world's exact
caster (``sim.planar_kernels``, ``worlds.ray_kernels``) are most of the rest.

:func:`warm_kernels` compiles the station's perception kernels here, before the run's
scene is built (:func:`warm_station_kernels`: one synthetic scan), and when the first of
them starts compiling (the cache is cold: a kernel loaded from it
compiles nothing) it starts a helper process that builds the same scene and takes one
scan in it (:func:`warm_sensing`), so that the sensing kernels compile on the other core
at the same time and are in the cache when the run needs them. It then waits for the
helper, so that the run does not compile them a second time. A warm cache starts no
helper and costs one synthetic scan's perception. The helper's own draws are its own:
the run's results do not depend on whether it ran.
"""

from __future__ import annotations

import logging
import math
import subprocess
import sys
from typing import Any

import numpy as np

from fleet.config import RunConfig, config_from_toml, config_to_toml

log = logging.getLogger(__name__)

#: How long the run waits for the helper before it goes on (and compiles what is left).
HELPER_WAIT_S = 180.0


def _first_compile_listener(start: Any) -> Any:
    """A numba ``numba:compile`` listener that calls ``start()`` when the first kernel
    starts compiling, and never again."""
    from numba.core import event as numba_event

    class FirstCompile(numba_event.Listener):
        fired = False

        def on_start(self, event: Any) -> None:
            if not self.fired:
                self.fired = True
                start()

        def on_end(self, event: Any) -> None:
            pass

    return FirstCompile()


def spawn_helper(config: RunConfig) -> subprocess.Popen:
    """Start ``python -m fleet.run.kernel_warm`` on ``config`` (TOML on its stdin)."""
    proc = subprocess.Popen([sys.executable, "-m", "fleet.run.kernel_warm"], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert proc.stdin is not None
    proc.stdin.write(config_to_toml(config).encode())
    proc.stdin.close()
    return proc


def warm_station_kernels(vis_cfg: Any, lidar_cfg: Any) -> None:
    """Compile (or load from numba's cache) perception's kernels before the station sends
    its first heartbeat: compiled at the first observation, they stopped the station for
    seconds, long enough for the vehicles' failsafe to stop them. One synthetic scan of the
    sensor's beam count (a wall with a step, so that edges and horizons are found too)."""
    import perception

    n = int(lidar_cfg.n_beams)
    angles = -math.pi + np.arange(n) * (2.0 * math.pi / n)
    ranges = np.where(np.cos(angles) > 0.5, 1.5, 2.0)
    perception.visibility(perception.Scan(angles, ranges, np.zeros(3)), vis_cfg)


def warm_kernels(config: RunConfig, vis_cfg: Any, lidar_cfg: Any, spawn: Any = spawn_helper) -> bool:
    """Compile (or load) the station's perception kernels, with the sensing kernels in a
    helper process beside them when the cache is cold (see the module); returns whether a
    helper ran. ``spawn(config)`` starts it (a ``subprocess.Popen``-like object)."""
    from numba.core import event as numba_event

    helper: list[Any] = []
    listener = _first_compile_listener(lambda: helper.append(spawn(config)))
    numba_event.register("numba:compile", listener)
    try:
        warm_station_kernels(vis_cfg, lidar_cfg)
    finally:
        numba_event.unregister("numba:compile", listener)
        for proc in helper:
            _finish(proc)
    return bool(helper)


def _finish(proc: Any) -> None:
    """Wait for the helper; past :data:`HELPER_WAIT_S`, or on Ctrl-C, stop it (the run
    compiles whatever it left)."""
    try:
        proc.wait(timeout=HELPER_WAIT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
    except BaseException:
        proc.kill()
        raise


def warm_sensing(config: RunConfig) -> list[Any]:
    """Build the scene of ``config`` with its robots and scan once with every LIDAR
    (compiling the scene's and the world's ray kernels), and test the world's boundary
    against the scans' poses as the run's coverage and map error do; returns the scans."""
    import sim
    from fleet import metrics
    from fleet.run.bodies import add_bodies, body_plan, fit_world, lidar_config
    from fleet.run.build import make_scene
    from fleet.run.placement import start_poses
    from fleet.run.runner import resolve_robots, resolve_world

    rng = np.random.default_rng(0)
    world = resolve_world(config.world)
    plan = body_plan(config, world)
    world = fit_world(world, plan)
    n = resolve_robots(config, world)
    poses = start_poses(world, n, plan.footprint_radius_m if plan.visible else plan.buffer_m, rng,
                        body=plan.tank if plan.visible else None)
    scene = make_scene(config, world)
    try:
        tanks = add_bodies(scene, poses, plan)
        lidar_cfg = lidar_config(plan, config.lidar.value)
        scans = scene.scan([sim.Lidar(t, lidar_cfg) for t in tanks], rng)
    finally:
        scene.close()
    tracker = metrics.CoverageTracker(world)
    for s in scans:
        tracker.add(np.asarray(s.pose)[:2], float(s.max_range_m))
    metrics.boundary_distance(world, np.array([np.asarray(s.pose)[:2] for s in scans]))
    return scans


def main() -> int:
    """The helper: the run's configuration as TOML on stdin."""
    try:
        warm_sensing(config_from_toml(sys.stdin.read(), source="<stdin>"))
    except Exception:  # the run compiles whatever this did not
        log.debug("warming the sensing kernels failed", exc_info=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
