"""Geometry, mass and drive limits of a tracked differential-drive robot."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim._checks import non_negative, positive, positive_int


@dataclass(frozen=True)
class TankConfig:
    """A small tracked lab robot (defaults: 0.30 m x 0.25 m, 2.5 kg, 0.5 m/s).

    The body is a chassis box riding on one or more driven wheels per side (the track)
    and two low-friction spherical casters on the centre line, front and rear: it drives
    straight, turns in place about its centre, and cannot tip forward or backward.

    Attributes
    ----------
    length_m, width_m, height_m : float
        Chassis box (footprint ``length_m`` along +x body, ``width_m`` along +y body).
    ground_clearance_m : float
        Height of the chassis bottom above the ground, metres.
    mass_kg : float
        Total mass (chassis plus wheels), kg.
    track_width_m : float
        Lateral distance between the left and right track centres, metres.
    wheel_radius_m : float
        Drive wheel radius, metres.
    wheels_per_side : int
        Driven wheels per track, spread over ``wheelbase_m`` (1 = at the centre).
    wheelbase_m : float
        Longitudinal spread of the driven wheels of one track, metres (unused if 1).
    max_track_speed_mps : float
        Largest track surface speed, m/s; commands are clipped to it.
    motor_force_n : float
        Largest tractive force of one track, newtons (shared by its wheels).
    wheel_friction : float
        Coulomb friction coefficient of the drive wheels.
    caster_friction : float
        Friction of the casters and chassis (low, so the casters slide freely).
    """

    length_m: float = 0.30
    width_m: float = 0.25
    height_m: float = 0.12
    ground_clearance_m: float = 0.02
    mass_kg: float = 2.5
    track_width_m: float = 0.18
    wheel_radius_m: float = 0.035
    wheels_per_side: int = 1
    wheelbase_m: float = 0.16
    max_track_speed_mps: float = 0.5
    motor_force_n: float = 12.0
    wheel_friction: float = 1.0
    caster_friction: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length_m", "width_m", "height_m", "mass_kg", "track_width_m",
                     "wheel_radius_m", "max_track_speed_mps", "motor_force_n"):
            positive("TankConfig", name, getattr(self, name))
        for name in ("ground_clearance_m", "wheelbase_m", "wheel_friction", "caster_friction"):
            non_negative("TankConfig", name, getattr(self, name))
        positive_int("TankConfig", "wheels_per_side", self.wheels_per_side)
        if self.track_width_m / 2 + self.wheel_radius_m > self.width_m / 2 + 1e-9:
            raise ValueError(
                f"TankConfig: wheels stick out of the footprint: track_width_m/2 + wheel_radius_m"
                f" = {self.track_width_m / 2 + self.wheel_radius_m:.4f} m > width_m/2 = {self.width_m / 2:.4f} m"
            )
        if self.wheels_per_side > 1 and self.wheelbase_m / 2 + self.wheel_radius_m > self.length_m / 2:
            raise ValueError(
                f"TankConfig: wheelbase_m {self.wheelbase_m} with wheel_radius_m {self.wheel_radius_m}"
                f" does not fit in length_m {self.length_m}"
            )
        if self.ground_clearance_m >= 2 * self.wheel_radius_m:
            raise ValueError(
                f"TankConfig.ground_clearance_m {self.ground_clearance_m} must be below the wheel top"
                f" (2 * wheel_radius_m = {2 * self.wheel_radius_m})"
            )
        if self.caster_radius_m <= 0:
            raise ValueError(
                f"TankConfig.ground_clearance_m {self.ground_clearance_m} leaves no room for the casters"
            )

    @property
    def footprint_radius_m(self) -> float:
        """Radius of the circle about the body centre that holds the footprint, metres."""
        return math.hypot(self.length_m / 2, self.width_m / 2)

    @property
    def max_turn_rate_radps(self) -> float:
        """Largest yaw rate turning in place, rad/s: both tracks at top speed, opposite ways
        (``2 max_track_speed_mps / track_width_m``)."""
        return 2.0 * self.max_track_speed_mps / self.track_width_m

    @property
    def caster_radius_m(self) -> float:
        """Caster sphere radius: the casters hang from the chassis bottom to the ground."""
        return min(self.ground_clearance_m + 0.25 * self.height_m, self.length_m / 4) / 2

    @property
    def body_z_m(self) -> float:
        """Height of the chassis centre (the base frame origin) at rest on flat ground."""
        return self.ground_clearance_m + self.height_m / 2
