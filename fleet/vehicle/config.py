"""A vehicle's start-up settings and its parameters (names, ranges)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from fleet.mavlink_profile import SUPPORTED_MODES, RoverMode
from fleet.signing import SigningConfig
from worlds.model import DEFAULT_ORIGIN, origin_problem


@dataclass(frozen=True)
class Param:
    name: str
    lo: float
    hi: float
    read_only: bool = False


PARAMS: tuple[Param, ...] = (
    Param("WP_SPEED", 0.01, 5.0),
    Param("WP_RADIUS", 0.01, 10.0),
    Param("FS_GCS_TIMEOUT", 0.1, 120.0),
    Param("FS_GCS_ENABLE", 0.0, 1.0),
    Param("LDR_RATE_HZ", 0.1, 50.0),
    Param("SR0_POSITION", 0.1, 50.0),
    Param("SYSID_MYGCS", 1.0, 255.0),
    Param("SYSID_THISMAV", 1.0, 254.0, read_only=True),
)


@dataclass(frozen=True)
class VehicleConfig:
    """Start-up settings of a vehicle (the writable ones become parameters).

    Attributes
    ----------
    arena : (xmin, ymin, xmax, ymax)
        ENU rectangle, metres; targets outside it are refused.
    speed_mps, arrival_radius_m, failsafe_timeout_s, failsafe_enabled,
    scan_rate_hz, position_rate_hz, gcs_sysid
        Initial values of WP_SPEED, WP_RADIUS, FS_GCS_TIMEOUT, FS_GCS_ENABLE, LDR_RATE_HZ,
        SR0_POSITION and SYSID_MYGCS (see the module docstring).
    origin_lat_deg, origin_lon_deg, origin_alt_m : float
        Geodetic position of the local origin, reported in HOME_POSITION (default
        :data:`worlds.DEFAULT_ORIGIN`).
    signing : SigningConfig or None
        MAVLink 2 signing: sign telemetry, drop unsigned / forged / replayed packets.
    initial_mode : RoverMode
        Mode at boot (HOLD: the body stays put until a station takes over).
    """

    arena: tuple[float, float, float, float] = (-1e3, -1e3, 1e3, 1e3)
    speed_mps: float = 0.5
    arrival_radius_m: float = 0.1
    failsafe_timeout_s: float = 5.0
    failsafe_enabled: bool = True
    scan_rate_hz: float = 2.0
    position_rate_hz: float = 10.0
    gcs_sysid: int = 255
    origin_lat_deg: float = DEFAULT_ORIGIN[0]
    origin_lon_deg: float = DEFAULT_ORIGIN[1]
    origin_alt_m: float = DEFAULT_ORIGIN[2]
    signing: SigningConfig | None = None
    initial_mode: RoverMode = RoverMode.HOLD

    def __post_init__(self) -> None:
        xmin, ymin, xmax, ymax = (float(v) for v in self.arena)
        if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax)) or xmin >= xmax or ymin >= ymax:
            raise ValueError(f"VehicleConfig.arena must be finite (xmin, ymin, xmax, ymax) with min < max, got {self.arena}")
        for name, p in (("speed_mps", "WP_SPEED"), ("arrival_radius_m", "WP_RADIUS"),
                        ("failsafe_timeout_s", "FS_GCS_TIMEOUT"), ("scan_rate_hz", "LDR_RATE_HZ"),
                        ("position_rate_hz", "SR0_POSITION"), ("gcs_sysid", "SYSID_MYGCS")):
            spec = next(q for q in PARAMS if q.name == p)
            value = getattr(self, name)
            if not (spec.lo <= value <= spec.hi):
                raise ValueError(f"VehicleConfig.{name} must be in [{spec.lo}, {spec.hi}], got {value!r}")
        problem = origin_problem((self.origin_lat_deg, self.origin_lon_deg, self.origin_alt_m))
        if problem:
            raise ValueError(f"VehicleConfig origin {problem}")
        if RoverMode(self.initial_mode) not in SUPPORTED_MODES:
            raise ValueError(f"VehicleConfig.initial_mode must be one of {sorted(m.name for m in SUPPORTED_MODES)}")

    def params(self, sysid: int) -> dict[str, float]:
        return {
            "WP_SPEED": self.speed_mps,
            "WP_RADIUS": self.arrival_radius_m,
            "FS_GCS_TIMEOUT": self.failsafe_timeout_s,
            "FS_GCS_ENABLE": 1.0 if self.failsafe_enabled else 0.0,
            "LDR_RATE_HZ": self.scan_rate_hz,
            "SR0_POSITION": self.position_rate_hz,
            "SYSID_MYGCS": float(self.gcs_sysid),
            "SYSID_THISMAV": float(sysid),
        }
