"""``fleet reproduce NAME|all``: the paper's experiments, each with report.json, a markdown
table and PNG figures; ``all --summary`` writes docs/RESULTS.md."""

from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

from fleet.cli.errors import UsageError

#: --runs that the estimates of --help are given at (the default, and the paper's), and
#: the --jobs (one per core of the machine they were measured on).
ESTIMATE_AT = (20, 1000)
JOBS = 2


def duration(seconds: float) -> str:
    """``~40 s``, ``~3 min``, ``~2.5 h``."""
    if seconds < 90:
        return f"~{max(1, round(seconds))} s"
    if seconds < 5400:
        return f"~{round(seconds / 60)} min"
    return f"~{seconds / 3600:.1f} h"


def estimate(exp) -> str:
    """The time estimate of one experiment for --help (one worker)."""
    a, b = (exp.cost.seconds(n, JOBS) for n in ESTIMATE_AT)
    if abs(a - b) < 1:
        return duration(a)
    return f"{duration(a)} at --runs {ESTIMATE_AT[0]}, {duration(b)} at {ESTIMATE_AT[1]}"


def listing() -> str:
    from fleet.experiments import EXPERIMENTS

    lines = []
    for e in EXPERIMENTS.values():
        mark = "*" if e.explores else " "
        lines.append(f"  {e.name:11s}{mark} {e.title}\n                {estimate(e)}")
    total = [sum(e.cost.seconds(n, JOBS) for e in EXPERIMENTS.values()) for n in ESTIMATE_AT]
    lines.append(f"  all           every experiment above, in this order\n                "
                 f"{duration(total[0])} at --runs {ESTIMATE_AT[0]}, {duration(total[1])} at "
                 f"{ESTIMATE_AT[1]}")
    return "\n".join(lines)


class _Help(argparse.Action):
    """``-h``: list the experiments with their estimates, loaded only now (so that every
    other start of ``fleet`` stays quick)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show this help message and exit"):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        parser.description += "\n\nexperiments:\n" + listing()
        parser.print_help()
        parser.exit()


def add_parser(sub: argparse._SubParsersAction) -> None:
    from fleet.cli.feedback import add_quiet_flag

    p = sub.add_parser(
        "reproduce", help="rerun the paper's experiments (report, table, figures)", add_help=False,
        description=textwrap.fill(
            "Rerun one of the paper's experiments, or all of them, and write report.json, "
            "report.md (the table printed here) and PNG figures under "
            "<out>/reproduce-<name>-.../; 'all --summary' also writes docs/RESULTS.md. Times "
            f"are wall times with --jobs {JOBS}, measured on an idle 2-core machine (a loaded one "
            "takes several times longer); the runs spread over --jobs. "
            "* marks experiments whose numbers come from exploration runs (they move when "
            "the planner changes).", 88),
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-h", "--help", action=_Help)
    p.add_argument("name", metavar="NAME", help="an experiment (listed above), or all")
    p.add_argument("--runs", type=int, default=20, metavar="N",
                   help="scale of the statistical experiments (default 20; the paper used 1000 "
                        "for fig5, which runs N worlds with each planner)")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="runs at once (default 1)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where runs execute: local worker processes or Ray (as fleet sweep)")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="Ray cluster to join (auto, host:6379, ray://host:10001); with --backend ray")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--out", type=Path, default=Path("logs"), metavar="DIR")
    p.add_argument("--record", action="store_true", help="record every run (large)")
    p.add_argument("--walk-cap", type=int, default=400, metavar="N",
                   help="step cap of fig5's random walk (default 400, the paper's)")
    p.add_argument("--summary", action="store_true",
                   help="with all: write RESULTS.md and its figures into --docs")
    p.add_argument("--docs", type=Path, default=Path("docs"), metavar="DIR",
                   help="where --summary writes RESULTS.md and figures/ (default docs)")
    add_quiet_flag(p)
    p.set_defaults(func=run)


def result_command(args: argparse.Namespace) -> str:
    """The command line a report and RESULTS.md say they were made by: the options that
    decide the results (experiment, runs, jobs, seed, walk cap, backend, recording,
    summary), none of the machine's paths (``--out``, ``--docs``, ``--address``) or its
    display (``-q``)."""
    parts = ["fleet reproduce", args.name, f"--runs {args.runs}", f"--jobs {args.jobs}"]
    if args.seed != 0:
        parts.append(f"--seed {args.seed}")
    if args.walk_cap != 400:
        parts.append(f"--walk-cap {args.walk_cap}")
    if args.backend != "local":
        parts.append(f"--backend {args.backend}")
    if args.record:
        parts.append("--record")
    if args.summary:
        parts.append("--summary")
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    from fleet.cli.feedback import progress_enabled
    from fleet.experiments import EXPERIMENTS, reproduce
    from fleet.experiments.tables import claims_table, report_claims
    from fleet.progress import announce, runs_progress

    names = list(EXPERIMENTS) if args.name == "all" else [args.name]
    if args.name != "all" and args.name not in EXPERIMENTS:
        raise UsageError(f"unknown experiment {args.name!r}; known: {', '.join(EXPERIMENTS)} or all")
    for flag, value, low in (("--runs", args.runs, 1), ("--jobs", args.jobs, 1), ("--seed", args.seed, 0),
                             ("--walk-cap", args.walk_cap, 1)):
        if value < low:
            raise UsageError(f"{flag} must be >= {low}, got {value}")
    if args.summary and args.name != "all":
        raise UsageError("--summary writes RESULTS.md from every experiment: use it with all")
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address is for the ray backend: use it with --backend ray")
    command = result_command(args)

    total = sum(EXPERIMENTS[n].count(args.runs) for n in names)
    bar = runs_progress(f"fleet reproduce {args.name}", total, enabled=progress_enabled(args))

    def on_run(row: dict) -> None:
        ended = str(row.get("ended", ""))
        bar.done(not (ended.startswith("failed") or ended.startswith("lost")))

    def done(name: str, report: dict) -> None:
        if len(names) > 1:
            verdicts = [c.verdict.value for c in report_claims(report)]
            err = f", error: {report['error']}" if report.get("error") else ""
            announce(f"{name}: {verdicts.count('match')} match, {verdicts.count('close')} close, "
                     f"{verdicts.count('differs')} differ ({report['wall_time_s']:.0f} s){err}",
                     enabled=progress_enabled(args))

    with bar:
        folder, reports = reproduce(
            names, args.out, runs=args.runs, jobs=args.jobs, seed=args.seed, record=args.record,
            backend=args.backend, address=args.address, options={"walk_cap": args.walk_cap},
            docs_dir=args.docs if args.summary else None, command=command, on_run=on_run,
            on_experiment=done)
    if len(names) == 1:
        print((folder / "report.md").read_text(encoding="utf-8"), end="")
        print(f"\nreport: {folder / 'report.json'}")
    else:
        print(claims_table(c for r in reports for c in report_claims(r)), end="")
        print(f"\nreports: {folder}/<experiment>/report.json")
        if args.summary:
            print(f"summary: {args.docs / 'RESULTS.md'}")
    return 0
