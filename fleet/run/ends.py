"""How a run ended: the values of ``summary.json``'s ``ended``.

A run that its planner ended says why, in the planner's words with underscores
(:data:`planning.fleet_base.END_REASONS`): ``finished`` (nothing is left on the map that a
robot could get to see), ``unreachable`` (work is left that no robot's body can get to see:
the summary's ``planner_end.work`` says how much and where), ``step_cap``, ``no_robots``,
``horizon_list_empty`` (Algorithm 1 as printed stopped with reachable work left),
``no_move_to_reachable_work``, ``target_visible`` (target finding). The run itself may end
``time_cap``, ``interrupted`` or ``failed: <reason>``; a sweep marks a run whose worker
died ``lost: <reason>``.
"""

from __future__ import annotations

TIME_CAP = "time_cap"
STEP_CAP = "step_cap"
INTERRUPTED = "interrupted"
FAILED = "failed: "


def from_planner(reason: str | None) -> str:
    """The ``ended`` of a run its planner ended with ``done_reason`` ``reason``."""
    return "finished" if reason is None else str(reason).replace(" ", "_")


def is_ok(ended: str) -> bool:
    """Whether the run went to its end (the planner's or a cap), not failed, interrupted
    or lost."""
    e = str(ended)
    return bool(e) and e != INTERRUPTED and not e.startswith(FAILED) and not e.startswith("lost: ")
