"""The recorder of a run that records nothing (``--no-record``): no rerun import at all."""

from __future__ import annotations

from typing import Any


class NullRecorder:
    """A recorder that records nothing (``--no-record``); same methods as :class:`Recorder`."""

    path = None
    rows_logged = 0
    closed = False

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def __enter__(self) -> NullRecorder:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _nothing(self, *args: Any, **kwargs: Any) -> None:
        """Takes what a :class:`~fleet.recording.recorder.Recorder` method takes; does nothing."""

    log_robot = log_scan = log_visibility = log_decision = log_map = _nothing
    log_target = log_metrics = log_link = log_event = log_station_event = _nothing

    def close(self) -> None:
        self.closed = True
