"""Run ids and run folders.

A run id is ``<world>-s<seed>-<yyyymmdd-hhmmss>`` (UTC), with ``-2``, ``-3`` ... appended
when that folder already exists. The clock only names the folder; it is never an input to
results.
"""

from __future__ import annotations

import datetime as _dt
import re
from pathlib import Path


def _slug(text: str) -> str:
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._-")
    return slug or "world"


def make_run_id(world_name: str, seed: int, now: _dt.datetime | None = None) -> str:
    """A readable run id such as ``fig7-s0-20260101-120000``."""
    now = now or _dt.datetime.now(_dt.timezone.utc)
    return f"{_slug(world_name)}-s{seed}-{now.strftime('%Y%m%d-%H%M%S')}"


def create_run_dir(out_dir: Path, run_id: str | None, world_name: str, seed: int) -> Path:
    """Create and return a fresh run folder under ``out_dir``.

    An explicit ``run_id`` whose folder already holds a summary is refused (ValueError) so
    that results are never overwritten; a generated id gets a numeric suffix instead.
    """
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"cannot create output folder {out_dir}: {exc.strerror}") from None
    if run_id is not None:
        path = out_dir / run_id
        if (path / "summary.json").exists():
            raise ValueError(f"run folder {path} already holds a run; choose another --run-id")
        path.mkdir(exist_ok=True)
        return path
    base = make_run_id(world_name, seed)
    for n in range(1, 10_000):
        path = out_dir / (base if n == 1 else f"{base}-{n}")
        try:
            path.mkdir()
            return path
        except FileExistsError:
            continue
    raise ValueError(f"cannot find a free run folder name under {out_dir} for {base}")
