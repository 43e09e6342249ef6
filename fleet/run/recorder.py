"""Opening the run's recorder (rerun), or a silent stand-in when recording is off."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import worlds

log = logging.getLogger(__name__)


class SilentRecorder:
    """Has every ``Recorder`` method and records nothing."""

    def log_robot(self, *args: Any, **kwargs: Any) -> None: ...
    def log_scan(self, *args: Any, **kwargs: Any) -> None: ...
    def log_visibility(self, *args: Any, **kwargs: Any) -> None: ...
    def log_decision(self, *args: Any, **kwargs: Any) -> None: ...
    def log_map(self, *args: Any, **kwargs: Any) -> None: ...
    def log_metrics(self, *args: Any, **kwargs: Any) -> None: ...
    def log_event(self, *args: Any, **kwargs: Any) -> None: ...
    def close(self) -> None: ...


def open_recorder(path: Path | None, world: worlds.World, *, spawn: bool = False,
                  connect: str | None = None, lidar_decimation: int = 1,
                  n_robots: int = 1) -> tuple[Any, Path | None]:
    """A recorder writing ``path`` (None: none) and the path it really writes.

    Falls back to a :class:`SilentRecorder` when the recording package is not installed.
    """
    try:
        from fleet.recording import NullRecorder, Recorder
    except ImportError:
        log.warning("fleet.recording is not available; the run is not recorded")
        return SilentRecorder(), None
    if path is None and not spawn and connect is None:
        return NullRecorder(), None
    rec = Recorder(path, world=world, spawn=spawn, connect=connect,
                   lidar_decimation=lidar_decimation, robot_ids=list(range(n_robots)))
    return rec, path
