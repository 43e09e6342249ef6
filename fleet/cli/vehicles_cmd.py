"""``fleet vehicles``: serve simulated robots behind real MAVLink endpoints."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "vehicles", "Serve simulated robots behind real MAVLink endpoints", 6)
