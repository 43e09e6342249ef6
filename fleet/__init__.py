"""The top of the testbed: vehicles, station, links, run loop, recording, CLI.

This is the only package that imports :mod:`pymavlink` and :mod:`rerun`.

The public Python API is :mod:`fleet.api` (``from fleet import api``; ``docs/API.md``):
its names are also available here, loaded on first use so that ``import fleet`` stays
light, except ``run`` and ``sweep``: ``fleet.run`` and ``fleet.sweep`` are modules of the
testbed (importing them sets these names), so use ``api.run`` and ``api.sweep``.
"""

from __future__ import annotations

from fleet._lazy import lazy_names

_API = {name: "fleet.api" for name in (
    "PLANNER_ENTRY_POINT_GROUP", "Body", "LidarPreset", "LinkFaults", "Mode", "Motion",
    "Perception", "PlannerKind", "PlannerPluginError", "PlannerSetup", "Planner", "PluginRef",
    "Policy",
    "Result", "RunConfig", "SceneKind", "Stop", "load_config", "load_result", "open_world",
    "resume_sweep", "world_names")}

__all__ = ["api", *_API]

__getattr__, __dir__ = lazy_names("fleet", _API, globals())
