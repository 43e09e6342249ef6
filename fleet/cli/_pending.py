"""Verbs whose work has not landed yet say so in one line and exit 2."""

from __future__ import annotations

import argparse
import sys


def add_pending(sub: argparse._SubParsersAction, verb: str, summary: str, issue: int) -> None:
    parser = sub.add_parser(verb, help=f"{summary} (not available yet)", description=summary)
    parser.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)

    def run(args: argparse.Namespace) -> int:
        print(f"fleet {verb}: not available yet (issue {issue} has not landed)", file=sys.stderr)
        return 2

    parser.set_defaults(func=run)
