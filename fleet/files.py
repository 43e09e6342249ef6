"""Errors of the files the testbed writes, named.

A write that fails on a file object (``f.write``, ``f.flush``) raises an ``OSError`` with
no file name, and a writer running in another thread (rerun's file sink) only says that it
stopped: :func:`file_error` makes the error that names the file, so that the command line
says which file could not be written ("one line naming the file").
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

#: ``errno`` values that mean "no room for this file": the disk (or the user's quota) is
#: full, or the file may not grow (``ulimit -f``).
NO_ROOM = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def disk_full(path: Path) -> bool:
    """Whether the filesystem holding ``path`` has (almost) no room left: under 64 KiB."""
    try:
        st = os.statvfs(Path(path).parent)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < 64 * 1024


def file_error(path: Path, exc: OSError | None = None, detail: str = "") -> OSError:
    """An ``OSError`` that names ``path`` (a write error of a file object does not): the
    errno and text of ``exc``, or with none (a writer in another thread that only says it
    stopped, ``detail``) ENOSPC when the disk is full, else EIO."""
    if exc is not None:
        return OSError(exc.errno, exc.strerror or str(exc), str(path))
    if disk_full(path):
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    return OSError(errno.EIO, f"could not finish writing the file ({detail})", str(path))
