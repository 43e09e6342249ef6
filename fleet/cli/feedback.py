"""The ``--quiet`` flag every long verb shares, and the feedback of ``fleet station``."""

from __future__ import annotations

import argparse
import logging
from collections.abc import Iterator
from contextlib import contextmanager


def add_quiet_flag(p: argparse.ArgumentParser) -> None:
    """``-q/--quiet``: no progress on stderr (results and errors are still printed)."""
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress on stderr (by default a bar on a terminal, "
                        "plain lines in a pipe)")


def progress_enabled(args: argparse.Namespace) -> bool | None:
    """False with ``--quiet``, else None (the display follows the stream)."""
    return False if getattr(args, "quiet", False) else None


#: Wall seconds after the station starts that it says whom it waits for.
WAIT_NOTICE_S = 1.0


class _StationEvents(logging.Handler):
    """Turns the station's ``discovered`` and ``observed`` events (logged by
    :mod:`fleet.station` as ``"t=%.2f robot %s %s: %s"``) into feedback lines."""

    def __init__(self, n_robots: int, enabled: bool | None) -> None:
        from fleet.progress import RunProgress

        super().__init__(logging.INFO)
        self.n_robots = n_robots
        self.enabled = enabled
        self.answered: list[int] = []
        self.steps = 0
        self.progress = RunProgress("fleet station", enabled=enabled)

    def emit(self, record: logging.LogRecord) -> None:
        from fleet.progress import announce

        args = record.args if isinstance(record.args, tuple) else ()
        if len(args) != 4:
            return
        t_s, robot, kind, text = args
        if kind == "discovered" and robot is not None and robot not in self.answered:
            self.answered.append(robot)
            left = self.n_robots - len(self.answered)
            announce(f"fleet station: robot {robot} answered ({text}); "
                     + (f"waiting for {left} more" if left > 0 else "all answered"),
                     enabled=self.enabled)
        elif kind == "observed":  # a vantage step: a scan handed to the planner
            self.steps += 1
            self.progress.update(float(t_s), self.steps)


@contextmanager
def station_feedback(n_robots: int, url: str, enabled: bool | None) -> Iterator[None]:
    """While a station runs: say whom it waits for, who answered, and count vantage steps.

    The station's events reach it through the ``fleet.station`` logger; the console log
    keeps its own level (``-v`` still shows every event). Load the station's modules
    before entering: the waiting notice comes :data:`WAIT_NOTICE_S` after.
    """
    import threading

    from fleet.progress import announce

    if enabled is False:
        yield
        return
    # Said a moment after the start, so that a link that cannot open gives its one error
    # line alone (opening it takes milliseconds once the modules are loaded).
    waiting = threading.Timer(WAIT_NOTICE_S, announce, kwargs={"enabled": enabled}, args=(
        f"fleet station: waiting for {n_robots} vehicle(s) (system ids 1..{n_robots}) "
        f"on {url}; Ctrl-C to stop",))
    waiting.daemon = True
    waiting.start()
    logger = logging.getLogger("fleet.station")
    root = logging.getLogger()
    console = root.getEffectiveLevel()
    raised = [(h, h.level) for h in root.handlers if h.level < console]
    for h, _ in raised:
        h.setLevel(console)  # INFO records now reach the root: its console stays as it was
    old_level = logger.level
    handler = _StationEvents(n_robots, enabled)
    logger.addHandler(handler)
    logger.setLevel(min(logging.INFO, logger.getEffectiveLevel()))
    try:
        yield
    finally:
        waiting.cancel()
        handler.progress.close()
        logger.removeHandler(handler)
        logger.setLevel(old_level)
        for h, level in raised:
            h.setLevel(level)
