"""Progress of long verbs on stderr, drawn by tqdm.

Three displays (:class:`Display`), chosen by :func:`display_for`:

- ``BAR``: on a terminal, a live tqdm bar redrawn in place;
- ``LINES``: in a pipe or a file, the same text as whole lines (no carriage returns), at
  most one every ``line_interval_s`` wall seconds plus a last one when the work ends, so
  that a log of a run of any length stays short and greppable;
- ``OFF``: nothing (``--quiet``).

A display is a view only: it reads the wall clock to pace itself and never feeds anything
back into a run.

Helpers for the verbs:

- :class:`RunProgress`: the vantage steps of one run and its sim time (no total: a run
  ends when the world is explored, long before its step cap as a rule);
- :func:`runs_progress` -> :class:`CountProgress`: a known number of runs (``fleet sweep``,
  ``fleet reproduce``): bar, elapsed time, ETA, finished and failed counts;
- :func:`announce`: one line, in every display but ``OFF``.
"""

from __future__ import annotations

import re
import sys
import threading
import time
from enum import Enum
from typing import Any, TextIO

from tqdm import tqdm

#: Wall seconds between two lines in the ``LINES`` display.
LINE_INTERVAL_S = 10.0
#: Wall seconds between two redraws of a ``BAR``.
BAR_INTERVAL_S = 0.5


class Display(str, Enum):
    """How progress is shown."""

    BAR = "bar"
    LINES = "lines"
    OFF = "off"


def _isatty(stream: Any) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


def display_for(enabled: bool | None, stream: TextIO | None = None) -> Display:
    """The display for a stream (default ``sys.stderr``).

    Parameters
    ----------
    enabled : bool or None
        False: ``OFF`` (``--quiet``). True or None: a bar on a terminal, lines elsewhere.
    """
    if enabled is False:
        return Display.OFF
    return Display.BAR if _isatty(sys.stderr if stream is None else stream) else Display.LINES


