"""``config.toml``: a :class:`fleet.config.RunConfig` written as ``[run]`` and
``[run.link]`` tables and read back, every problem a :class:`ValueError` naming the file
and the key. Re-exported by :mod:`fleet.config`.
"""

from __future__ import annotations

import math
import os
import tomllib
from enum import Enum
from pathlib import Path
from typing import Any

from fleet.config import LinkFaults, PluginRef, RunConfig

_RUN_KEYS = ("world", "robots", "seed", "mode", "motion", "planner", "policy", "lidar",
             "max_steps", "max_sim_time_s", "gui", "signing_key", "scene", "body", "stop",
             "origin", "perception")
_LINK_KEYS = ("loss", "latency_s", "jitter_s", "corrupt", "bandwidth_bps")


def _toml_value(value: Any) -> str:
    if isinstance(value, (Enum, PluginRef)):
        value = value.value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    if isinstance(value, tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")


def config_to_toml(config: RunConfig, *, comment: str = "") -> str:
    """The ``config.toml`` text of a run: ``[run]`` and ``[run.link]`` tables.

    ``None`` values (robots from the world, unlimited bandwidth) are left out, which
    TOML reads back as their defaults.
    """
    lines = []
    if comment:
        lines += [f"# {line}" for line in comment.splitlines()]
    lines.append("[run]")
    for key in _RUN_KEYS:
        value = getattr(config, key)
        if value is not None:
            lines.append(f"{key} = {_toml_value(value)}")
    lines.append("")
    lines.append("[run.link]")
    for key in _LINK_KEYS:
        value = getattr(config.link, key)
        if value is not None:
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def config_from_toml(text: str, *, source: str = "<config>") -> RunConfig:
    """Parse ``config.toml`` text back into a :class:`RunConfig`.

    Raises
    ------
    ValueError
        Naming the file and the key for malformed TOML, unknown keys or bad values.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: not valid TOML: {exc}") from None
    run = data.get("run")
    if not isinstance(run, dict):
        raise ValueError(f"{source}: missing [run] table")
    unknown = sorted(set(data) - {"run"})
    if unknown:
        raise ValueError(f"{source}: unknown table [{unknown[0]}]")
    run = dict(run)
    link = run.pop("link", {})
    if not isinstance(link, dict):
        raise ValueError(f"{source}: run.link must be a table")
    for key in run:
        if key not in _RUN_KEYS:
            raise ValueError(f"{source}: run.{key}: unknown key")
    for key in link:
        if key not in _LINK_KEYS:
            raise ValueError(f"{source}: run.link.{key}: unknown key")
    try:
        faults = LinkFaults(**link)
    except ValueError as exc:
        raise ValueError(f"{source}: run.link: {exc}") from None
    try:
        return RunConfig(link=faults, **run)
    except ValueError as exc:
        raise ValueError(f"{source}: run: {exc}") from None


def load_config(path: str | os.PathLike) -> RunConfig:
    """Read a ``config.toml`` written by :func:`config_to_toml`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"cannot read config {p}: {exc.strerror}") from None
    return config_from_toml(text, source=str(p))
