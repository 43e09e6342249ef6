"""One run of the fleet: ``run(config) -> RunResult``, headless and callable from tests."""

from fleet.config import LinkFaults, OutputConfig, RunConfig
from fleet.run.outputs import WALL_CLOCK_KEYS, strip_wall_clock
from fleet.run.runner import RunResult, resolve_world, run

__all__ = ["LinkFaults", "OutputConfig", "RunConfig", "RunResult", "WALL_CLOCK_KEYS",
           "resolve_world", "run", "strip_wall_clock"]
