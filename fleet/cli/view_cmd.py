"""``fleet view``: open a saved recording in the rerun viewer."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from fleet.cli.errors import UsageError
from fleet.recording import viewer

#: The first bytes of every ``.rrd`` file.
RRD_MAGIC = b"RRF2"


def resolve_recording(target: str | Path) -> Path:
    """The ``.rrd`` file named by ``target``: the file itself, or a run folder's
    ``recording.rrd``. Raises :class:`UsageError` naming what is missing or wrong."""
    path = Path(target)
    if path.is_dir():
        path = path / "recording.rrd"
        if not path.is_file():
            raise UsageError(f"{target}: run folder has no recording.rrd (was it run with --no-record?)")
    elif not path.is_file():
        raise UsageError(f"{target}: no such file or run folder")
    with path.open("rb") as fh:
        head = fh.read(len(RRD_MAGIC))
    if head != RRD_MAGIC:
        raise UsageError(f"{path}: not a rerun recording (expected an .rrd file)")
    return path


def open_viewer(executable: Path, recording: Path) -> subprocess.Popen:
    """Start the viewer on ``recording`` in its own session; returns at once."""
    return subprocess.Popen(
        [str(executable), str(recording)],
        stdin=subprocess.DEVNULL, start_new_session=True,
    )


def run(args: argparse.Namespace) -> int:
    recording = resolve_recording(args.target)
    executable = viewer.find_viewer()
    if executable is None:
        raise UsageError(viewer.INSTALL_HINT)
    proc = open_viewer(executable, recording)
    print(f"fleet view: opened {recording} in {executable.name} (pid {proc.pid})", file=sys.stderr)
    return 0


def add_parser(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "view", help="open a saved recording in the rerun viewer",
        description="Open a run's recording.rrd (or any .rrd file) in the rerun viewer.",
    )
    parser.add_argument("target", metavar="RUN_DIR|FILE",
                        help="a run folder (logs/<run-id>) or an .rrd file")
    parser.set_defaults(func=run)
