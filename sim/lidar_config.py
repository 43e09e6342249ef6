"""Planar 360-degree range sensor settings and the named presets."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from sim._checks import non_negative, positive, positive_int, probability


@dataclass(frozen=True)
class LidarConfig:
    """A planar spinning range sensor.

    The measured range of a beam whose true range is ``r`` is

    .. math:: \\tilde r = q \\,\\mathrm{round}\\big((r + (\\sigma_0 + \\sigma_1 r)\\,\\varepsilon) / q\\big),
              \\qquad \\varepsilon \\sim N(0, 1),

    reported as ``inf`` (no return) when the beam drops out (probability ``dropout``), hits
    nothing within ``max_range_m``, or when ``r`` or ``\\tilde r`` falls outside
    ``[min_range_m, max_range_m]``. Each beam is cast along its nominal direction plus a
    Gaussian angular jitter (truncated at 4 sigma) but reported at its nominal angle, as a
    real spinning sensor does with encoder error.

    Attributes
    ----------
    n_beams : int
        Beams per revolution, evenly spaced from -pi (default 720).
    rate_hz : float
        Scans per second (default 10).
    min_range_m, max_range_m : float
        Range window, metres.
    sigma_m : float
        Absolute range noise standard deviation, metres.
    sigma_rel : float
        Range noise standard deviation per metre of range (dimensionless).
    dropout : float
        Probability that a beam returns nothing.
    quantum_m : float
        Range quantisation step, metres (0 = none).
    jitter_rad : float
        Standard deviation of the beam direction error, radians (truncated at 4 sigma).
    height_m : float
        Height of the scan plane above the ground, metres. The default cuts through the
        tank chassis, so robots occlude each other's beams.
    mount_x_m : float
        Forward offset of the sensor from the body centre, metres (body +x).
    """

    n_beams: int = 720
    rate_hz: float = 10.0
    min_range_m: float = 0.15
    max_range_m: float = 12.0
    sigma_m: float = 0.0
    sigma_rel: float = 0.0
    dropout: float = 0.0
    quantum_m: float = 0.0
    jitter_rad: float = 0.0
    height_m: float = 0.10
    mount_x_m: float = 0.0

    def __post_init__(self) -> None:
        positive_int("LidarConfig", "n_beams", self.n_beams)
        positive("LidarConfig", "rate_hz", self.rate_hz)
        non_negative("LidarConfig", "min_range_m", self.min_range_m)
        positive("LidarConfig", "max_range_m", self.max_range_m)
        if self.min_range_m >= self.max_range_m:
            raise ValueError(
                f"LidarConfig.min_range_m {self.min_range_m} must be below max_range_m {self.max_range_m}"
            )
        for name in ("sigma_m", "sigma_rel", "quantum_m", "jitter_rad"):
            non_negative("LidarConfig", name, getattr(self, name))
        probability("LidarConfig", "dropout", self.dropout)
        positive("LidarConfig", "height_m", self.height_m)
        if not math.isfinite(self.mount_x_m):
            raise ValueError(f"LidarConfig.mount_x_m must be finite, got {self.mount_x_m!r}")

    @property
    def period_s(self) -> float:
        """Time between scans, seconds."""
        return 1.0 / self.rate_hz

    @property
    def beam_spacing_rad(self) -> float:
        return 2.0 * math.pi / self.n_beams

    @property
    def noisy(self) -> bool:
        return self.sigma_m > 0 or self.sigma_rel > 0

    def sigma_at(self, range_m: float) -> float:
        """Range noise standard deviation at ``range_m`` metres."""
        return self.sigma_m + self.sigma_rel * range_m

    @classmethod
    def preset(cls, name: str, **overrides: object) -> LidarConfig:
        """A named sensor: ``"ideal"``, ``"rplidar"`` or ``"limited"``.

        ``ideal``
            720 beams, 0-12 m, no noise, no dropout: the paper's exact visibility samples.
        ``rplidar``
            Modelled on a common low-cost 2-D spinning lidar (RPLIDAR A1 class: 360 samples
            per turn, 0.15-12 m, about 1 % range error, 10 Hz here): sigma = 2 mm + 1 % of
            range, 1 mm quantisation, 1 % dropout, 0.1 degree jitter.
        ``limited``
            The "limited sensor data" of the reference tank testbed: 60 beams, 0.1-3 m,
            sigma = 1 cm + 2 % of range, 1 cm quantisation, 5 % dropout, 0.5 degree jitter.

        Keyword overrides replace fields of the preset.
        """
        try:
            base = _PRESETS[name]
        except KeyError:
            raise ValueError(f"unknown lidar preset {name!r}; known: {sorted(_PRESETS)}") from None
        return replace(base, **overrides) if overrides else base


_PRESETS: dict[str, LidarConfig] = {
    "ideal": LidarConfig(n_beams=720, min_range_m=0.0, max_range_m=12.0),
    "rplidar": LidarConfig(
        n_beams=360, rate_hz=10.0, min_range_m=0.15, max_range_m=12.0, sigma_m=0.002,
        sigma_rel=0.01, dropout=0.01, quantum_m=0.001, jitter_rad=math.radians(0.1),
    ),
    "limited": LidarConfig(
        n_beams=60, rate_hz=10.0, min_range_m=0.1, max_range_m=3.0, sigma_m=0.01,
        sigma_rel=0.02, dropout=0.05, quantum_m=0.01, jitter_rad=math.radians(0.5),
    ),
}
