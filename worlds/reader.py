"""Typed, located reading of parsed TOML tables: every problem becomes
``"file:line: key: problem"`` and reading carries on, so one pass reports them all."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from worlds.toml_lines import Path, format_path, line_of

REQUIRED: Any = object()
"""Sentinel default: the key must be present."""


def _type_name(value: object) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)


class Reader:
    """Collects located problems while values are read out of TOML tables.

    Every getter returns the value, or None after recording a problem (or when an optional
    key is absent and its default is None).
    """

    def __init__(self, file: str, lines: Mapping[Path, int]) -> None:
        self.file = file
        self.lines = dict(lines)
        self.problems: list[tuple[int, str]] = []

    # -- reporting ------------------------------------------------------------------
    def line(self, path: Path) -> int:
        return line_of(self.lines, path)

    def problem(self, path: Path, message: str, line: int | None = None) -> None:
        where = self.line(path) if line is None else line
        self.problems.append((where, f"{self.file}:{where}: {format_path(path)}: {message}"))

    def messages(self) -> list[str]:
        """Problems sorted by line (stable for equal lines)."""
        return [m for _, m in sorted(self.problems, key=lambda p: p[0])]

    @property
    def count(self) -> int:
        return len(self.problems)

    # -- structure ------------------------------------------------------------------
    def check_keys(self, table: Mapping[str, Any], path: Path, allowed: Iterable[str]) -> None:
        allowed = tuple(allowed)
        for key in table:
            if key not in allowed:
                self.problem(path + (key,), f"unknown key (allowed here: {', '.join(allowed)})")

    def _get(self, table: Mapping[str, Any], path: Path, key: str, default: Any) -> tuple[bool, Any]:
        if key in table:
            return True, table[key]
        if default is REQUIRED:
            self.problem(path + (key,), "missing (required)", line=self.line(path))
        return False, default

    def _number(self, value: Any, path: Path, *, integer: bool = False) -> float | int | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problem(path, f"expected {'an integer' if integer else 'a number'}, got {_type_name(value)}")
            return None
        if integer and not isinstance(value, int):
            self.problem(path, f"expected an integer, got {value!r}")
            return None
        if isinstance(value, float) and not math.isfinite(value):
            self.problem(path, f"must be finite, got {value!r}")
            return None
        return value

    def _bounded(self, value: float | None, path: Path, positive: bool, minimum: float | None,
                 maximum: float | None) -> float | None:
        if value is None:
            return None
        if positive and not value > 0:
            self.problem(path, f"must be > 0, got {value!r}")
            return None
        if minimum is not None and value < minimum:
            self.problem(path, f"must be >= {minimum}, got {value!r}")
            return None
        if maximum is not None and value > maximum:
            self.problem(path, f"must be <= {maximum}, got {value!r}")
            return None
        return value

    # -- scalars --------------------------------------------------------------------
    def number(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED, *,
               positive: bool = False, minimum: float | None = None,
               maximum: float | None = None) -> float | None:
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else default
        value = self._number(value, path + (key,))
        value = None if value is None else float(value)
        return self._bounded(value, path + (key,), positive, minimum, maximum)

    def integer(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED, *,
                minimum: int | None = None, maximum: int | None = None) -> int | None:
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else default
        value = self._number(value, path + (key,), integer=True)
        return self._bounded(value, path + (key,), False, minimum, maximum)  # type: ignore[return-value]

    def boolean(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED) -> bool | None:
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else default
        if not isinstance(value, bool):
            self.problem(path + (key,), f"expected true or false, got {_type_name(value)}")
            return None
        return value

    def string(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED, *,
               choices: Iterable[str] | None = None) -> str | None:
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else default
        if not isinstance(value, str):
            self.problem(path + (key,), f"expected a string, got {_type_name(value)}")
            return None
        if choices is not None:
            choices = tuple(choices)
            if value not in choices:
                self.problem(path + (key,), f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
                return None
        return value

    def table(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED) -> dict | None:
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else default
        if not isinstance(value, dict):
            self.problem(path + (key,), f"expected a table, got {_type_name(value)}")
            return None
        return value

    def tables(self, table: Mapping[str, Any], path: Path, key: str) -> list[dict]:
        """An optional array of tables (``[[key]]``); absent means empty."""
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            self.problem(path + (key,), f"expected an array of tables ([[{key}]]), got {_type_name(value)}")
            return []
        return value

    # -- arrays ---------------------------------------------------------------------
    def numbers(self, table: Mapping[str, Any], path: Path, key: str, default: Any = REQUIRED, *,
                length: int | None = None, min_length: int = 0,
                integer: bool = False) -> np.ndarray | None:
        """A flat array of numbers as ``(k,)`` float64 (int64 if ``integer``)."""
        present, value = self._get(table, path, key, default)
        if not present:
            return None if default is REQUIRED else (None if default is None else np.asarray(default))
        where = path + (key,)
        if not isinstance(value, list):
            self.problem(where, f"expected an array of numbers, got {_type_name(value)}")
            return None
        if length is not None and len(value) != length:
            self.problem(where, f"expected {length} numbers, got {len(value)}")
            return None
        if len(value) < min_length:
            self.problem(where, f"expected at least {min_length} numbers, got {len(value)}")
            return None
        out = [self._number(v, where + (i,), integer=integer) for i, v in enumerate(value)]
        if any(v is None for v in out):
            return None
        return np.asarray(out, dtype=np.int64 if integer else float)

    def points(self, table: Mapping[str, Any], path: Path, key: str, *, min_count: int) -> np.ndarray | None:
        """An array of ``[x, y]`` pairs as ``(k, 2)`` float64."""
        present, value = self._get(table, path, key, REQUIRED)
        if not present:
            return None
        where = path + (key,)
        if not isinstance(value, list):
            self.problem(where, f"expected an array of [x, y] points, got {_type_name(value)}")
            return None
        if len(value) < min_count:
            self.problem(where, f"expected at least {min_count} points, got {len(value)}")
            return None
        ok = True
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, list) or len(item) != 2:
                self.problem(where + (i,), f"expected a point [x, y], got {item!r}")
                ok = False
                continue
            xy = [self._number(v, where + (i, j)) for j, v in enumerate(item)]
            if any(v is None for v in xy):
                ok = False
                continue
            out.append(xy)
        return np.asarray(out, dtype=float) if ok else None
