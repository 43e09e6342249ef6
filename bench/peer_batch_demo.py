"""Time PyBulletFleet's own batch demo (run in an interpreter that has ``pybullet-fleet``).

``python bench/peer_batch_demo.py --robots N --duration S [--mode diff|omni]`` runs the
package's ``examples/scale/batch_controller_scale_demo.py`` unchanged, headless, with a
timer around its ``MultiRobotSimulationCore.run_simulation`` call (the stepping only:
imports, spawning and command set-up are left out), and prints one JSON line: robots,
mode, simulated seconds, wall and process CPU seconds of the stepping, ms per robot per
simulated second (wall and CPU), the package's version and its time step.

This file imports nothing of horizon-fleet: ``bench/fleet_scale.py`` starts it with the
interpreter named by its ``--peer-python`` (PyBulletFleet pins ``numpy<2``, so it usually
lives in a virtual environment of its own).
"""

from __future__ import annotations

import argparse
import json
import runpy
import sys
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    ap.add_argument("--mode", choices=("diff", "omni"), default="diff")
    args = ap.parse_args()

    import pybullet_fleet
    from pybullet_fleet import MultiRobotSimulationCore

    demo = Path(pybullet_fleet.__file__).parent / "examples" / "scale" / "batch_controller_scale_demo.py"
    result: dict = {}
    run = MultiRobotSimulationCore.run_simulation

    def timed(self, duration=None):  # the demo's own call, with a timer around it
        t0, c0 = time.perf_counter(), time.process_time()
        out = run(self, duration=duration)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        sim_s = float(self._elapsed_sim_time)
        result.update(sim_s=sim_s, wall_s=wall, cpu_s=cpu, timestep_s=float(self._params.timestep),
                      ms_per_robot_sim_s=1e3 * wall / (args.robots * sim_s),
                      ms_per_robot_sim_s_cpu=1e3 * cpu / (args.robots * sim_s))
        return out

    MultiRobotSimulationCore.run_simulation = timed
    sys.argv = [str(demo), "--no-gui", "--robots", str(args.robots), "--duration", str(args.duration),
                "--mode", args.mode]
    runpy.run_path(str(demo), run_name="__main__")
    version = getattr(pybullet_fleet, "__version__", "?")
    print(json.dumps({"peer": "pybullet-fleet", "version": version, "demo": demo.name,
                      "robots": args.robots, "mode": args.mode, **result}))


if __name__ == "__main__":
    main()
