"""numba's cache follows the sources of kernels that call kernels of other modules."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from perception.kernel_cache import STAMP_NAME, refresh, sources_digest


def test_refresh_clears_the_cache_once_a_source_changes(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    old = [cache / "a.f-3.py311.nbi", cache / "a.f-3.py311.1.nbc"]
    for p in old:
        p.write_bytes(b"old")
    keep = cache / "a.cpython-311.pyc"
    keep.write_bytes(b"bytecode")
    assert refresh(tmp_path) is True  # nothing recorded yet: cleared
    assert not any(p.exists() for p in old) and keep.exists()
    assert (cache / STAMP_NAME).read_text().strip() == sources_digest(tmp_path)
    fresh = cache / "a.f-3.py311.nbi"
    fresh.write_bytes(b"new")
    assert refresh(tmp_path) is False and fresh.exists()  # same sources: kept
    (tmp_path / "b.py").write_text("y = 2\n")  # a new module changes the sources too
    assert refresh(tmp_path) is True and not fresh.exists()
    (tmp_path / "b.py").write_text("y = 3\n")
    assert sources_digest(tmp_path) != (cache / STAMP_NAME).read_text().strip()


def test_refresh_leaves_an_unwritable_folder_alone(tmp_path):
    missing = tmp_path / "nowhere"
    assert refresh(missing) is False  # no sources, no folder: nothing to do, no error


def _run(pkg_parent: Path) -> str:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(pkg_parent), *sys.path]))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", "import kpkg.outer as o; print(o.f())"],
                         env=env, capture_output=True, text=True, timeout=120, check=True)
    return out.stdout.strip()


def test_a_cached_kernel_follows_a_change_in_the_kernel_it_calls(tmp_path):
    """The case numba's own cache misses: ``outer.f`` calls ``inner.g``; only
    ``inner.py`` changes. With the package refreshing its cache at import, the second
    run compiles afresh and sees the new ``g``."""
    pkg = tmp_path / "kpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(textwrap.dedent("""
        from pathlib import Path
        from perception.kernel_cache import refresh
        refresh(Path(__file__).resolve().parent)
    """))
    (pkg / "outer.py").write_text(textwrap.dedent("""
        import numba
        from kpkg.inner import g

        @numba.njit(cache=True)
        def f():
            return g() + 10
    """))
    inner = pkg / "inner.py"
    inner.write_text("import numba\n\n@numba.njit(cache=True)\ndef g():\n    return 1\n")
    assert _run(tmp_path) == "11"
    assert list((pkg / "__pycache__").glob("outer.f-*.nbi"))  # compiled and cached
    inner.write_text("import numba\n\n@numba.njit(cache=True)\ndef g():\n    return 22\n")
    assert _run(tmp_path) == "32"
