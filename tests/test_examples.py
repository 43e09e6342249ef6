"""examples/compare_agents.py: our planners and random actions through the environment.

On ``fig6``, seed 0, the planners we trust end by themselves with most of the boundary
seen, drive less and earn more of the environment's reward than random targets on the same
episode (returns 5.90 horizon, 7.25 frontier, 4.46 random actions; seed 1, not run here to
save time, orders them the same way: 5.90, 7.25, 5.84). This is a check of ``fig6`` only:
on generated Fig. 5 worlds at 40 steps the random-action agent's mean return comes close
to theirs (see the README).
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_compare_agents_ranks_the_trusted_planners_above_random_actions_on_fig6():
    compare = _load("compare_agents")
    rows = compare.run(seeds=[0], world="fig6", max_steps=8)
    assert [r["agent"] for r in rows] == list(compare.AGENTS)
    assert all(math.isfinite(r["return"]) and 1 <= r["steps"] <= 7 for r in rows)

    def mean(agent, key="return"):
        return float(np.mean([r[key] for r in rows if r["agent"] == agent]))

    for trusted in ("horizon", "frontier"):
        mine = [r for r in rows if r["agent"] == trusted]
        assert all(r["end"] == "finished" and r["coverage"] > 0.9 for r in mine)
        assert mean(trusted) > mean("random-action")
        assert mean(trusted, "path_m") < mean("random-action", "path_m")
    text = compare.table(rows)
    assert all(agent in text for agent in compare.AGENTS) and "mean return" in text
