"""Opening the run's recorder: a rerun ``Recorder``, or a ``NullRecorder`` when nothing is
to be recorded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import worlds
from fleet.recording.null import NullRecorder


def open_recorder(path: Path | None, world: worlds.World, *, spawn: bool = False,
                  connect: str | None = None, lidar_decimation: int = 1,
                  n_robots: int = 1) -> tuple[Any, Path | None]:
    """A recorder writing ``path`` (None: no file) and the path it really writes."""
    if path is None and not spawn and connect is None:
        return NullRecorder(), None
    from fleet.recording.recorder import Recorder  # rerun loads only when recording

    rec = Recorder(path, world=world, spawn=spawn, connect=connect,
                   lidar_decimation=lidar_decimation, robot_ids=list(range(n_robots)))
    return rec, path
