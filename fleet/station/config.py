"""The station's settings."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fleet.mavlink_profile import STATION_SYSID
from fleet.signing import SigningConfig

@dataclass(frozen=True)
class StationConfig:
    """Settings of the station (times are sim seconds).

    Attributes
    ----------
    n_robots : int or None
        Robots expected (system ids 1..n). Planning starts when all have been heard, or
        ``discovery_timeout_s`` after the first was heard, with those heard (the others are
        declared lost). ``None``: whoever is heard within ``discovery_timeout_s`` of the
        first. (Timed from the first vehicle, not from the station's start, so that a
        station may be started long before its vehicles.)
    command_timeout_s, command_tries : float, int
        Resend a command after this long without answer, up to this many sends in all.
    lost_timeout_s : float
        Heartbeat silence after which a robot is lost. A lost robot whose heartbeat comes
        back rejoins (see :mod:`fleet.station`).
    no_robots_timeout_s : float
        How long every robot may be lost at once before the station gives up (``done``,
        the planner's reason ``no robots``): robots that come back within it rejoin.
    arrival_tolerance_m, waypoint_tolerance_m : float
        Distance to the final target / an intermediate waypoint that counts as reached.
    rest_speed_mps, rest_omega_radps : float
        Below both the robot is at rest.
    stall_timeout_s : float
        At rest short of the target this long: treated as arrived where it stands.
    follow_waypoints : bool
        Send the decision's waypoints one by one (else only its target).
    observe_together : bool
        Hand the accepted scans to ``planner.observe`` only once no live robot is on its
        way or waiting for its scan, all at once in robot order. Both turn modes of the
        planning package decide only then anyway (concurrent: when every robot has
        observed; sequential: when nobody is on the way), so no decision comes later; what
        this fixes is the *order* of the observations, which the planner's horizon book
        depends on: it no longer follows which robot's scan happened to arrive first.
        ``False``: each scan as soon as it is accepted, for planners that dispatch robots
        one at a time as they come in.
    wait_for_teammates : bool
        When a robot comes to rest, the scans of the others not yet handed to the planner
        are set aside: each of them waits for a scan taken no earlier than its first pose
        received after that, so that no observation shows a teammate half way through its
        move (a chassis where it will not stay) and the fleet's observations of a round
        see the same world however the link delayed each robot's commands. A choice:
        "after" is judged by receipt at the station, never by comparing two vehicles'
        clocks, which need not agree; a pose received after the arrival was sent after it
        when both robots' links have the same latency (jitter can blur it).
    scan_request_s : float
        While a robot at rest waits for a complete scan, ask it this often
        (``MAV_CMD_REQUEST_MESSAGE`` for ``OBSTACLE_DISTANCE``) to send its newest scan
        again, so that messages lost on the way are filled in.

    With the defaults (1 Hz heartbeat, the vehicles' 5 s failsafe) a vehicle goes to HOLD
    after five station heartbeats lost in a row; the station puts it back in GUIDED and
    resends its target. Against vehicles set to a short ``FS_GCS_TIMEOUT`` (Rover's older
    1.5 s) one lost heartbeat does it, and a faster ``heartbeat_rate_hz`` saves those stops.
    signing : SigningConfig or None
    """

    n_robots: int | None = None
    sysid: int = STATION_SYSID
    heartbeat_rate_hz: float = 1.0
    command_timeout_s: float = 1.5
    command_tries: int = 5
    lost_timeout_s: float = 5.0
    discovery_timeout_s: float = 5.0
    no_robots_timeout_s: float = 60.0
    arrival_tolerance_m: float = 0.15
    waypoint_tolerance_m: float = 0.3
    rest_speed_mps: float = 0.03
    rest_omega_radps: float = 0.05
    stall_timeout_s: float = 4.0
    follow_waypoints: bool = True
    observe_together: bool = True
    wait_for_teammates: bool = True
    scan_request_s: float = 1.0
    signing: SigningConfig | None = None

    def __post_init__(self) -> None:
        if self.n_robots is not None and not 1 <= self.n_robots <= 254:
            raise ValueError(f"StationConfig.n_robots must be in 1..254 or None, got {self.n_robots}")
        if not 1 <= self.sysid <= 255:
            raise ValueError(f"StationConfig.sysid must be in 1..255, got {self.sysid}")
        if self.command_tries < 1:
            raise ValueError(f"StationConfig.command_tries must be >= 1, got {self.command_tries}")
        for name in ("heartbeat_rate_hz", "command_timeout_s", "lost_timeout_s", "arrival_tolerance_m",
                     "waypoint_tolerance_m", "rest_speed_mps", "rest_omega_radps", "stall_timeout_s",
                     "scan_request_s", "no_robots_timeout_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"StationConfig.{name} must be finite and > 0, got {value!r}")
        if not self.discovery_timeout_s >= 0:
            raise ValueError(f"StationConfig.discovery_timeout_s must be >= 0, got {self.discovery_timeout_s}")
