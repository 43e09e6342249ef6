"""``fleet run``: one exploration run, headless, into ``logs/<run-id>/``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from fleet.cli.errors import UsageError
from fleet.cli.feedback import add_quiet_flag, progress_enabled
from fleet.config import (
    Body,
    LidarPreset,
    LinkFaults,
    Mode,
    Motion,
    OutputConfig,
    Policy,
    RunConfig,
    SceneKind,
    Perception,
    Stop,
    load_config,
)

DESCRIPTION = """\
Explore a world with a simulated fleet and write logs/<run-id>/ (summary.json, config.toml,
recording.rrd). Same seed and flags give the same summary (apart from wall-clock fields).
Motion defaults to teleport (the paper's setting, and fast); --motion physics drives the
tanks under pybullet dynamics, --motion kinematic along their paths without dynamics.
"""


def _enum_values(enum) -> list[str]:
    return [m.value for m in enum]


def geodetic_origin(text: str) -> tuple[float, float, float]:
    """``--origin LAT,LON[,ALT]`` (degrees, degrees, metres) as a tuple."""
    from worlds.model import origin_problem

    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected LAT,LON or LAT,LON,ALT, got {text!r}")
    origin = (values[0], values[1], values[2] if len(values) == 3 else 0.0)
    problem = origin_problem(origin)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return origin


def add_run_flags(p: argparse.ArgumentParser) -> None:
    """The flags that define a run (shared with ``fleet sweep``)."""
    g = p.add_argument_group("run")
    g.add_argument("--world", default=None, metavar="NAME|PATH",
                   help="library world name or world file (default fig7)")
    g.add_argument("--robots", type=int, default=None, metavar="N",
                   help="number of robots (default: one per start in the world)")
    g.add_argument("--seed", type=int, default=None, help="root random seed (default 0)")
    g.add_argument("--mode", choices=_enum_values(Mode), default=None,
                   help="concurrent (default) or sequential turns")
    g.add_argument("--motion", choices=_enum_values(Motion), default=None,
                   help="teleport (default), physics (pybullet dynamics) or kinematic (the "
                        "planned path at the tank's limits, no dynamics: large fleets)")
    g.add_argument("--scene", choices=_enum_values(SceneKind), default=None,
                   help="simulator: bullet (pybullet) or planar (the exact 2-D ray caster, no "
                        "dynamics: teleport or kinematic motion); default planar for those "
                        "motions, bullet for physics")
    g.add_argument("--body", choices=_enum_values(Body), default=None,
                   help="tank (default; the tracked robot of ref. [9]) or point (the paper's "
                        "observer with a buffer of 0.05 paper units; teleport motion only)")
    g.add_argument("--planner", default=None, metavar="NAME|MODULE:CLASS",
                   help="horizon (default; the paper's Algorithms 1 and 2), frontier, random, "
                        "target, a plug-in class module:Class, or a plug-in's registered name "
                        "(entry-point group horizon_fleet.planners)")
    g.add_argument("--policy", choices=_enum_values(Policy), default=None,
                   help="which horizon to approach (default nearest)")
    g.add_argument("--perception", choices=_enum_values(Perception), default=None,
                   help="the station's estimators: paper (default; eq. 4 edges, ENO "
                        "curvature) or robust (edges checked against the noise, curvature "
                        "by circle fits: holds up under range noise)")
    g.add_argument("--stop", choices=_enum_values(Stop), default=None,
                   help="when horizon chasing ends: explored (default; nothing reachable "
                        "left to see on its map) or horizons (Algorithm 1 as printed: its "
                        "list of horizons is empty)")
    g.add_argument("--lidar", choices=_enum_values(LidarPreset), default=None,
                   help="sensor model (default ideal)")
    g.add_argument("--max-steps", type=int, default=None, metavar="N",
                   help="cap on any robot's vantage steps (default 100)")
    g.add_argument("--max-sim-time", type=float, default=None, metavar="S",
                   help="cap on simulated time, seconds (default 900)")
    g.add_argument("--signing-key", default=None, metavar="FILE",
                   help="sign the MAVLink link with this 32-byte key (mode 600); "
                        "unsigned, forged and replayed packets are dropped")
    g.add_argument("--origin", type=geodetic_origin, default=None, metavar="LAT,LON[,ALT]",
                   help="where the world's (0, 0) is on the Earth, for the vehicles' home "
                        "position (default: the world's origin, else the UCLA campus)")
    lk = p.add_argument_group("simulated link faults")
    lk.add_argument("--loss", type=float, default=None, metavar="P", help="packet loss in [0, 1)")
    lk.add_argument("--latency", type=float, default=None, metavar="S", help="one-way delay, s")
    lk.add_argument("--jitter", type=float, default=None, metavar="S", help="delay jitter, s")
    lk.add_argument("--corrupt", type=float, default=None, metavar="P",
                    help="byte-corruption probability in [0, 1)")
    lk.add_argument("--bandwidth", type=float, default=None, metavar="BPS",
                    help="link capacity, bits per second (default unlimited)")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="explore a world with a simulated fleet",
                       description=DESCRIPTION,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, default=None, metavar="TOML",
                   help="start from a config.toml written by an earlier run; flags override it")
    add_run_flags(p)
    p.add_argument("--gui", action="store_true", default=None, help="open the pybullet GUI")
    o = p.add_argument_group("output")
    o.add_argument("--out", type=Path, default=Path("logs"), metavar="DIR",
                   help="parent folder of run folders (default logs/)")
    o.add_argument("--run-id", default=None, help="name of the run folder")
    o.add_argument("--record", type=Path, default=None, metavar="PATH",
                   help="recording file (default <run folder>/recording.rrd)")
    o.add_argument("--no-record", action="store_true", help="write no recording")
    o.add_argument("--spawn", action="store_true", help="also stream to a new rerun viewer")
    o.add_argument("--connect", default=None, metavar="URL",
                   help="also stream to a running rerun viewer")
    o.add_argument("--lidar-decimation", type=int, default=1, metavar="K",
                   help="record every K-th lidar hit (default 1)")
    add_quiet_flag(o)
    p.set_defaults(func=run)


_FLAG_FIELDS = {"world": "world", "robots": "robots", "seed": "seed", "mode": "mode",
                "motion": "motion", "planner": "planner", "policy": "policy",
                "lidar": "lidar", "max_steps": "max_steps", "max_sim_time": "max_sim_time_s",
                "gui": "gui", "signing_key": "signing_key", "scene": "scene", "body": "body", "stop": "stop", "perception": "perception",
                "origin": "origin"}
_LINK_FIELDS = {"loss": "loss", "latency": "latency_s", "jitter": "jitter_s",
                "corrupt": "corrupt", "bandwidth": "bandwidth_bps"}


def run_flags_given(args: argparse.Namespace) -> list[str]:
    """The run flags (``--world``, ``--loss`` ...) given on the command line, as typed."""
    names = [*_FLAG_FIELDS, *_LINK_FIELDS, "config"]
    return [f"--{n.replace('_', '-')}" for n in names if getattr(args, n, None) is not None]


def config_from_args(args: argparse.Namespace) -> RunConfig:
    """The run config: ``--config`` file (if any), then every flag given on top of it."""
    base = load_config(args.config) if getattr(args, "config", None) else RunConfig()
    changes = {}
    for flag, name in _FLAG_FIELDS.items():
        value = getattr(args, flag, None)
        if value is not None:
            changes[name] = value
    for flag in ("max_sim_time", "latency", "jitter", "loss", "corrupt", "bandwidth"):
        value = getattr(args, flag, None)
        if value is not None and not math.isfinite(value):
            raise UsageError(f"--{flag.replace('_', '-')} must be finite, got {value}")
    link = {name: getattr(args, flag) for flag, name in _LINK_FIELDS.items()
            if getattr(args, flag, None) is not None}
    if link:
        changes["link"] = LinkFaults(**{**base.link.__dict__, **link})
    return base.replace(**changes) if changes else base


def output_from_args(args: argparse.Namespace) -> OutputConfig:
    return OutputConfig(out_dir=args.out, run_id=args.run_id, record=args.record,
                        no_record=args.no_record, spawn=args.spawn, connect=args.connect,
                        lidar_decimation=args.lidar_decimation,
                        progress=progress_enabled(args))


def format_summary(result) -> str:
    s = result.summary
    cov = s.get("coverage", {}).get("boundary")
    cov_text = "n/a" if cov is None else f"{100 * cov:.1f}%"
    reach = s.get("coverage", {}).get("reachable")
    if cov is not None and reach is not None and reach < 1.0:
        cov_text += f" of the {100 * reach:.1f}% its body could see from where it can go"
    iou = s.get("map_error", {}).get("free_iou")
    work = (s.get("planner_end") or {}).get("work") or {}
    why = f" ({work['text']})" if s["ended"] != "finished" and work.get("text") else ""
    lines = [
        f"run {result.run_id}: {s['ended']}{why}",
        f"  world {s['world']}, {s['robots']} robot(s), planner {s['planner']}, "
        f"seed {s['seed']}",
        f"  steps {s['steps']['total']} {s['steps']['per_robot']}, "
        f"path {s['path_length_m']['total']:.2f} m, sim time {s['sim_time_s']:.1f} s, "
        f"wall {s['wall_time_s']:.1f} s",
        f"  boundary coverage {cov_text}"
        + ("" if iou is None else f", free-space IoU {iou:.3f}"),
        f"  results in {result.run_dir}",
    ]
    if "target" in s:
        lines.insert(4, f"  target {s['target']['xy']}: "
                        + ("seen" if s["target"]["seen"] else "not seen"))
    if result.recording is not None:
        lines.append(f"  open the recording: fleet view {result.run_dir}   "
                     f"(or: rerun {result.recording})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from fleet.run import run as run_fleet

    config = config_from_args(args)
    output = output_from_args(args)
    if config.gui:
        from sim import check_gui

        check_gui()  # before the run starts: no run folder for a window that cannot open
    from fleet.kernel_feedback import kernel_feedback

    with kernel_feedback(enabled=output.progress):  # the first run after an install compiles
        result = run_fleet(config, output)
    print(format_summary(result))
    if not result.ok:
        from fleet.run.plugins import PlannerPluginError

        print(f"fleet run: {result.ended}", file=sys.stderr)
        return 2 if isinstance(result.error, PlannerPluginError) else 1  # a user's planner
    return 0
