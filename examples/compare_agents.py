"""Our planners and a random-action agent through the Gymnasium environment, side by side.

Each agent explores the same episodes (same seeds: the same generated Fig. 5 worlds, or
the same world file with the same run seeds); the table gives each episode's return
(newly seen boundary minus the path cost, metres), its steps, the path driven, the
ground-truth boundary coverage at the end and how it ended. The planners we trust should
earn the highest returns: that checks the environment's reward against them.

    python examples/compare_agents.py                    # 5 generated worlds
    python examples/compare_agents.py --world fig7 --seeds 0 1 2
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

import fleet.gym

#: The agents compared: our three planners (through ``fleet.gym.PlannerAgent``) and
#: uniformly random targets.
AGENTS = ("horizon", "frontier", "random", "random-action")


def episode(env: Any, agent: str, seed: int) -> dict[str, Any]:
    """One episode of ``agent`` from ``env.reset(seed=seed)``; its row of the table."""
    env.reset(seed=seed)
    planner = None
    if agent != "random-action":
        planner = fleet.gym.PlannerAgent(env, agent)
        planner.reset()
    env.action_space.seed(seed)
    total, path, steps = 0.0, 0.0, 0
    while True:
        action = planner.act() if planner is not None else env.action_space.sample()
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        path += info["path_length_m"]
        steps += 1
        if terminated or truncated:
            break
    return {"agent": agent, "seed": seed, "return": total, "steps": steps, "path_m": path,
            "coverage": info["boundary_coverage"],
            "end": info["end_reason"] if terminated else "truncated"}


def run(seeds: Sequence[int] = range(5), world: str | None = None, max_steps: int = 40,
        agents: Sequence[str] = AGENTS) -> list[dict[str, Any]]:
    """Every agent on every seed; the rows, agent by agent."""
    env = gymnasium.make(fleet.gym.ENV_ID, world=world, max_steps=max_steps)
    try:
        return [episode(env, agent, seed) for agent in agents for seed in seeds]
    finally:
        env.close()


def table(rows: list[dict[str, Any]]) -> str:
    """The rows, then each agent's mean return and coverage, as text."""
    lines = [f"{'agent':<14}{'seed':>5}{'return':>9}{'steps':>7}{'path m':>8}{'coverage':>10}  end"]
    for r in rows:
        lines.append(f"{r['agent']:<14}{r['seed']:>5}{r['return']:>9.2f}{r['steps']:>7}"
                     f"{r['path_m']:>8.2f}{r['coverage']:>10.1%}  {r['end']}")
    lines.append("")
    lines.append(f"{'agent':<14}{'mean return':>12}{'mean coverage':>15}")
    for agent in dict.fromkeys(r["agent"] for r in rows):
        mine = [r for r in rows if r["agent"] == agent]
        lines.append(f"{agent:<14}{np.mean([r['return'] for r in mine]):>12.2f}"
                     f"{np.mean([r['coverage'] for r in mine]):>15.1%}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=list(range(5)))
    p.add_argument("--world", default=None, help="a library world or file (default: generated)")
    p.add_argument("--max-steps", type=int, default=40)
    args = p.parse_args(argv)
    print(table(run(args.seeds, args.world, args.max_steps)))


if __name__ == "__main__":
    main()
