"""``fleet view``: open a saved recording in the rerun viewer."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "view", "Open a saved recording in the rerun viewer", 7)
