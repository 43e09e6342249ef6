"""One episode: an ordinary run of the testbed, paused at every decision for the agent.

The run (:func:`fleet.run.run`: scene, vehicles, simulated link, station, recording,
summary) is the same as ``fleet run``'s; only its planner is the environment's
:class:`~fleet.gym.commanded.CommandedPlanner`, which asks the agent instead of choosing. The
run loop calls the planner, so the run goes on a thread of its own and the two threads
take turns strictly: while the agent thinks, the run waits inside the planner's decision;
while the run goes on, :meth:`Episode.send` waits for the next decision or the end. Only one
of them runs at any time, so an episode is as deterministic as a run.

======================  =======================================================================
event                   meaning
======================  =======================================================================
``DECIDE``              every live robot has observed and waits for its next target
``ENDED``               the run is over; :attr:`Episode.result` says how it ended
======================  =======================================================================
"""

from __future__ import annotations

import logging
import queue
import threading
from enum import Enum
from typing import Any

from fleet.config import OutputConfig, RunConfig

log = logging.getLogger(__name__)


class Event(str, Enum):
    DECIDE = "decide"
    ENDED = "ended"


#: What the run thread receives instead of commands when the episode is stopped early.
STOP = object()


class Handoff:
    """Strict turn-taking between the agent's thread and the run's thread."""

    def __init__(self) -> None:
        self._to_run: queue.Queue = queue.Queue(maxsize=1)
        self._to_agent: queue.Queue = queue.Queue(maxsize=1)

    # the run's side --------------------------------------------------------------------
    def ask(self) -> Any:
        """Tell the agent a decision is due and wait for its commands (or :data:`STOP`)."""
        self._to_agent.put(Event.DECIDE)
        return self._to_run.get()

    def finish(self) -> None:
        self._to_agent.put(Event.ENDED)

    # the agent's side ------------------------------------------------------------------
    def wait(self) -> Event:
        return self._to_agent.get()

    def reply(self, commands: Any) -> Event:
        self._to_run.put(commands)
        return self._to_agent.get()


class Episode:
    """The run of ``config`` with ``make_planner`` as its planner factory, on its thread.

    Parameters
    ----------
    config : RunConfig
    output : OutputConfig
    make_planner : callable
        ``make_planner(handoff, config, world, n, footprint_radius_m, rng, visibility)``:
        the planner, which calls ``handoff.ask()`` when it must decide.

    Attributes
    ----------
    planner : CommandedPlanner or None
        Set once the run has built it.
    world : worlds.World or None
        The episode's world (for metrics and pictures only; the agent never sees it).
    result : fleet.run.RunResult or None
        Once the run has ended.
    """

    def __init__(self, config: RunConfig, output: OutputConfig, make_planner: Any) -> None:
        self.config = config
        self.output = output
        self._make = make_planner
        self._handoff = Handoff()
        self.planner: Any = None
        self.world: Any = None
        self.result: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._body, name="fleet-gym-run", daemon=True)
        self.over = False

    def _factory(self, config: RunConfig, world: Any, *args: Any) -> Any:
        self.world = world
        self.planner = self._make(self._handoff, config, world, *args)
        return self.planner

    def _body(self) -> None:
        from fleet.run import run

        try:
            self.result = run(self.config, self.output, planner_factory=self._factory)
        except BaseException as exc:  # handed to the agent's thread, which raises it
            self._error = exc
        finally:
            self._handoff.finish()

    def _after(self, event: Event) -> Event:
        if event is Event.ENDED:
            self._thread.join()
            self.over = True
            if self._error is not None:
                raise self._error
        return event

    def start(self) -> Event:
        """Start the run; returns at its first decision (or its end)."""
        self._thread.start()
        return self._after(self._handoff.wait())

    def send(self, commands: Any) -> Event:
        """Hand the agent's commands to the waiting planner; returns at the next event."""
        if self.over:
            raise RuntimeError("the episode is over: reset the environment")
        return self._after(self._handoff.reply(commands))

    def stop(self) -> None:
        """End a run that waits for a decision (its planner reports the reason it was
        given) and wait for its summary; nothing when it is over."""
        if self.over or not self._thread.is_alive():
            return
        event = self._handoff.reply(STOP)
        # a step cut short (Ctrl-C while the run went on) left its DECIDE unread: answer
        # the run's next question with STOP too
        while event is Event.DECIDE:
            event = self._handoff.reply(STOP)
        self._thread.join()
        self.over = True
