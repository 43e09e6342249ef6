"""Planner plug-ins: finding the class a run names, and what it is given.

A plug-in is any class that meets :class:`planning.protocol.Planner`. A run names it by
``module:Class`` (``fleet run --planner my_package.explore:MyPlanner``) or by the name an
installed package registered in the entry-point group
:data:`fleet.config.PLANNER_ENTRY_POINT_GROUP` (``horizon_fleet.planners``), for instance in
its ``pyproject.toml``::

    [project.entry-points."horizon_fleet.planners"]
    my-planner = "my_package.explore:MyPlanner"

The class is built as ``cls(n_robots, setup, rng)`` with a :class:`PlannerSetup` -- what a
real fleet's planner would be told: the arena's bounds, the robots' footprint, the turn
mode, the step cap and the perception settings of the sensor -- and the run's planner
generator. It never sees the world's obstacles: like our own planners, it learns the world
from the scans it is asked to observe. Its decisions go through the same station, link,
vehicles, recording, summary and sweeps as ours; :class:`fleet.run.checked.CheckedPlanner`
turns a broken promise of the protocol into :class:`PlannerPluginError`, which ends the run
with a reason naming the plug-in.

Choices: a ``module:Class`` plug-in is imported as ``import module`` would be from the
current folder (the folder is put on ``sys.path`` if it is not there, as a console script
would otherwise not look there), so ``fleet run --planner my_planner:MyPlanner`` works next
to ``my_planner.py``. A name given both by the built-in planners and an entry point is the
built-in planner.
"""

from __future__ import annotations

import importlib
import inspect
import logging
import os
import sys
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import numpy as np

from fleet.config import PLANNER_ENTRY_POINT_GROUP, PluginRef

log = logging.getLogger(__name__)


class PlannerPluginError(RuntimeError):
    """A planner plug-in broke the :class:`planning.protocol.Planner` promise (it raised,
    returned something of the wrong type, or sent a robot outside the arena); the message
    names the plug-in and what it did."""


@dataclass(frozen=True)
class PlannerSetup:
    """What a planner plug-in is told about the fleet it plans for (no obstacles).

    Attributes
    ----------
    n_robots : int
        Robots ``0 .. n_robots - 1`` (MAVLink system ids ``1 .. n_robots``).
    bounds : (xmin, ymin, xmax, ymax) float, metres
        The arena; every target must lie inside it.
    footprint_radius_m : float
        Radius of the circle that holds a robot's body, metres (0 for the paper's point
        observer, ``--body point``).
    buffer_m : float
        ``lambda``, the clearance our planners keep from every seen boundary (a tank's
        footprint plus a margin, or the point observer's buffer), metres: what the run's
        judgement of the work left assumes, not a rule the run enforces.
    teammates_visible : bool
        Whether robots show in each other's scans (a tank's chassis does, a point does not;
        :mod:`planning.teammates` masks such returns).
    mode : planning.Mode
        Concurrent or sequential turns (see :mod:`planning.protocol`).
    step_cap : int
        Vantage points per robot after which the run stops it (the start counts as one).
    visibility : perception.VisibilityConfig
        The perception settings for this sensor (``perception.visibility(scan, visibility)``
        gives the same visibility function our planners use).
    """

    n_robots: int
    bounds: tuple[float, float, float, float]
    footprint_radius_m: float
    buffer_m: float
    teammates_visible: bool
    mode: Any
    step_cap: int
    visibility: Any


def _on_path_of_cwd() -> None:
    here = os.getcwd()
    if here not in sys.path and "" not in sys.path:
        sys.path.insert(0, here)


def installed_plugins() -> dict[str, str]:
    """``{name: "module:attr"}`` of the planner plug-ins installed packages registered."""
    return {ep.name: ep.value for ep in metadata.entry_points(group=PLANNER_ENTRY_POINT_GROUP)}


