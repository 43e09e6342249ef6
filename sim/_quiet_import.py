"""Load pybullet without its build-time banner.

pybullet's C module writes ``pybullet build time: ...`` to the process's standard error the
first time it is imported. The ``fleet`` CLI promises one line on stderr for a user mistake,
so :func:`import_pybullet` points file descriptor 2 at the null device for the duration of
that import only, then puts it back. Nothing else is changed; once loaded, every later
``import pybullet`` is the cached module.
"""

from __future__ import annotations

import os
import sys
from types import ModuleType


def import_pybullet() -> ModuleType:
    """Import and return :mod:`pybullet` with its import-time banner dropped."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no usable fd 2: import as it is
        import pybullet

        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet
