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

    def log_robot(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_scan(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_visibility(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_decision(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_map(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_target(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_metrics(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_link(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_event(self, *args: Any, **kwargs: Any) -> None:
        pass

    def log_station_event(self, *args: Any, **kwargs: Any) -> None:
        pass

    def close(self) -> None:
        self.closed = True
