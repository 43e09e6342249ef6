"""examples/compare_agents.py: our planners and random actions through the environment.

The planners we trust must earn more of the environment's reward than random targets on
the same episodes, and end by themselves with most of the boundary seen.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_compare_agents_ranks_the_trusted_planners_above_random_actions():
    compare = _load("compare_agents")
    rows = compare.run(seeds=[0], world="fig6", max_steps=8)
    by = {r["agent"]: r for r in rows}
    assert list(by) == list(compare.AGENTS)
    assert all(math.isfinite(r["return"]) and 1 <= r["steps"] <= 7 for r in rows)
    for trusted in ("horizon", "frontier"):
        assert by[trusted]["end"] == "finished" and by[trusted]["coverage"] > 0.9
        assert by[trusted]["return"] > by["random-action"]["return"] + 0.5
    text = compare.table(rows)
    assert all(agent in text for agent in compare.AGENTS) and "mean return" in text
