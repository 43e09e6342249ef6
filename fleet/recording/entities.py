"""Every entity path a run recording uses, in one place.

Paths are relative to the recording root (rerun shows them with a leading ``/``). Robot
ids are the planner's robot indices (``0 <= robot < n_robots``).

=====================================  ===============================  ======================
entity path                            archetype                        timelines
=====================================  ===============================  ======================
``/``                                  ViewCoordinates RIGHT_HAND_Z_UP  static
``world/domain``                       LineStrips3D (arena rectangle)   static
``world/obstacles``                    LineStrips3D (outlines, z = 0)   static
``world/starts``                       Points3D (start positions)       static
``world/target``                       Points3D (if the world has one)  static
``robots/<id>/base``                   Transform3D (pose)               sim_time (+ step)
``robots/<id>/base/body``              Boxes3D (body box, body frame)   static
``robots/<id>/trail``                  LineStrips3D (driven path)       sim_time
``robots/<id>/lidar/raw``              Points3D (hits, range colours)   sim_time
``robots/<id>/lidar/denoised``         Points3D (TV-denoised rho)       sim_time, step
``robots/<id>/target``                 Points3D (commanded target)      sim_time, step
``robots/<id>/path``                   LineStrips3D (planned waypoints) sim_time, step
``perception/<id>/polygon``            LineStrips3D (visible region)    sim_time, step
``perception/<id>/horizons``           Points3D (near points; colour:   sim_time, step
                                       explored / unexplored; label:
                                       curvature)
``perception/<id>/horizons/rays``      LineStrips3D (near -> far)       sim_time, step
``perception/<id>/edge``               Arrows3D (chosen edge + kind)    sim_time, step
``perception/<id>/rho``                Transform3D (y flipped: rho up)  static
``perception/<id>/rho/raw``            Points2D (theta, rho)            sim_time, step
``perception/<id>/rho/tv``             LineStrips2D (theta, rho_tv)     sim_time, step
``perception/<id>/rho/eno``            LineStrips2D (theta, ENO rho)    sim_time, step
``perception/<id>/rho/horizons``       Points2D (theta, rho; labels)    sim_time, step
``map/grid``                           GridMap (free/occupied/unknown)  sim_time, step
``metrics/<name>``                     Scalars                          sim_time
``metrics/<name>/<id>``                Scalars (per-robot metrics)      sim_time
``link/<id>/loss``                     Scalars (fraction lost)          sim_time
``link/<id>/latency_ms``               Scalars (one-way latency, ms)    sim_time
``events``                             TextLog (decisions, retries,     sim_time (+ step)
                                       failsafes, lost robots)
``about``                              TextDocument (how to read the    static
                                       recording)
=====================================  ===============================  ======================

Besides what the run logs under ``metrics/`` (``steps/<id>``, ``explored_fraction``, the
final figures), the recorder itself writes ``metrics/path_length/<id>`` (metres driven,
from the poses it is given, every ``trail_period_s`` and on close) and
``metrics/open_horizons/<id>`` (horizons of the latest vantage step not yet explored).

The ``rho`` plots are 2-D: x is the bin angle ``theta`` (radians, world frame), y the range
in metres; rerun's 2-D views draw y downwards, so ``perception/<id>/rho`` carries a
transform that flips y and the plots read as the paper's, rho up (hover shows the logged
values). Everything else is 3-D in the ENU world
frame, metres, with the ground at ``z = 0``.
"""

from __future__ import annotations

import re

ROOT = "/"

WORLD = "world"
WORLD_DOMAIN = "world/domain"
WORLD_OBSTACLES = "world/obstacles"
WORLD_STARTS = "world/starts"
WORLD_TARGET = "world/target"

ROBOTS = "robots"
PERCEPTION = "perception"
MAP = "map"
MAP_GRID = "map/grid"
METRICS = "metrics"
LINK = "link"
EVENTS = "events"
ABOUT = "about"

#: Metric names by unit, for the layout's plots (any other name is drawn too).
FRACTION_METRICS = ("explored_fraction", "boundary_coverage", "coverage")
STEP_METRICS = ("steps", "steps_total")
HORIZON_METRICS = ("open_horizons",)
COUNT_METRICS = STEP_METRICS + HORIZON_METRICS
DISTANCE_METRICS = ("path_length", "planned_length")

