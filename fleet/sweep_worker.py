"""The first thing a sweep's pool worker runs: it dies with its sweep, in every phase.

A spawned worker imports this module (and the project's ``fleet`` and ``fleet.cli``
packages, which import little) and runs :func:`die_with` before anything else of the
project, long before the imports a run needs. So a sweep killed outright (``kill -9``)
never leaves a worker behind, even one still starting: such a worker went on for minutes,
finished a seed while ``--resume`` ran, and made the resume fail.

Ctrl-C reaches the workers too (the terminal signals the whole process group). The sweep
spawns them with SIGINT blocked (:func:`sigint_blocked`), so that one arriving while a
worker starts waits; :func:`die_with` then installs the worker's own handler and unblocks
it: during a run (:func:`running`) it raises ``KeyboardInterrupt``, so that the run
finishes its folder as ``interrupted``; a worker starting or idle just ends, silently
(its sweep, interrupted too, says so in one line).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

#: Seconds between a worker's checks that its sweep is alive (where the kernel cannot be
#: asked to kill it: not Linux).
ORPHAN_CHECK_S = 0.5
_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_running = False


@contextmanager
def sigint_blocked() -> Iterator[None]:
    """SIGINT held back in this thread while the block runs (processes spawned meanwhile
    start with it blocked); one that arrived is delivered when the block ends."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


@contextmanager
def running() -> Iterator[None]:
    """Mark the worker busy with a run: a Ctrl-C now interrupts the run (which finishes
    its folder) instead of ending the worker."""
    global _running
    _running = True
    try:
        yield
    finally:
        _running = False


def _on_sigint(signum: int, frame: object) -> None:
    if _running:
        raise KeyboardInterrupt
    os._exit(1)


def _death_signal() -> bool:
    """Ask Linux to SIGKILL this process when its parent dies; whether that was done."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def die_with(parent_pid: int) -> None:
    """Pool worker initialiser: end this worker as soon as the sweep ``parent_pid`` dies.

    On Linux the kernel kills it (``PR_SET_PDEATHSIG``); the parent's pid is checked once
    that is set, since the sweep may have died while the worker was starting (then its
    parent is already another process); elsewhere a thread checks every
    :data:`ORPHAN_CHECK_S` seconds. Also sets the worker's Ctrl-C handling (module
    docstring).
    """
    armed = _death_signal()
    if os.getppid() != parent_pid:
        os._exit(1)
    signal.signal(signal.SIGINT, _on_sigint)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a Ctrl-C held back: now
    if armed:
        return

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(ORPHAN_CHECK_S)
        os._exit(1)

    threading.Thread(target=watch, name="sweep-orphan-watch", daemon=True).start()
