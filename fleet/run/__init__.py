"""One run of the fleet: ``run(config) -> RunResult``, headless and callable from tests.

The run machinery (pybullet, numba kernels, rerun) loads on first use of :func:`run`,
:class:`RunResult` or :func:`resolve_world`, so that importing a light part of the package
(``fleet.run.ids``, ``fleet.run.outputs``) stays quick.
"""

from __future__ import annotations

from fleet._lazy import lazy_names
from fleet.config import LinkFaults, OutputConfig, RunConfig
from fleet.run.outputs import WALL_CLOCK_KEYS, strip_wall_clock

_LAZY = {"RunResult": "fleet.run.runner", "resolve_world": "fleet.run.runner",
         "run": "fleet.run.runner"}

__all__ = ["LinkFaults", "OutputConfig", "RunConfig", "RunResult", "WALL_CLOCK_KEYS",
           "resolve_world", "run", "strip_wall_clock"]


__getattr__, __dir__ = lazy_names("fleet.run", _LAZY, globals())
