"""The resolved configuration of one run, and its TOML round trip.

A :class:`RunConfig` holds every input of ``fleet run``: the world, the fleet, the planner,
the sensor, the link faults, the caps and the seed. It validates itself on construction
(one clear :class:`ValueError` naming the field and the value), is written next to the
run's results as ``config.toml`` and read back by ``fleet run --config``, so that a run can
be repeated exactly (:mod:`fleet.config_toml`, whose functions this module re-exports).

Output options (where to write, recording, progress) live in :class:`OutputConfig`; they
never change the results and are not part of ``config.toml``'s ``[run]`` table.

Choices made here (and why):

- ``motion`` defaults to ``teleport``: the paper's simulations place the observer at each
  vantage point, and it keeps the default run to a few seconds; ``physics`` drives the tanks.
- ``lidar`` defaults to ``ideal`` (noise-free, full range) so that the default run shows the
  paper's step counts; ``rplidar`` adds the noise of a real sensor.
- ``max_steps`` caps the vantage steps of the busiest robot (the paper's random-walk
  experiment uses 400); ``max_sim_time_s`` caps simulated time.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any


class Mode(str, Enum):
    """How several robots take turns (paper, section 3.2)."""

    CONCURRENT = "concurrent"
    SEQUENTIAL = "sequential"


class Motion(str, Enum):
    """How a body reaches its commanded vantage point (``kinematic``: along its path at the
    tank's limits, no dynamics; large fleets)."""

    PHYSICS = "physics"
    TELEPORT = "teleport"
    KINEMATIC = "kinematic"


class Body(str, Enum):
    """What explores: the tank of reference [9] (a footprint that blocks its teammates'
    beams and keeps a buffer of its footprint radius plus a margin) or the paper's point
    observer (no footprint, a buffer ``lambda`` of :data:`POINT_BUFFER_UNITS` paper units;
    teleport motion)."""

    TANK = "tank"
    POINT = "point"


class Stop(str, Enum):
    """When horizon chasing ends (``planning.StopRule``): ``explored`` when nothing a robot
    can get to see is left on the planner's map (the default), ``horizons`` when its list of
    horizons is empty (Algorithm 1 as printed, for reproducing the paper's figures)."""

    EXPLORED = "explored"
    HORIZONS = "horizons"


class Perception(str, Enum):
    """The estimators the station's perception uses: ``paper`` (eq. 4 edges on the
    TV-denoised ranges, eq. 28 curvature on their ENO derivatives; the default) or
    ``robust`` (edges confirmed against the raw ranges and the noise, curvature by circle
    fits at the noise's scale: ``perception.VisibilityConfig.robust``)."""

    PAPER = "paper"
    ROBUST = "robust"


#: The point observer's buffer ``lambda`` in paper units (0.1 m at the library's 2 m per
#: unit): the paper leaves lambda open ("may depend on the observer's size"); this is a
#: twentieth of its [-1, 1]^2 domain, so that the gaps of the Fig. 5 worlds (0.175 units)
#: admit the observer with room to spare.
POINT_BUFFER_UNITS = 0.05


class SceneKind(str, Enum):
    """Which simulator holds the world: pybullet (``bullet``: dynamics, any motion) or the
    exact planar ray caster of ``worlds`` (``planar``: no dynamics, teleport or kinematic
    motion, no pybullet loaded)."""

    BULLET = "bullet"
    PLANAR = "planar"


class PlannerKind(str, Enum):
    """Which exploration strategy chooses the vantage points."""

    HORIZON = "horizon"
    FRONTIER = "frontier"
    RANDOM = "random"
    TARGET = "target"  # horizon chasing towards the world's target until it is seen (3.3.4)


#: The entry-point group in which an installed package registers planner plug-ins by name.
PLANNER_ENTRY_POINT_GROUP = "horizon_fleet.planners"


@dataclass(frozen=True)
class PluginRef:
    """A planner plug-in named by ``module:Class`` or by an entry-point name.

    Only the spelling is checked here; :mod:`fleet.run.plugins` loads the class when a run
    starts (an unknown module or name is then a one-line ``ValueError``). ``value`` is the
    text as given, like the ``value`` of :class:`PlannerKind`, so that summaries and
    ``config.toml`` name a plug-in as they name a built-in planner.

    Attributes
    ----------
    value : str
        ``"package.module:Class"`` (the class may be a dotted attribute path) or the name of
        an entry point of the group :data:`PLANNER_ENTRY_POINT_GROUP`.
    """

    value: str

    def __post_init__(self) -> None:
        text = self.value
        module, sep, attr = text.partition(":")
        dotted = all(part.isidentifier() for part in module.split("."))
        if sep:
            ok = dotted and bool(attr) and all(part.isidentifier() for part in attr.split("."))
        else:
            ok = bool(text) and all(c.isalnum() or c in "-_." for c in text) and text[0].isalnum()
        if not ok:
            raise ValueError(_PLANNER_CHOICES + f"; got {text!r}")

    @property
    def by_path(self) -> bool:
        """Named by ``module:Class`` (else by an entry-point name)."""
        return ":" in self.value

    def __str__(self) -> str:
        return self.value


_PLANNER_CHOICES = ("planner must be one of " + ", ".join(m.value for m in PlannerKind)
                    + ", a plug-in class as module:Class, or the name a package registered in "
                    f"the entry-point group {PLANNER_ENTRY_POINT_GROUP}")


def _planner_choice(value: Any) -> PlannerKind | PluginRef:
    if isinstance(value, (PlannerKind, PluginRef)):
        return value
    if not isinstance(value, str):
        raise ValueError(_PLANNER_CHOICES + f"; got {value!r}")
    try:
        return PlannerKind(value.lower())
    except ValueError:
        return PluginRef(value.strip())


class Policy(str, Enum):
    """Which horizon Algorithm 1 approaches next."""

    NEAREST = "nearest"
    RIGHTMOST = "rightmost"
    RANDOM = "random"
    MAX_CURVATURE = "max_curvature"


class LidarPreset(str, Enum):
    """Named sensor models (``sim.LidarConfig.preset``)."""

    IDEAL = "ideal"
    RPLIDAR = "rplidar"
    LIMITED = "limited"


def _choice(enum: type[Enum], name: str, value: Any) -> Enum:
    if isinstance(value, enum):
        return value
    try:
        return enum(str(value).lower())
    except ValueError:
        allowed = ", ".join(m.value for m in enum)  # type: ignore[attr-defined]
        raise ValueError(f"{name} must be one of {allowed}; got {value!r}") from None


def _number(name: str, value: Any, *, low: float, high: float = math.inf,
            low_open: bool = False, high_open: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if math.isnan(v):
        raise ValueError(f"{name} must be a number, got NaN")
    below = v <= low if low_open else v < low
    above = v >= high if high_open else v > high
    if below or above:
        lo = "(" if low_open else "["
        hi = ")" if high_open or math.isinf(high) else "]"
        raise ValueError(f"{name} must be in {lo}{low:g}, {high:g}{hi}, got {value!r}")
    return v


def _integer(name: str, value: Any, *, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if value < low or (high is not None and value > high):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be {bound}, got {value}")
    return int(value)


@dataclass(frozen=True)
class LinkFaults:
    """Faults of the simulated command link, applied to every vehicle's link.

    Attributes
    ----------
    loss : float
        Probability in [0, 1) that a packet is dropped.
    latency_s : float
        Fixed one-way delay, seconds (>= 0).
    jitter_s : float
        Width of the uniform extra delay ``[0, jitter_s]``, seconds (>= 0).
    corrupt : float
        Probability in [0, 1) that a packet has one byte flipped.
    bandwidth_bps : float or None
        Radio rate in baud, i.e. bits per second on the wire with 10 bits per byte
        (> 0); None for unlimited.
    """

    loss: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    corrupt: float = 0.0
    bandwidth_bps: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "loss", _number("loss", self.loss, low=0.0, high=1.0, high_open=True))
        object.__setattr__(self, "latency_s", _number("latency", self.latency_s, low=0.0, high=60.0))
        object.__setattr__(self, "jitter_s", _number("jitter", self.jitter_s, low=0.0, high=60.0))
        object.__setattr__(
            self, "corrupt", _number("corrupt", self.corrupt, low=0.0, high=1.0, high_open=True)
        )
        if self.bandwidth_bps is not None:
            object.__setattr__(
                self, "bandwidth_bps",
                _number("bandwidth", self.bandwidth_bps, low=0.0, low_open=True),
            )

    @property
    def perfect(self) -> bool:
        return (self.loss == 0 and self.latency_s == 0 and self.jitter_s == 0
                and self.corrupt == 0 and self.bandwidth_bps is None)


#: Most robots of a run: vehicles are MAVLink systems 1..254 (the station is 255).
MAX_ROBOTS = 254


@dataclass(frozen=True)
class RunConfig:
    """Every input of one run; equal configs give equal results.

    Attributes
    ----------
    world : str
        A library world name (``"fig7"``) or the path of a world file.
    robots : int or None
        Number of robots (1..254: MAVLink system ids 1..254, the station being 255); None
        means one per start pose in the world. A world holds only so many
        (:func:`fleet.run.placement.capacity`): a run asking for more is refused.
    seed : int
        Root seed (>= 0) of the run's random generator.
    mode, motion, policy, lidar
        See the enums of this module.
    planner : PlannerKind or PluginRef
        A built-in planner, or a plug-in (any class that meets ``planning.Planner``) given
        as ``"module:Class"`` or as an entry-point name; a string is read as either.
    link : LinkFaults
        Faults of the simulated link.
    max_steps : int
        Cap on the vantage steps of any one robot (>= 1).
    max_sim_time_s : float
        Cap on simulated time, seconds (> 0).
    gui : bool
        Open the pybullet GUI (results do not depend on it).
    scene : SceneKind or None
        The simulator: ``bullet`` (pybullet) or ``planar`` (the exact 2-D caster: teleport
        or kinematic motion, no GUI). None (default): ``planar`` for teleport or kinematic
        motion without the GUI (exact scans at a small part of the cost), else ``bullet``
        (:attr:`resolved_scene`).
    body : Body
        ``tank`` (default) or ``point`` (the paper's observer; teleport motion only).
    stop : Stop
        When the horizon planner ends (``explored`` by default, or ``horizons``).
    perception : Perception
        The station's estimators (``paper`` by default, or ``robust``).
    signing_key : str or None
        Path of a 32-byte MAVLink 2 signing key shared by the station and the vehicles;
        None for an unsigned link. The file must not be readable by group or others.
    origin : (lat_deg, lon_deg, alt_m) or None
        Where the world's (0, 0) is on the Earth, for the vehicles' HOME_POSITION; None:
        the world file's ``origin``, else :data:`worlds.DEFAULT_ORIGIN`. Changes no result.
    """

    world: str = "fig7"
    robots: int | None = None
    seed: int = 0
    mode: Mode = Mode.CONCURRENT
    motion: Motion = Motion.TELEPORT
    planner: PlannerKind | PluginRef = PlannerKind.HORIZON
    policy: Policy = Policy.NEAREST
    lidar: LidarPreset = LidarPreset.IDEAL
    link: LinkFaults = field(default_factory=LinkFaults)
    max_steps: int = 100
    max_sim_time_s: float = 900.0
    gui: bool = False
    signing_key: str | None = None
    scene: SceneKind | None = None
    body: Body = Body.TANK
    stop: Stop = Stop.EXPLORED
    perception: Perception = Perception.PAPER
    origin: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.world, (str, os.PathLike)) or not str(self.world).strip():
            raise ValueError(f"world must be a library name or a file path, got {self.world!r}")
        object.__setattr__(self, "world", str(self.world))
        if self.robots is not None:
            _integer("robots", self.robots, low=1, high=MAX_ROBOTS)
        _integer("seed", self.seed, low=0, high=2**63 - 1)
        for name, enum in (("mode", Mode), ("motion", Motion), ("policy", Policy),
                           ("lidar", LidarPreset), ("body", Body), ("stop", Stop),
                           ("perception", Perception)):
            object.__setattr__(self, name, _choice(enum, name, getattr(self, name)))
        object.__setattr__(self, "planner", _planner_choice(self.planner))
        if self.scene is not None:
            object.__setattr__(self, "scene", _choice(SceneKind, "scene", self.scene))
        if isinstance(self.link, dict):
            object.__setattr__(self, "link", LinkFaults(**self.link))
        if not isinstance(self.link, LinkFaults):
            raise ValueError(f"link must be LinkFaults, got {type(self.link).__name__}")
        _integer("max_steps", self.max_steps, low=1, high=100_000)
        object.__setattr__(
            self, "max_sim_time_s",
            _number("max_sim_time", self.max_sim_time_s, low=0.0, high=1e7, low_open=True),
        )
        if not isinstance(self.gui, bool):
            raise ValueError(f"gui must be true or false, got {self.gui!r}")
        if self.scene is SceneKind.PLANAR and self.motion is Motion.PHYSICS:
            raise ValueError("scene planar has no dynamics: it runs motion teleport or kinematic, "
                             "not physics (use scene bullet)")
        if self.scene is SceneKind.PLANAR and self.gui:
            raise ValueError("scene planar has no pybullet window: gui needs scene bullet")
        if self.body is Body.POINT and self.motion is not Motion.TELEPORT:
            raise ValueError(f"body point is the paper's observer, placed at its vantage points: "
                             f"it runs motion teleport only, not {self.motion.value} (use body tank)")
        if self.signing_key is not None:
            if not isinstance(self.signing_key, (str, os.PathLike)) or not str(self.signing_key):
                raise ValueError(f"signing_key must be a file path, got {self.signing_key!r}")
            object.__setattr__(self, "signing_key", str(self.signing_key))
        if self.origin is not None:
            from worlds.model import origin_problem

            problem = origin_problem(self.origin)
            if problem:
                raise ValueError(f"origin {problem}")
            object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    def replace(self, **changes: Any) -> RunConfig:
        return dataclasses.replace(self, **changes)

    @property
    def resolved_scene(self) -> SceneKind:
        """:attr:`scene`, or the default it stands for when None."""
        if self.scene is not None:
            return self.scene
        if self.motion is not Motion.PHYSICS and not self.gui:
            return SceneKind.PLANAR
        return SceneKind.BULLET


#: Where ``fleet sweep`` runs execute: local worker processes or Ray tasks (fleet.sweep).
SWEEP_BACKENDS = ("local", "ray")

#: URL schemes a rerun viewer listens on (``--connect``).
VIEWER_URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")


@dataclass(frozen=True)
class OutputConfig:
    """Where a run writes and what it shows; never an input to results.

    Attributes
    ----------
    out_dir : Path
        Parent folder of run folders (default ``logs``).
    run_id : str or None
        Name of the run folder; None for ``<world>-s<seed>-<yyyymmdd-hhmmss>``.
    record : Path or None
        Recording file; None for ``<run folder>/recording.rrd``.
    no_record : bool
        Write no recording.
    spawn : bool
        Also stream to a freshly spawned rerun viewer.
    connect : str or None
        Also stream to a running viewer at this URL.
    lidar_decimation : int
        Log every k-th lidar hit (>= 1).
    progress : bool or None
        Progress on stderr (a bar on a terminal, plain lines in a pipe); False: none
        (``--quiet``).
    """

    out_dir: Path = Path("logs")
    run_id: str | None = None
    record: Path | None = None
    no_record: bool = False
    spawn: bool = False
    connect: str | None = None
    lidar_decimation: int = 1
    progress: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "out_dir", Path(self.out_dir))
        if self.record is not None:
            object.__setattr__(self, "record", Path(self.record))
        if self.run_id is not None:
            rid = str(self.run_id)
            bad = [c for c in rid if not (c.isalnum() or c in "-_.")]
            if not rid or bad or rid.startswith("."):
                raise ValueError(
                    f"run-id must be letters, digits, '-', '_' or '.', not starting with '.'; "
                    f"got {rid!r}"
                )
        _integer("lidar-decimation", self.lidar_decimation, low=1, high=10_000)
        if self.connect is not None and not str(self.connect).startswith(VIEWER_URL_SCHEMES):
            raise ValueError(
                f"--connect must be a rerun viewer URL starting with "
                f"{', '.join(VIEWER_URL_SCHEMES)}, e.g. rerun+http://127.0.0.1:9876/proxy; "
                f"got {self.connect!r}")
        if self.record is not None and self.record.is_dir():
            raise ValueError(f"--record {self.record}: is a folder; give the .rrd file to write")
        if self.no_record and self.record is not None:
            raise ValueError("--record and --no-record contradict each other")


# The TOML round trip lives in its own module; its names are part of this one's API.
from fleet.config_toml import config_from_toml, config_to_toml, load_config  # noqa: E402