def _by_path(ref: PluginRef) -> Any:
    module_name, _, attr = ref.value.partition(":")
    _on_path_of_cwd()
    try:
        obj: Any = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            raise ValueError(f"planner {ref.value!r}: no module named {exc.name!r} "
                             f"(looked in the current folder and on sys.path)") from None
        raise ValueError(f"planner {ref.value!r}: importing {module_name} failed: "
                         f"{type(exc).__name__}: {exc}") from None
    except Exception as exc:  # the plug-in's own module is broken: say so, in one line
        raise ValueError(f"planner {ref.value!r}: importing {module_name} failed: "
                         f"{type(exc).__name__}: {exc}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"planner {ref.value!r}: {module_name} has no attribute "
                             f"{attr!r}") from None
    return obj


def _by_entry_point(ref: PluginRef) -> Any:
    found = [ep for ep in metadata.entry_points(group=PLANNER_ENTRY_POINT_GROUP)
             if ep.name == ref.value]
    if not found:
        names = ", ".join(sorted(installed_plugins())) or "none"
        raise ValueError(f"planner {ref.value!r}: no built-in planner or installed plug-in of "
                         f"that name (entry-point group {PLANNER_ENTRY_POINT_GROUP}: {names}); "
                         f"a class in a module is named module:Class")
    ep = found[0]
    try:
        return ep.load()
    except Exception as exc:
        raise ValueError(f"planner {ref.value!r}: loading its entry point {ep.value!r} "
                         f"failed: {type(exc).__name__}: {exc}") from None


#: What a class must offer to be a planner (:class:`planning.protocol.Planner`).
PROTOCOL_METHODS = ("observe", "next_targets", "remove_robot")
PROTOCOL_PROPERTIES = ("done", "explored_map", "steps")


def load_planner_class(ref: PluginRef) -> type:
    """The class ``ref`` names, checked to offer the :class:`planning.protocol.Planner`
    members (without building it).

    Raises
    ------
    ValueError
        One line naming the plug-in: no such module, attribute or entry point, an import
        that fails, or a class without the protocol's members.
    """
    cls = _by_path(ref) if ref.by_path else _by_entry_point(ref)
    if not isinstance(cls, type):
        raise ValueError(f"planner {ref.value!r} is a {type(cls).__name__}, not a class")
    missing = [m for m in PROTOCOL_METHODS if not callable(getattr(cls, m, None))]
    if missing:
        raise ValueError(f"planner {ref.value!r}: class {cls.__qualname__} does not meet "
                         f"planning.protocol.Planner: no {', '.join(missing)}")
    return cls


def _has_static(obj: Any, name: str) -> bool:
    try:
        inspect.getattr_static(obj, name)
    except AttributeError:
        return False
    return True


def build_plugin(ref: PluginRef, setup: PlannerSetup, rng: np.random.Generator) -> Any:
    """The plug-in ``ref`` names, built by :func:`build_checked`."""
    return build_checked(load_planner_class(ref), ref.value, setup, rng)


def build_checked(cls: type, name: str, setup: PlannerSetup, rng: np.random.Generator) -> Any:
    """``cls(setup.n_robots, setup, rng)`` wrapped in a
    :class:`fleet.run.checked.CheckedPlanner` that reports it as ``name``;
    :class:`PlannerPluginError` when the constructor raises or the planner lacks a member
    of the protocol."""
    from fleet.run.checked import CheckedPlanner

    try:
        inner = cls(setup.n_robots, setup, rng)
    except Exception as exc:
        raise PlannerPluginError(f"planner plug-in {name} raised while being built: "
                                 f"{type(exc).__name__}: {exc}") from exc
    # properties may be instance attributes too: looked up without being evaluated
    missing = [m for m in PROTOCOL_METHODS + PROTOCOL_PROPERTIES if not _has_static(inner, m)]
    if missing:
        raise PlannerPluginError(f"planner plug-in {name} does not meet "
                                 f"planning.protocol.Planner: no {', '.join(missing)}")
    log.info("planner plug-in %s: %s.%s", name, cls.__module__, cls.__qualname__)
    return CheckedPlanner(inner, name, setup)
