"""Keeps numba's on-disk cache of this package's kernels in step with their sources.

Numba stamps a cached kernel with the modification time and size of the one file that
defines it, not of the files that define the kernels it calls: its documentation lists
this among the cache's limitations. The fused pipeline kernel (``pipeline.py``) compiles
in the binning, TV, edge, ENO and horizon kernels of other modules, so after an update of
``tv.py`` alone the cached pipeline would go on running the old TV code, silently.

So at import the package hashes its own sources and compares the hash with the one
recorded beside the cache; when they differ (or none is recorded) it deletes the
package's cache files, and each kernel compiles afresh once. Only the cache numba keeps
next to the sources (``__pycache__``, its default wherever that folder is writable) is
handled; a cache moved elsewhere with ``NUMBA_CACHE_DIR`` is left to its owner.
Processes starting together may both clear the cache: numba recompiles a kernel whose
cache files are missing, so that costs time, never correctness.
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

log = logging.getLogger(__name__)

#: The file, inside the package's ``__pycache__``, that records the hash of the sources
#: the cached kernels were compiled from.
STAMP_NAME = "kernel-sources.sha256"


def sources_digest(folder: Path) -> str:
    """SHA-256 (hex) of the names and bytes of the ``*.py`` files directly in ``folder``."""
    h = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        h.update(path.name.encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def refresh(folder: Path) -> bool:
    """Delete the numba cache files in ``folder/__pycache__`` unless they were compiled
    from the sources now in ``folder``; record the sources' hash. Returns whether files
    were deleted. Never raises for a folder that cannot be read or written (the cache
    then stays as numba left it)."""
    cache = folder / "__pycache__"
    stamp = cache / STAMP_NAME
    try:
        digest = sources_digest(folder)
        if stamp.is_file() and stamp.read_text().strip() == digest:
            return False
        stale = [p for p in cache.glob("*.nb[ic]")] if cache.is_dir() else []
        for path in stale:
            path.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest + "\n")
    except OSError as exc:
        log.debug("kernel cache in %s left as it is: %s", cache, exc)
        return False
    if stale:
        log.info("sources changed: %d cached kernel files in %s removed", len(stale), cache)
    return bool(stale)
