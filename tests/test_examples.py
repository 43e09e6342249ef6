"""examples/compare_agents.py: our planners and random actions through the environment.

The script is a measurement, and its table is what it is; this test checks that it runs
every agent on the same episode and that the planners we trust end by themselves with the
boundary seen. It does not rank the agents: on ``fig6`` a random agent can be lucky (seed
0: returns 5.69 horizon, 6.42 frontier, 4.52 random targets; seed 1: 5.69, 6.42, 5.89, two
random targets that happened to see everything). The README gives the ranking measured on
five generated Fig. 5 worlds.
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


def test_compare_agents_runs_every_agent_and_the_trusted_planners_finish():
    compare = _load("compare_agents")
    rows = compare.run(seeds=[0], world="fig6", max_steps=8)
    by = {r["agent"]: r for r in rows}
    assert list(by) == list(compare.AGENTS)
    assert all(math.isfinite(r["return"]) and 1 <= r["steps"] <= 7 for r in rows)
    for trusted in ("horizon", "frontier"):
        assert by[trusted]["end"] == "finished" and by[trusted]["coverage"] > 0.99
        assert by[trusted]["return"] > 0 and by[trusted]["path_m"] > 0
    assert by["random-action"]["path_m"] > by["frontier"]["path_m"]
    text = compare.table(rows)
    assert all(agent in text for agent in compare.AGENTS) and "mean return" in text
