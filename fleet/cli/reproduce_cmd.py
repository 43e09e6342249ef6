"""``fleet reproduce FIG``: one of the paper's experiments, with a JSON report and a plot."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fleet.cli.errors import UsageError


class _Help(argparse.Action):
    """``-h``: list the experiments, loaded only now (``fleet --help`` stays quick)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show this help message and exit"):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from fleet.experiments import EXPERIMENTS

        listing = "\n".join(f"  {e.name:7s} {e.title}" for e in EXPERIMENTS.values())
        parser.description += "\n\nexperiments:\n" + listing
        parser.print_help()
        parser.exit()


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce", help="rerun one of the paper's experiments", add_help=False,
        description="Rerun one of the paper's experiments and write report.json and a PNG "
                    "plot under <out>/reproduce-<fig>-.../",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-h", "--help", action=_Help)
    p.add_argument("fig", metavar="FIG", help="experiment name (listed above)")
    p.add_argument("--runs", type=int, default=20, metavar="N",
                   help="seeded worlds for fig5 (default 20; the paper used 1000). Each "
                        "random-walk run may take up to 400 steps, a minute or two")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--out", type=Path, default=Path("logs"), metavar="DIR")
    p.add_argument("--record", action="store_true", help="record every run")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fleet.experiments import EXPERIMENTS, reproduce

    if args.fig not in EXPERIMENTS:
        raise UsageError(f"unknown experiment {args.fig!r}; known: {', '.join(EXPERIMENTS)}")
    if args.runs < 1:
        raise UsageError(f"--runs must be >= 1, got {args.runs}")
    if args.jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {args.jobs}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    folder, report = reproduce(args.fig, args.out, runs=args.runs, jobs=args.jobs,
                               seed=args.seed, record=args.record)
    print(json.dumps({k: v for k, v in report.items() if not isinstance(v, (dict, list))}
                     | {"folder": str(folder)}, default=str))
    print(f"report: {folder / 'report.json'}  plot: {folder / report['figure']}")
    return 0