#: Timeline names.
SIM_TIME = "sim_time"
STEP = "step"


def _rid(robot: int) -> str:
    if isinstance(robot, bool) or int(robot) != robot or robot < 0:
        raise ValueError(f"robot id must be an integer >= 0, got {robot!r}")
    return str(int(robot))


def robot_root(robot: int) -> str:
    return f"{ROBOTS}/{_rid(robot)}"


def robot_base(robot: int) -> str:
    return f"{robot_root(robot)}/base"


def robot_body(robot: int) -> str:
    return f"{robot_base(robot)}/body"


def robot_trail(robot: int) -> str:
    return f"{robot_root(robot)}/trail"


def robot_lidar_raw(robot: int) -> str:
    return f"{robot_root(robot)}/lidar/raw"


def robot_lidar_denoised(robot: int) -> str:
    return f"{robot_root(robot)}/lidar/denoised"


def robot_target(robot: int) -> str:
    return f"{robot_root(robot)}/target"


def robot_path(robot: int) -> str:
    return f"{robot_root(robot)}/path"


def perception_root(robot: int) -> str:
    return f"{PERCEPTION}/{_rid(robot)}"


def perception_polygon(robot: int) -> str:
    return f"{perception_root(robot)}/polygon"


def perception_horizons(robot: int) -> str:
    return f"{perception_root(robot)}/horizons"


def perception_horizon_rays(robot: int) -> str:
    return f"{perception_root(robot)}/horizons/rays"


def perception_edge(robot: int) -> str:
    return f"{perception_root(robot)}/edge"


def perception_rho_root(robot: int) -> str:
    return f"{perception_root(robot)}/rho"


def perception_rho(robot: int, curve: str) -> str:
    """``curve`` is one of ``raw``, ``tv``, ``eno``, ``horizons``."""
    if curve not in RHO_CURVES:
        raise ValueError(f"rho curve must be one of {RHO_CURVES}, got {curve!r}")
    return f"{perception_rho_root(robot)}/{curve}"


RHO_CURVES = ("raw", "tv", "eno", "horizons")


def metric(name: str, robot: int | None = None) -> str:
    """``metrics/<name>`` or, per robot, ``metrics/<name>/<id>``."""
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise ValueError(f"metric name must be letters, digits, '_' or '-', got {name!r}")
    return f"{METRICS}/{name}" if robot is None else f"{METRICS}/{name}/{_rid(robot)}"


def link_loss(robot: int) -> str:
    return f"{LINK}/{_rid(robot)}/loss"


def link_latency(robot: int) -> str:
    return f"{LINK}/{_rid(robot)}/latency_ms"


def robot_paths(robot: int) -> tuple[str, ...]:
    """The per-robot paths a run with vantage steps always writes (for checks)."""
    return (
        robot_base(robot), robot_body(robot), robot_trail(robot), robot_lidar_raw(robot),
        robot_lidar_denoised(robot), perception_polygon(robot), perception_horizons(robot),
        perception_rho(robot, "raw"), perception_rho(robot, "tv"), perception_rho(robot, "eno"),
    )


def static_paths() -> tuple[str, ...]:
    """The static paths every recording of a world has."""
    return (ROOT, WORLD_DOMAIN, WORLD_OBSTACLES, WORLD_STARTS)


_ID = r"\d+"
_NAME = r"[A-Za-z0-9_-]+"
#: Regular expressions of every documented path (leading ``/``), in table order.
DOCUMENTED = (
    r"/",
    r"/world/(domain|obstacles|starts|target)",
    rf"/robots/{_ID}/(base|base/body|trail|lidar/raw|lidar/denoised|target|path)",
    rf"/perception/{_ID}/(polygon|horizons|horizons/rays|edge|rho|rho/(raw|tv|eno|horizons))",
    r"/map/grid",
    rf"/metrics/{_NAME}(/{_ID})?",
    rf"/link/{_ID}/(loss|latency_ms)",
    r"/events",
    r"/about",
)


def is_documented(path: str) -> bool:
    """Whether an entity path (with or without the leading ``/``) is one of the table's."""
    p = path if path.startswith("/") else "/" + path
    return any(re.fullmatch(rx, p) for rx in DOCUMENTED)
