"""What every experiment shares: its context, how its runs fan out, how a run ended.

Runs fan out through the sweep backends (:mod:`fleet.sweep`, :mod:`fleet.sweep_ray`):
an experiment hands :meth:`Context.fan_out` a batch of configurations with distinct seeds,
the backend runs them (local worker processes or Ray tasks) into
``<folder>/runs/<batch>/s<seed>/`` and the summaries are read back from there. Where the
seed cannot change a run (ideal sensor, perfect link, the horizon planner, teleport
motion: nothing random is drawn), cases of one batch get consecutive seeds so that they
fan out together; where it can, the seed is part of the design and is reported.

How a run ended (:func:`end_class`) is read from the run's own summary fields, never
guessed: ``ended`` and the planner's ``planner_end`` reason (the table's ``stop_reason``).
A run *explored* its world only when it ended ``finished``.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fleet.config import RunConfig, config_to_toml

log = logging.getLogger(__name__)

#: The end classes reports split runs by, in display order.
END_CLASSES = ("finished", "unreachable", "work left", "step cap", "time cap", "failed", "other")

#: Ends of a planner that stopped with reachable work left: Algorithm 1 as printed
#: (its horizon list empty) and a fleet that found no move to the work.
_WORK_LEFT = ("horizon_list_empty", "horizon list empty", "no_move_to_reachable_work",
              "no move to reachable work")


def end_class(row: dict[str, Any]) -> str:
    """How a run ended, as one of :data:`END_CLASSES`, from its table row (or summary).

    ``ended`` says it (:mod:`fleet.run.ends`): ``finished`` (nothing reachable left to
    see), ``unreachable`` (work left that no robot's body can get to see), a planner that
    stopped with reachable work left (``work left``), ``step_cap``, ``time_cap``,
    ``failed: ...`` or ``lost: ...``; anything else (``target_visible``, ``no_robots``,
    ``interrupted``) is ``other``. A run of an older version says ``completed`` and leaves
    the reason to its planner (``stop_reason``, or ``planner_end.reason`` in a summary):
    ``finished``, or ``nothing reachable`` (counted as ``unreachable``).
    """
    ended = str(row.get("ended") or "")
    reason = row.get("stop_reason")
    if reason is None and isinstance(row.get("planner_end"), dict):
        reason = row["planner_end"].get("reason")
    if ended == "completed":
        ended = {"finished": "finished", "nothing reachable": "unreachable"}.get(str(reason), "")
    if ended in ("finished", "unreachable"):
        return ended
    if ended in _WORK_LEFT:
        return "work left"
    if ended in ("step_cap", "step cap"):
        return "step cap"
    if ended in ("time_cap", "time cap"):
        return "time cap"
    if ended.startswith("failed") or ended.startswith("lost"):
        return "failed"
    return "other"


def explored(row: dict[str, Any]) -> bool:
    """Whether the run counts as having explored its world: it ended ``finished``."""
    return end_class(row) == "finished"


@dataclass
class Outcome:
    """One run of a batch: its config, its table row and its summary (None when the run
    left none, e.g. it failed before starting)."""

    config: RunConfig
    row: dict[str, Any]
    summary: dict[str, Any] | None

    @property
    def end(self) -> str:
        return end_class(self.summary if self.summary is not None else self.row)

    @property
    def coverage(self) -> float | None:
        return self.row.get("boundary_coverage")

    def coverage_text(self) -> str:
        """``boundary coverage 0.932``, with ``of the 0.945 its body can see`` when the
        body could not see all of it (:mod:`fleet.reachable`); empty without a coverage."""
        cov, reach = self.coverage, self.row.get("reachable_coverage")
        if cov is None:
            return ""
        more = f" of the {reach:.3f} its body can see" if reach is not None and reach < 0.9995 else ""
        return f"boundary coverage {cov:.3f}{more}"


@dataclass
class Context:
    """What an experiment may use.

    Attributes
    ----------
    out_dir : Path
        The experiment's own folder; figures and ``report.json`` go here.
    runs : int
        ``--runs``: the scale of the statistical experiments (the paper: 1000).
    seed : int
        First seed.
    backend : object
        An entered sweep backend (``run(texts, runs_dir, record, emit)``).
    record : bool
        Record every run (large; off by default).
    options : dict
        Experiment-specific options from the command line (e.g. ``walk_cap``).
    on_run : callable or None
        Called with each finished run's row (progress display).
    """

    out_dir: Path
    runs: int = 20
    seed: int = 0
    backend: Any = None
    record: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    on_run: Callable[[dict[str, Any]], None] | None = None
    runs_done: int = 0

    def fan_out(self, batch: str, configs: Sequence[RunConfig]) -> list[Outcome]:
        """Run ``configs`` (distinct seeds) through the backend into ``runs/<batch>/``;
        outcomes in the order given."""
        from fleet.run.runner import pin_world_file, resolve_world

        seeds = [c.seed for c in configs]
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"batch {batch!r}: seeds must be distinct, got {seeds}")
        runs_dir = self.out_dir / "runs" / batch
        runs_dir.mkdir(parents=True, exist_ok=True)
        worlds_seen: dict[str, Any] = {}
        texts = {}
        for c in configs:
            # only a file world is pinned (to its absolute path); a library or generated
            # world is left to the workers, which build it anyway: built here too, 1000
            # Fig. 5 worlds kept both workers waiting 21 s before each batch
            if Path(c.world).exists():
                if c.world not in worlds_seen:
                    worlds_seen[c.world] = resolve_world(c.world)
                c = pin_world_file(c, worlds_seen[c.world])
            texts[c.seed] = config_to_toml(c)
        rows: dict[int, dict[str, Any]] = {}

        def emit(seed: int, row: dict[str, Any]) -> None:
            rows[seed] = row
            self.runs_done += 1
            if self.on_run is not None:
                self.on_run(row)

        t0 = time.monotonic()
        self.backend.run(texts, runs_dir, self.record, emit)
        log.info("batch %s: %d runs in %.1f s", batch, len(configs), time.monotonic() - t0)
        out = []
        for c in configs:
            row = rows.get(c.seed) or {"seed": c.seed, "run_id": f"s{c.seed}", "ended": "interrupted"}
            out.append(Outcome(c, row, read_summary(runs_dir / str(row.get("run_id", f"s{c.seed}")))))
        return out

    def fan_out_one(self, batch: str, config: RunConfig) -> Outcome:
        return self.fan_out(batch, [config])[0]


def paper_run(**fields: Any) -> RunConfig:
    """A run in the paper's own setting: teleport motion, the ideal sensor, a perfect link
    (the defaults), and the paper's point observer with its buffer wherever the run
    configuration offers a choice of body (``body = "point"``; the tank of ref. [9]
    otherwise). ``fields`` are those of :class:`fleet.config.RunConfig`."""
    import dataclasses

    if "body" in {f.name for f in dataclasses.fields(RunConfig)}:
        fields.setdefault("body", "point")
    return RunConfig(**fields)


def world_of(config: RunConfig) -> Any:
    """The world a run of ``config`` explored, as its runner built it: the named world,
    a generated Fig. 5 world enlarged for the run's body where its gaps do not admit it
    (:func:`fleet.run.bodies.fit_world`). Ground truth and figures must use this one."""
    from fleet.run import resolve_world
    from fleet.run.bodies import body_plan, fit_world

    world = resolve_world(config.world)
    return fit_world(world, body_plan(config, world))


def read_summary(run_dir: Path) -> dict[str, Any] | None:
    try:
        return json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


@dataclass(frozen=True)
class Cost:
    """An experiment's measured wall time: ``fixed_s`` plus ``per_run_s`` for each of
    ``runs(N)`` runs (or cases) at ``--runs N``, spread over ``--jobs`` when they are fleet
    runs (``parallel``), in this process otherwise."""

    fixed_s: float
    per_run_s: float = 0.0
    runs: Callable[[int], int] = lambda n: 0
    parallel: bool = True

    def seconds(self, n: int, jobs: int = 1) -> float:
        return self.fixed_s + self.per_run_s * self.runs(n) / (max(1, jobs) if self.parallel else 1)


@dataclass(frozen=True)
class Experiment:
    """One entry of ``fleet reproduce``.

    Attributes
    ----------
    name, title : str
    target : str
        ``"module:function"`` of the experiment, a ``(Context, **kwargs) -> dict`` giving
        the report (``claims``, ``figures``, ``details``, optional ``tables``); imported when
        the experiment runs, so that listing experiments costs no heavy import.
    cost : Cost
        For the time estimate of ``--help``.
    explores : bool
        Its numbers come from exploration runs, so they move when the planner changes.
    kwargs : dict
        Passed to the function.
    count : callable
        ``N -> `` how many fleet runs it makes at ``--runs N`` (for the progress bar).
    """

    name: str
    title: str
    target: str
    cost: Cost
    explores: bool = False
    kwargs: dict[str, Any] = field(default_factory=dict)
    count: Callable[[int], int] = lambda n: 0

    def func(self, ctx: Context) -> dict[str, Any]:
        import importlib

        module, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module), attr)(ctx, **self.kwargs)


def scaled(divisor: int, least: int, most: int | None = None) -> Callable[[int], int]:
    """``N -> clamp(ceil(N / divisor), least, most)``: runs of an experiment at ``--runs N``."""

    def count(n: int) -> int:
        k = max(least, -(-n // divisor))
        return min(k, most) if most is not None else k

    return count
