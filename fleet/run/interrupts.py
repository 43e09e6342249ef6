"""Ctrl-C held back while a run's or a sweep's files are being finalised."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) until the block ends, so that writing a summary or a results
    table is never cut half-way; a Ctrl-C pressed meanwhile is passed on to the handler
    that was in place (``KeyboardInterrupt`` by default) as soon as the block exits. A
    second Ctrl-C inside the block raises at once.

    The Python handler is swapped for one that only notes the signal, rather than the
    signal being masked: a process-directed signal goes to any thread that does not mask
    it, and the interpreter then interrupts its main thread all the same. Off the main
    thread, where handlers cannot be set, the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def hold(signum: int, frame: object) -> None:
        if caught:  # a second Ctrl-C: the user means it (a flush that hangs, say)
            raise KeyboardInterrupt
        caught.append(signum)

    previous = signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)
        elif caught and previous == signal.SIG_DFL:
            raise KeyboardInterrupt