class LineStream:
    """A text stream for tqdm that turns its in-place redraws into whole lines.

    tqdm redraws by writing ``"\\r" + text``; each non-blank piece between carriage
    returns and newlines becomes one line here, and a piece equal to the line before is
    dropped (tqdm's final redraw repeats the last state).
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self._last: str | None = None
        self.lines = 0

    def write(self, text: str) -> int:
        for piece in re.split(r"[\r\n]", text):
            line = piece.strip()
            if line and line != self._last:
                self.stream.write(line + "\n")
                self._last = line
                self.lines += 1
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def make_bar(desc: str, *, total: int | None = None, unit: str = "it",
             enabled: bool | None = None, stream: TextIO | None = None,
             line_interval_s: float = LINE_INTERVAL_S,
             bar_format: str | None = None, lines_format: str | None = None,
             **extra: Any) -> tqdm:
    """A tqdm bar in the display :func:`display_for` picks (disabled for ``OFF``).

    ``bar_format`` is tqdm's format on a terminal (None: tqdm's own); ``lines_format`` the
    format of a line in a pipe (None: ``bar_format`` without its ``{bar}`` field);
    ``extra`` goes to :class:`tqdm.tqdm` as it is.
    """
    out = sys.stderr if stream is None else stream
    display = display_for(enabled, out)
    common: dict[str, Any] = {"desc": desc, "total": total, "unit": unit, "leave": True,
                              "disable": display is Display.OFF, **extra}
    if display is Display.LINES:
        fmt = lines_format or (bar_format or "").replace("{bar}", "").replace("||", "") or None
        if fmt is None:
            fmt = ("{desc}: {n_fmt}/{total_fmt} {unit}s ({percentage:.0f} %) "
                   "[{elapsed}<{remaining}{postfix}]") if total is not None else \
                "{desc}: {n_fmt} {unit}s [{elapsed}{postfix}]"
        return tqdm(file=LineStream(out), mininterval=line_interval_s, miniters=1,
                    maxinterval=max(line_interval_s, 10.0), ncols=200, bar_format=fmt,
                    ascii=True, **common)
    return tqdm(file=out, mininterval=BAR_INTERVAL_S, miniters=1, dynamic_ncols=True,
                bar_format=bar_format, **common)


def announce(text: str, *, enabled: bool | None = None, stream: TextIO | None = None) -> None:
    """Write one line of feedback (``"fleet station: waiting for 2 vehicles ..."``) unless
    the display is ``OFF``; on a terminal it does not break a bar that is drawn."""
    out = sys.stderr if stream is None else stream
    if display_for(enabled, out) is Display.OFF:
        return
    tqdm.write(text, file=out)
    out.flush()


class RunProgress:
    """The vantage steps and sim time of one run: ``"run fig7-s0: 4 steps [00:03, sim 12.3 s]"``.

    Parameters
    ----------
    desc : str
        What is running.
    enabled : bool or None
        See :func:`display_for`.
    stream : text stream, default ``sys.stderr``
    delay_s : float
        Show nothing during the first ``delay_s`` wall seconds (short runs stay quiet).
    line_interval_s : float
        Wall seconds between lines in a pipe.
    """

    def __init__(self, desc: str, *, enabled: bool | None = None,
                 stream: TextIO | None = None, delay_s: float = 2.0,
                 line_interval_s: float = LINE_INTERVAL_S) -> None:
        out = sys.stderr if stream is None else stream
        self.display = display_for(enabled, out)
        self._desc = desc
        self._out = out
        self._line_interval_s = line_interval_s
        self._bar: tqdm | None = None
        self._start = time.monotonic()
        self._show_at = self._start + delay_s
        self._next = self._show_at
        self._steps = 0
        self._sim_s = 0.0

    @property
    def interval_s(self) -> float:
        return BAR_INTERVAL_S if self.display is Display.BAR else self._line_interval_s

    def update(self, sim_time_s: float, steps: int, max_steps: int | None = None,
               force: bool = False) -> None:
        """Note the run's sim time (s) and vantage steps; redraw when it is time.

        ``max_steps`` (the cap) is accepted and not shown: it is no total to count to.
        """
        self._steps, self._sim_s = int(steps), float(sim_time_s)
        if self.display is Display.OFF:
            return
        now = time.monotonic()
        if not force and now < self._next:
            return
        self._next = now + self.interval_s
        self._draw()

    def _draw(self) -> None:
        if self._bar is None:
            # A tiny delay: tqdm draws nothing as it starts, the refresh below draws.
            self._bar = make_bar(self._desc, unit="step", stream=self._out,
                                 enabled=self.display is not Display.OFF,
                                 line_interval_s=self._line_interval_s,
                                 bar_format="{desc}: {n_fmt} steps [{elapsed}{postfix}]",
                                 delay=1e-9)
            self._bar.start_t -= time.monotonic() - self._start  # elapsed since the start
        self._bar.n = self._steps
        self._bar.set_postfix_str(f"sim {self._sim_s:.1f} s", refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        """Draw the last state (if anything was drawn) and end the line."""
        if self._bar is not None:
            self._draw()
            self._bar.close()
            self._bar = None


class CountProgress:
    """A known number of jobs: ``"sweep: 12/40 runs (30 %) [00:35<01:21, finished 11, failed 1]"``.

    Nothing is shown during the first ``delay_s`` wall seconds (a sweep that cannot start,
    a cluster that does not answer, gives its error line alone); from then on a thread
    redraws it every interval, so that the elapsed time runs while the first runs work.
    """

    def __init__(self, desc: str, total: int, *, unit: str = "run", enabled: bool | None = None,
                 stream: TextIO | None = None, line_interval_s: float = LINE_INTERVAL_S,
                 delay_s: float = 5.0) -> None:
        self.finished = 0
        self.failed = 0
        self._desc, self._total, self._unit = desc, int(total), unit
        self._out = sys.stderr if stream is None else stream
        self._enabled = enabled
        self.display = display_for(enabled, self._out)
        self._line_interval_s = line_interval_s
        self._start = time.monotonic()
        self._bar: tqdm | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if self.display is not Display.OFF:
            self._thread = threading.Thread(target=self._tick, args=(delay_s,), daemon=True,
                                            name="count-progress")
            self._thread.start()

    def _counts(self) -> str:
        return f"finished {self.finished}, failed {self.failed}"

    def _tick(self, delay_s: float) -> None:
        if self._stop.wait(delay_s):
            return
        interval = BAR_INTERVAL_S if self.display is Display.BAR else self._line_interval_s
        while True:
            with self._lock:
                self._draw()
            if self._stop.wait(interval):
                return

    def _draw(self) -> None:
        if self._bar is None:
            self._bar = make_bar(self._desc, total=self._total, unit=self._unit,
                                 enabled=self._enabled, stream=self._out,
                                 line_interval_s=self._line_interval_s, delay=1e-9,
                                 initial=self.finished + self.failed)
            self._bar.start_t -= time.monotonic() - self._start  # elapsed since the start
        self._bar.n = self.finished + self.failed
        self._bar.set_postfix_str(self._counts(), refresh=False)
        self._bar.refresh()

    def done(self, ok: bool = True) -> None:
        """One job ended: finished (``ok``) or failed."""
        with self._lock:
            if ok:
                self.finished += 1
            else:
                self.failed += 1
            if self._bar is not None:
                self._draw()

    def close(self, draw: bool = True) -> None:
        """Stop; draw the last state if anything was drawn (and ``draw``)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        with self._lock:
            if self._bar is not None:
                if draw:
                    self._draw()
                self._bar.close()
                self._bar = None

    def __enter__(self) -> CountProgress:
        return self

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        self.close(draw=exc_type is None)


def runs_progress(desc: str, total: int, *, enabled: bool | None = None,
                  stream: TextIO | None = None, delay_s: float = 5.0) -> CountProgress:
    """Progress of ``total`` runs (``fleet sweep``, ``fleet reproduce``); call
    ``.done(ok)`` as each run ends and ``.close()`` at the end (or use it in ``with``)."""
    return CountProgress(desc, total, unit="run", enabled=enabled, stream=stream,
                         delay_s=delay_s)
