"""Files a run leaves in its folder, written atomically."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from fleet.files import file_error

#: Summary keys that depend on the wall clock; equal runs differ only here.
WALL_CLOCK_KEYS = ("wall_time_s", "started_utc", "run_id", "run_dir")


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if hasattr(value, "item") and callable(value.item) and getattr(value, "ndim", 1) == 0:
        value = value.item()
    if hasattr(value, "tolist"):
        return _jsonable(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def write_atomic(path: Path, text: str | bytes) -> None:
    """Write ``text`` (UTF-8) or bytes to ``path`` through a temporary file and a rename;
    an ``OSError`` names ``path``."""
    path = Path(path)
    try:
        _write_atomic(path, text)
    except OSError as exc:
        raise (exc if exc.filename else file_error(path, exc)) from None


def _write_atomic(path: Path, text: str | bytes) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(fd, 0o644)
        binary = isinstance(text, bytes)
        with os.fdopen(fd, "wb" if binary else "w", encoding=None if binary else "utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _dumps(value: Any, indent: int = 0) -> str:
    """JSON with one key per line, but lists of scalars (and of such lists) kept on one line."""
    pad = "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{pad}{json.dumps(k)}: {_dumps(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * indent + "}"
    if isinstance(value, list):
        flat = all(not isinstance(v, (dict, list)) for v in value)
        shallow = all(not isinstance(v, dict) and
                      (not isinstance(v, list) or all(not isinstance(u, (dict, list)) for u in v))
                      for v in value)
        if flat or (shallow and len(value) <= 4):
            return json.dumps(value)
        if not value:
            return "[]"
        items = [f"{pad}{_dumps(v, indent + 1)}" for v in value]
        return "[\n" + ",\n".join(items) + "\n" + "  " * indent + "]"
    return json.dumps(value)


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Atomically write ``data`` as JSON (NaN and inf become null)."""
    write_atomic(path, _dumps(_jsonable(data)) + "\n")


#: How a run folder without ``summary.json`` is reported: its run was killed outright
#: (``kill -9``, a power cut) before it could write its last file.
CRASHED = "crashed"


def crashed(run_dir: Path) -> bool:
    """Whether ``run_dir`` is a run folder (it holds the ``config.toml`` a run writes first)
    without the ``summary.json`` it writes last."""
    run_dir = Path(run_dir)
    return (run_dir / "config.toml").is_file() and not (run_dir / "summary.json").is_file()


def strip_wall_clock(summary: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``summary`` without the wall-clock fields, for comparing runs."""
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK_KEYS}
