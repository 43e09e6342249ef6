"""``fleet vehicles``: only the simulated robots, behind a real MAVLink endpoint."""

from __future__ import annotations

import argparse
import math

from fleet.cli.errors import UsageError
from fleet.cli.feedback import add_quiet_flag, progress_enabled
from fleet.cli.run_cmd import geodetic_origin
from fleet.config import LidarPreset, Motion, RunConfig


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "vehicles", help="simulated robots behind a real MAVLink endpoint",
        description="Simulate the robots of a world (pybullet) as ArduPilot-Rover-like MAVLink "
                    "vehicles (system ids 1..N) behind one real link, paced to the wall "
                    "clock, for a ground station elsewhere (fleet station, MAVProxy, QGC).")
    p.add_argument("--world", default="fig7", metavar="NAME|PATH", help="world (default fig7)")
    p.add_argument("--serve", required=True, metavar="URL",
                   help="pymavlink connection string, e.g. udpout:127.0.0.1:14550")
    p.add_argument("--robots", type=int, default=None, metavar="N",
                   help="number of robots (default: one per start in the world)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--motion", choices=[m.value for m in Motion], default="physics",
                   help="physics (default) or teleport")
    p.add_argument("--lidar", choices=[m.value for m in LidarPreset], default="ideal",
                   help="sensor model (default ideal)")
    p.add_argument("--max-sim-time", type=float, default=3600.0, metavar="S",
                   help="stop after this much sim time, seconds (default 3600)")
    p.add_argument("--linger", type=float, default=None, metavar="S",
                   help="stop S seconds after the station falls silent (default: keep going)")
    p.add_argument("--speed", type=float, default=1.0, metavar="X",
                   help="sim seconds per wall second (default 1; use the same on the station)")
    p.add_argument("--gui", action="store_true", help="open the pybullet GUI")
    p.add_argument("--signing-key", default=None, metavar="FILE",
                   help="MAVLink 2 signing key (32 bytes, mode 600), the same as the station's")
    p.add_argument("--origin", type=geodetic_origin, default=None, metavar="LAT,LON[,ALT]",
                   help="where the world's (0, 0) is on the Earth, for the home position "
                        "(default: the world's origin, else the UCLA campus)")
    add_quiet_flag(p)
    p.set_defaults(func=run)


def _check_positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"--{name} must be a finite number > 0, got {value}")


def run(args: argparse.Namespace) -> int:
    from fleet.progress import announce
    from fleet.run.remote import serve_vehicles
    from fleet.run.runner import resolve_robots, resolve_world

    _check_positive("speed", args.speed)
    _check_positive("linger", args.linger)
    _check_positive("max-sim-time", args.max_sim_time)
    if args.gui:
        from sim import check_gui

        check_gui()
    config = RunConfig(world=args.world, robots=args.robots, seed=args.seed, motion=args.motion,
                       lidar=args.lidar, max_sim_time_s=args.max_sim_time, gui=args.gui,
                       signing_key=args.signing_key, origin=args.origin)
    n = resolve_robots(config, resolve_world(config.world))
    serving: list[bool] = []

    def started() -> bool:
        """Asked once a tick, the link open and the robots built: say so, once."""
        if not serving:
            serving.append(True)
            announce(f"fleet vehicles: serving {n} simulated robot(s) of {args.world} "
                     f"(system ids 1..{n}) on {args.serve}; Ctrl-C to stop",
                     enabled=progress_enabled(args))
        return False

    report = serve_vehicles(config, args.serve, speed=args.speed, linger_s=args.linger,
                            should_stop=started)
    poses = ", ".join(f"({x:.2f}, {y:.2f})" for x, y, _ in report.final_poses)
    print(f"vehicles: {report.ended} after {report.sim_time_s:.1f} s sim; final {poses}")
    c = report.collisions or {}
    if c.get("measured"):
        print(f"vehicles: contacts: {c['robot_obstacle']} with obstacles, {c['robot_wall']} with "
              f"walls, {c['robot_robot']} between robots")
    if report.signing is not None:
        s = report.signing
        print(f"vehicles: signing: {s['accepted']} packets accepted, {s['unsigned']} unsigned, "
              f"{s['bad_signature']} badly signed and {s['replayed']} replayed refused")
    return 0
