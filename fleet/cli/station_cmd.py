"""``fleet station``: run the ground station and planner against external vehicles."""

from __future__ import annotations

import argparse

from fleet.cli._pending import add_pending


def add_parser(sub: argparse._SubParsersAction) -> None:
    add_pending(sub, "station", "Run the ground station and planner against external vehicles", 6)
