"""How the end of a run is described: why the planner stopped, in words."""

from __future__ import annotations

from typing import Any


def planner_end(planner: Any) -> dict[str, Any]:
    """``{"reason", "left_open", "work"}``: why ``planner`` is done, how many listed horizons
    it leaves unexplored, and the work its map still holds (``WorkLeft.as_dict`` and its
    one-line description), each None where the planner does not say."""
    judge = getattr(planner, "work_left", None)
    w = judge() if callable(judge) else None
    left = None if w is None else dict(w.as_dict(), text=w.describe())
    return {"reason": getattr(planner, "done_reason", None),
            "left_open": getattr(planner, "left_open", None), "work": left}


def describe_end(end: dict[str, Any]) -> str:
    """``end`` of :func:`planner_end` in words, e.g. ``unreachable: 1 frontier cluster(s),
    0.40 m of frontier, 1 unreachable: (1.20, 0.35) 0.40 m`` ("" when the planner does not
    say why)."""
    if end.get("reason") is None:
        return ""
    work = end.get("work") or {}
    text = work.get("text") if end["reason"] != "finished" else None
    return f"{end['reason']}: {text}" if text else str(end["reason"])


def done_text(planner: Any) -> str:
    """The text of the DONE event: ``planner done``, with :func:`describe_end` in brackets
    when the planner says why."""
    why = describe_end(planner_end(planner))
    return f"planner done ({why})" if why else "planner done"
