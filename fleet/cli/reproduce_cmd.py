"""``fleet reproduce``: reproduce the paper's experiments."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "reproduce", "Reproduce the paper's experiments", 5)
