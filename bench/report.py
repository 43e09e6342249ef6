"""Printing of a benchmark's result: one ``key value`` line per figure, then the whole
result as one JSON object on the last line (the line tools read)."""

from __future__ import annotations

import json
from typing import Any


def print_report(result: dict[str, Any]) -> None:
    """Print ``result`` as aligned ``key value`` lines, then as JSON on the last line."""
    width = max((len(k) for k in result), default=0) + 1
    for key, value in result.items():
        print(f"{key:{width}s} {value}")
    print(json.dumps(result))
