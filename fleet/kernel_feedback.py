"""Feedback while the numba kernels compile: once per install (or change of their sources).

numba compiles a kernel on its first call and keeps it in its on-disk cache
(:mod:`perception.kernel_cache` keeps that cache in step with the sources), so the first
run after an install spends about a minute compiling and later runs load the kernels in
a fraction of a second. :func:`kernel_feedback` listens to numba's ``numba:compile``
events, which fire only for real compilations (a kernel loaded from the cache fires
none), and shows what is compiling: ``"compiling kernels, once per install: 12 compiled
[00:31, now perception.eno.eno_build_into]"``, as a bar on a terminal and as lines in a pipe.
A thread redraws it while a long kernel compiles (LLVM runs outside the GIL).

Only the project's own kernels count (``perception``, ``sim``, ``planning``, ``worlds``);
the number to expect is not known beforehand (it depends on the verb and its options), so
the display counts up and says how long it has taken.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, TextIO

from numba.core import event as numba_event

#: Packages whose kernels are counted.
PACKAGES = ("perception", "sim", "planning", "worlds")
LABEL = "compiling kernels, once per install"


class _Compiles(numba_event.Listener):
    """numba event listener: counts the project's kernels as they finish compiling."""

    def __init__(self, enabled: bool | None, stream: TextIO | None) -> None:
        super().__init__()
        self.enabled = enabled
        self.stream = stream
        self.bar: Any = None
        self.compiled: list[str] = []
        self._depth = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.started_s: float | None = None

    @staticmethod
    def _name(event: Any) -> str | None:
        dispatcher = (getattr(event, "data", None) or {}).get("dispatcher")
        func = getattr(dispatcher, "py_func", None)
        module = getattr(func, "__module__", "") or ""
        if module.split(".")[0] not in PACKAGES:
            return None
        return f"{module}.{func.__name__}"

    def on_start(self, event: Any) -> None:
        name = self._name(event)
        if name is None:
            return
        with self._lock:
            self._depth += 1
            first = self.bar is None
            if first:
                self._open()
            self.bar.set_postfix_str(f"now {name}", refresh=first)

    def on_end(self, event: Any) -> None:
        name = self._name(event)
        if name is None:
            return
        with self._lock:
            self._depth -= 1
            self.compiled.append(name)
            if self.bar is not None:
                self.bar.update(1)

    def _open(self) -> None:
        from fleet.progress import Display, display_for, make_bar

        self.started_s = time.monotonic()
        self.bar = make_bar(LABEL, unit="kernel", enabled=self.enabled, stream=self.stream,
                            bar_format="{desc}: {n_fmt} compiled [{elapsed}{postfix}]",
                            delay=1e-9)  # drawn by the caller, with the kernel's name
        if display_for(self.enabled, self.stream) is not Display.OFF:
            self._thread = threading.Thread(target=self._tick, name="kernel-feedback",
                                            daemon=True)
            self._thread.start()

    def _tick(self) -> None:
        interval = max(1.0, float(self.bar.mininterval))
        while not self._stop.wait(interval):
            with self._lock:
                self.bar.refresh()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        if self.bar is not None:
            with self._lock:
                took = time.monotonic() - (self.started_s or time.monotonic())
                self.bar.set_postfix_str(f"done in {took:.0f} s; later runs load them at once",
                                         refresh=False)
                self.bar.refresh()
                self.bar.close()


@contextmanager
def kernel_feedback(enabled: bool | None = None, stream: TextIO | None = None) -> Iterator[_Compiles]:
    """Show the kernels that compile inside the block (nothing when none does).

    Parameters
    ----------
    enabled : bool or None
        False: no display (``--quiet``); see :func:`fleet.progress.display_for`.
    stream : text stream, default ``sys.stderr``

    Yields the listener: its ``compiled`` list names each kernel compiled, in order.
    """
    listener = _Compiles(enabled, stream)
    numba_event.register("numba:compile", listener)
    try:
        yield listener
    finally:
        numba_event.unregister("numba:compile", listener)
        listener.close()
