"""``fleet replay``: rebuild a run from a MAVLink telemetry log."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fleet.cli.errors import UsageError
from fleet.run.outputs import CRASHED, crashed


def _load_world(ref: str):
    try:
        import worlds
        load = worlds.load_world
    except (ImportError, AttributeError) as exc:
        raise UsageError(f"--world {ref}: world files cannot be loaded in this installation") from exc
    return load(ref)


def run(args: argparse.Namespace) -> int:
    from fleet.recording.replay import ReplayConfig, perception_settings_of_run, replay_tlog

    tlog = Path(args.tlog)
    if tlog.is_dir():
        tlog = tlog / "telemetry.tlog"
    if not tlog.is_file():
        raise UsageError(f"{args.tlog}: no such telemetry log")
    if not (args.resolution > 0):
        raise UsageError(f"--resolution must be > 0 metres, got {args.resolution}")
    out = Path(args.out) if args.out is not None else tlog.parent / "replay"
    world = _load_world(args.world) if args.world is not None else None
    live = tlog.parent / "recording.rrd"
    state = CRASHED if crashed(tlog.parent) else None
    if state == CRASHED:  # its recording may have no end either: no comparison with it
        print(f"fleet replay: {tlog.parent} has no summary.json: the run crashed (killed before "
              f"it could finish); replaying what its telemetry log holds", file=sys.stderr)
    result = replay_tlog(tlog, out_dir=out, world=world, record=not args.no_record,
                         config=ReplayConfig(resolution_m=args.resolution,
                                             visibility=perception_settings_of_run(tlog.parent)),
                         compare_with=live if live.is_file() and state is None else None,
                         run_state=state)
    s = result.summary
    if s["dropped_bytes"]:
        print(f"fleet replay: the log's last record was cut short: {s['dropped_bytes']} bytes "
              f"dropped, {s['records']} packets read before it", file=sys.stderr)
    steps = ", ".join(f"robot {r}: {n}" for r, n in s["steps"].items()) or "none"
    print(f"fleet replay: {s['records']} packets, vantage steps {steps}, "
          f"explored {100 * s['explored_fraction']:.1f}% -> {out}", file=sys.stderr)
    if s.get("live_free_iou") is not None:
        print(f"fleet replay: free space agrees with the live recording: IoU "
              f"{s['live_free_iou']:.4f}", file=sys.stderr)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "replay", help="rebuild a run from a MAVLink telemetry log",
        description="Rebuild poses, scans, visibility, the explored map and horizons from a "
                    "telemetry.tlog alone (simulated or real robots), through the same "
                    "perception and mapping code as a live run; writes recording.rrd and "
                    "replay.json.",
    )
    parser.add_argument("tlog", metavar="TLOG", help="a telemetry.tlog, or a run folder holding one")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder (default: 'replay' beside the tlog)")
    parser.add_argument("--world", metavar="W", default=None,
                        help="world name or file giving the arena (default: the data's extent)")
    parser.add_argument("--resolution", type=float, default=0.05, metavar="M",
                        help="explored-map cell size in metres (default 0.05, as live runs)")
    parser.add_argument("--no-record", action="store_true", help="write only replay.json")
    parser.set_defaults(func=run)
