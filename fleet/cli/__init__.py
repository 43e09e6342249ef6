"""The ``fleet`` command line: one module per verb under :mod:`fleet.cli`.

Every verb module exposes ``add_parser(subparsers)`` and a ``run(args) -> int``. User
mistakes raise :class:`UsageError` (or ``ValueError`` from a validating constructor); the
dispatcher turns them into one line on stderr and exit code 2, with no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence

from fleet.cli.errors import UsageError

VERBS = ("run", "worlds", "sweep", "reproduce", "vehicles", "station", "replay", "view")


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="fleet",
        description="horizon-fleet: visibility-based exploration with simulated robot fleets",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    sub.required = True
    for verb in VERBS:
        module = importlib.import_module(f"fleet.cli.{verb}_cmd")
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fleet`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # inside the try: a reader that went away is handled below
        return code
    except BrokenPipeError:
        # The reader went away (`fleet worlds list | head`): stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except (UsageError, ValueError, OverflowError) as exc:
        print(f"fleet {args.verb}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path that is a folder, not a folder, missing, not writable ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"fleet {args.verb}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"fleet {args.verb}: error: out of memory (is a world, a grid resolution or a "
              f"count far too large?)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"fleet {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
