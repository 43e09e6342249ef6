"""``fleet replay``: rebuild a run from a MAVLink telemetry log."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "replay", "Rebuild a run from a MAVLink telemetry log", 7)
