"""The ``fleet`` command line: one module per verb under :mod:`fleet.cli`.

Every verb module exposes ``add_parser(subparsers)`` and a ``run(args) -> int``. User
mistakes raise :class:`UsageError` (or ``ValueError`` from a validating constructor); the
dispatcher turns them into one line on stderr and exit code 2, with no traceback. A file
that cannot be written (a full disk) is one line naming the file, exit 2.

Ctrl-C is one line (``fleet VERB: interrupted``) and exit code 130 at any moment: until a
verb starts its work there is nothing to finish, so the process ends at once (the
``fleet`` command sets this up as its first line, before its imports); once it runs, the
verb finishes its files and the dispatcher says so. rerun's own log lines (its Rust side
writes them to stderr) are off unless ``-v`` is given or ``RUST_LOG`` is set: what they
report reaches the user as our own one-line errors.
"""

from __future__ import annotations

import signal
import sys
import threading


def _interrupted_at_start(signum: int, frame: object) -> None:
    """SIGINT before a verb has started its work: nothing to finish, one line, exit 130."""
    import os

    os.write(2, b"fleet: interrupted\n")
    os._exit(130)


def _on_sigint(handler: object) -> object:
    """Install ``handler`` for SIGINT (main thread only); the one it replaces."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, handler)  # type: ignore[arg-type]


if sys.argv and sys.argv[0].rsplit("/", 1)[-1] == "fleet":  # the console script itself
    _on_sigint(_interrupted_at_start)

import argparse  # noqa: E402 - after the handler: Ctrl-C while importing is one line too
import importlib  # noqa: E402
import logging  # noqa: E402
import os  # noqa: E402
from collections.abc import Sequence  # noqa: E402

from fleet.cli.errors import UsageError  # noqa: E402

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
    previous = _on_sigint(_interrupted_at_start)
    try:
        return _dispatch(argv)
    finally:
        if previous is not None:
            _on_sigint(previous)


def _dispatch(argv: Sequence[str] | None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    if not any(w == "--verbose" or (len(w) > 1 and set(w[1:]) == {"v"} and w[0] == "-") for w in words):
        os.environ.setdefault("RUST_LOG", "off")  # before rerun is imported: it reads it once
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    _on_sigint(signal.default_int_handler)  # from here on the verb finishes its files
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
