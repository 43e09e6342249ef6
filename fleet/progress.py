"""A one-line progress display on a text stream (stderr), redrawn in place.

It is a view only: it reads the wall clock to limit how often it redraws and never feeds
anything back into a run.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Redraw ``"<label>  t=12.3 s  steps 4/100  <extra>"`` at most every ``interval_s``.

    Parameters
    ----------
    enabled : bool or None
        None: draw only when ``stream`` is a terminal.
    stream : text stream, default ``sys.stderr``
    interval_s : float
        Minimum wall time between redraws, seconds.
    delay_s : float
        Draw nothing during the first ``delay_s`` wall seconds, so short runs stay quiet.
    """

    def __init__(self, label: str, *, enabled: bool | None = None, stream: TextIO | None = None,
                 interval_s: float = 0.5, delay_s: float = 2.0) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.label = label
        self.interval_s = interval_s
        self._start = time.monotonic()
        self._next = self._start + delay_s
        self._width = 0
        self.lines_drawn = 0

    def update(self, sim_time_s: float, steps: int, max_steps: int, extra: str = "",
               force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now < self._next:
            return
        self._next = now + self.interval_s
        text = f"{self.label}  t={sim_time_s:.1f} s  steps {steps}/{max_steps}"
        if extra:
            text += f"  {extra}"
        pad = max(0, self._width - len(text))
        self.stream.write("\r" + text + " " * pad)
        self.stream.flush()
        self._width = len(text)
        self.lines_drawn += 1

    def close(self) -> None:
        """End the line, if one was drawn."""
        if self.enabled and self._width:
            self.stream.write("\n")
            self.stream.flush()
            self._width = 0
