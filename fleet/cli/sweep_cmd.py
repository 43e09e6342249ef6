"""``fleet sweep``: run many seeded runs in parallel and merge their results."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "sweep", "Run many seeded runs in parallel and merge their results", 5)
