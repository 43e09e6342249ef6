"""Finding the rerun viewer executable that rerun-sdk installs."""

from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from pathlib import Path

VIEWER_NAME = "rerun"

#: One line telling a user how to get the viewer.
INSTALL_HINT = (
    "no rerun viewer found: 'pip install rerun-sdk==0.41.0' installs the 'rerun' command "
    "(or put it on PATH)"
)


def _scripts_dirs() -> list[Path]:
    """Where this interpreter's console scripts live (the venv's ``bin``)."""
    dirs = []
    scripts = sysconfig.get_path("scripts")
    if scripts:
        dirs.append(Path(scripts))
    dirs.append(Path(sys.executable).parent)
    return dirs


def find_viewer(path: str | None = None) -> Path | None:
    """The ``rerun`` viewer executable, or None when there is none.

    Looks on ``path`` (default: the ``PATH`` environment variable), then next to the running
    interpreter, where ``pip install rerun-sdk`` puts it when the venv is not activated.
    """
    found = shutil.which(VIEWER_NAME, path=path)
    if found:
        return Path(found)
    if path is not None:
        return None
    for folder in _scripts_dirs():
        candidate = folder / VIEWER_NAME
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    return None
