"""``fleet station``: only the station and planner, against external vehicles."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from fleet.cli.errors import UsageError
from fleet.cli.feedback import add_quiet_flag, progress_enabled, station_feedback
from fleet.cli.run_cmd import format_summary
from fleet.config import LidarPreset, Mode, OutputConfig, PlannerKind, Policy, RunConfig


def _arena(text: str) -> tuple[float, float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"--arena must be xmin,ymin,xmax,ymax in metres, got {text!r}") from None
    if len(values) != 4 or not all(math.isfinite(v) for v in values) \
            or values[0] >= values[2] or values[1] >= values[3]:
        raise UsageError(f"--arena must be xmin,ymin,xmax,ymax with min < max, got {text!r}")
    return values  # type: ignore[return-value]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "station", help="the ground station and planner against external vehicles",
        description="Run the ground station (system 255) and the planner over a real MAVLink "
                    "link to vehicles elsewhere (fleet vehicles, real robots, Rover SITL), "
                    "paced to the wall clock. --world only gives the arena bounds and the "
                    "ground truth for the summary's metrics; the planner never sees it.")
    p.add_argument("--connect", required=True, metavar="URL",
                   help="pymavlink connection string, e.g. udpin:0.0.0.0:14550")
    p.add_argument("--world", default=None, metavar="NAME|PATH",
                   help="world for arena bounds and ground-truth metrics")
    p.add_argument("--arena", default=None, metavar="XMIN,YMIN,XMAX,YMAX",
                   help="arena bounds in metres when no world is given")
    p.add_argument("--robots", type=int, default=None, metavar="N",
                   help="vehicles expected, system ids 1..N (default: world's starts, or 1)")
    p.add_argument("--seed", type=int, default=0, help="planner seed (default 0)")
    p.add_argument("--mode", choices=[m.value for m in Mode], default="concurrent")
    p.add_argument("--planner", choices=[m.value for m in PlannerKind], default="horizon")
    p.add_argument("--policy", choices=[m.value for m in Policy], default="nearest")
    p.add_argument("--lidar", choices=[m.value for m in LidarPreset], default="ideal",
                   help="the vehicles' sensor model, for the perception settings (default ideal)")
    p.add_argument("--max-steps", type=int, default=100, metavar="N")
    p.add_argument("--max-sim-time", type=float, default=900.0, metavar="S")
    p.add_argument("--speed", type=float, default=1.0, metavar="X",
                   help="sim seconds per wall second (default 1; the same as the vehicles)")
    p.add_argument("--lost-timeout", type=float, default=5.0, metavar="S",
                   help="heartbeat silence after which a robot is lost (default 5 s)")
    p.add_argument("--no-robots-timeout", type=float, default=60.0, metavar="S",
                   help="with every robot lost, wait this long for one to come back before "
                        "ending 'no_robots' (default 60 s; lost robots that come back rejoin)")
    p.add_argument("--out", type=Path, default=Path("logs"), metavar="DIR")
    p.add_argument("--run-id", default=None)
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--signing-key", default=None, metavar="FILE",
                   help="MAVLink 2 signing key (32 bytes, mode 600), the same as the vehicles'")
    add_quiet_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import fleet.station  # noqa: F401  (loaded before the feedback's timer starts)
    import sim  # noqa: F401
    from fleet.run import resolve_world
    from fleet.run.remote import run_station

    for flag, value in (("--speed", args.speed), ("--lost-timeout", args.lost_timeout),
                        ("--no-robots-timeout", args.no_robots_timeout)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{flag} must be a finite number > 0, got {value}")
    arena = _arena(args.arena) if args.arena is not None else None
    world = resolve_world(args.world) if args.world is not None else None
    if world is None and arena is None:
        raise UsageError("give --world (bounds and ground truth) or --arena (bounds only)")
    config = RunConfig(world=args.world or "unknown", robots=args.robots, seed=args.seed,
                       mode=args.mode, planner=args.planner, policy=args.policy,
                       lidar=args.lidar,
                       max_steps=args.max_steps, max_sim_time_s=args.max_sim_time,
                       signing_key=args.signing_key)
    output = OutputConfig(out_dir=args.out, run_id=args.run_id, no_record=args.no_record)
    n = config.robots or (len(world.starts) if world is not None and world.starts else 1)
    with station_feedback(n, args.connect, progress_enabled(args)):
        result = run_station(config, args.connect, output, world=world, arena=arena,
                             speed=args.speed, lost_timeout_s=args.lost_timeout,
                             no_robots_timeout_s=args.no_robots_timeout)
    print(format_summary(result))
    return 0 if result.ok else 1
