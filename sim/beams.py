"""The beams of several lidars as one flat batch: per-beam parameters, geometry, noise.

A :class:`BeamPlan` lays the beams of a list of lidars end to end (lidar 0's beams, then
lidar 1's ...) with every sensor and hull parameter repeated per beam, so that one scan of
the whole fleet is a handful of numpy calls over ``(N,)`` arrays rather than dozens per
lidar. The noise model is the one documented in :class:`sim.lidar_config.LidarConfig`.

Random draws of one scan, in this order: one standard normal per beam of every lidar with
angular jitter, one per beam of every lidar with range noise (each in lidar order), then,
lidar by lidar, the gaps between the dropped beams of every lidar with dropout (one
standard exponential per dropped beam and one past the last beam: see
:func:`sim.beam_kernels.draw_scan_noise`). They are all drawn at once, before the ray test
(:meth:`BeamPlan.draw`, one compiled call), into scratch arrays of the plan.

Angular jitter is a Gaussian truncated at :data:`JITTER_CLIP` standard deviations. Each beam
starts at a *safe* hull exit precomputed for its nominal angle by its lidar
(:attr:`sim.lidar.Lidar.start_m`, with :func:`safe_exit`): the largest distance to the own
chassis boundary over every direction the jitter can reach (a corner, when one lies in that
interval), plus :data:`HULL_MARGIN_M`; on a point body, at the sensor itself. So no beam
ever starts inside its own robot, and no per-scan hull computation is needed. The plan is
the same in both scenes (:mod:`sim.scene_base`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from sim.beam_kernels import JITTER_CLIP, draw_scan_noise, measured_ranges, ray_segments
from perception.scan import wrap_angle

if TYPE_CHECKING:
    from sim.lidar import Lidar

__all__ = ["HULL_MARGIN_M", "JITTER_CLIP", "BeamPlan", "hull_exit", "safe_exit"]

#: Beams start this far outside the own hull, metres, so they never hit their own body.
HULL_MARGIN_M = 1e-3


def hull_exit(angles: np.ndarray, half_length: np.ndarray | float, half_width: np.ndarray | float,
              mount_x: np.ndarray | float) -> np.ndarray:
    """Distance (m) from a sensor at body ``(mount_x, 0)`` to its chassis rectangle boundary.

    Parameters
    ----------
    angles : (n,) float64, sensor-frame radians
    half_length, half_width, mount_x : float or (n,) float64, metres
    """
    c = np.cos(angles)
    s = np.abs(np.sin(angles))
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = (np.copysign(half_length, c) - mount_x) / c
        ty = half_width / s
    tx = np.where(c == 0, np.inf, tx)
    return np.minimum(tx, ty)


def safe_exit(angles: np.ndarray, half_length: float, half_width: float, mount_x: float, reach: float) -> np.ndarray:
    """Largest hull exit over ``[angle - reach, angle + reach]`` for each angle (metres)."""
    best = np.maximum.reduce([hull_exit(angles + d, half_length, half_width, mount_x) for d in (-reach, 0.0, reach)])
    if reach <= 0:
        return best
    for cx, cy in ((half_length - mount_x, half_width), (half_length - mount_x, -half_width),
                   (-half_length - mount_x, half_width), (-half_length - mount_x, -half_width)):
        corner = math.atan2(cy, cx)
        gap = np.abs(wrap_angle(angles - corner))
        best = np.where(gap <= reach, np.maximum(best, math.hypot(cx, cy)), best)
    return best


class BeamPlan:
    """The beams of a list of lidars end to end: geometry per beam (arrays ``(N,)``), the
    sensors' parameters per lidar (arrays ``(k,)``), SI units."""

    def __init__(self, lidars: Sequence[Lidar]) -> None:
        self.lidars = tuple(lidars)
        cfgs = [lid.config for lid in lidars]
        #: Beams ``offsets[j]:offsets[j + 1]`` are lidar ``j``'s.
        self.offsets = np.concatenate(([0], np.cumsum([c.n_beams for c in cfgs])))
        self.n = int(self.offsets[-1])
        #: ``(start, stop)`` beam indices of each lidar.
        self.bounds = tuple(zip(self.offsets[:-1].tolist(), self.offsets[1:].tolist()))

        def per_lidar(values: list[float]) -> np.ndarray:
            return np.asarray(values, dtype=float)

        self.angles = np.concatenate([lid.angles for lid in lidars])
        self.cos0 = np.cos(self.angles)
        self.sin0 = np.sin(self.angles)
        #: Start distance of each beam from its sensor, metres (:attr:`sim.lidar.Lidar.start_m`).
        self.start = np.concatenate([lid.start_m for lid in lidars])
        self.jitter = per_lidar([c.jitter_rad for c in cfgs])
        self.sigma_m = per_lidar([c.sigma_m for c in cfgs])
        self.sigma_rel = per_lidar([c.sigma_rel for c in cfgs])
        self.quantum = per_lidar([c.quantum_m for c in cfgs])
        self.min_range = per_lidar([c.min_range_m for c in cfgs])
        self.max_range = per_lidar([c.max_range_m for c in cfgs])
        self.dropout = per_lidar([c.dropout for c in cfgs])
        self.height = per_lidar([c.height_m for c in cfgs])
        self.jittered = self.jitter > 0
        self.noisy = (self.sigma_m > 0) | (self.sigma_rel > 0)
        self._random = bool(np.any(self.jittered | self.noisy | (self.dropout > 0)))
        self._unjittered = np.zeros(len(self.lidars), dtype=bool)
        # The random numbers of one scan (:meth:`draw`); the beams of a lidar without
        # jitter, noise or dropout keep these values for good.
        self._eps_jitter = np.zeros(self.n)
        self._eps_noise = np.zeros(self.n)
        self._dropped = np.zeros(self.n, dtype=bool)
        # Scratch of :meth:`rays` and :meth:`ranges`, reused scan after scan: fresh
        # arrays of this size (at 8 x 1080 beams, 200 kB for the two (N, 3) ones, 70 kB
        # for the others) come from new pages, and the page faults of the two large ones
        # cost (measured) 40 us each, half what the kernel that fills them costs.
        self._starts = np.empty((self.n, 3))
        self._ends = np.empty((self.n, 3))
        self._d1 = np.empty(self.n)
        self._wall = np.empty(self.n)
        self._dirs = np.empty((self.n, 2))
        self._fractions = np.empty(self.n)
        self._ranges = np.empty(self.n)

    def matches(self, lidars: Sequence[Lidar]) -> bool:
        """Whether this plan was built for exactly these lidar objects, in this order."""
        return len(lidars) == len(self.lidars) and all(a is b for a, b in zip(lidars, self.lidars))

    def draw(self, rng: np.random.Generator, *, jitter: bool = True) -> None:
        """Draw the random numbers of one scan (see the module docstring for the order).

        They land in this plan's scratch, where :meth:`rays` and :meth:`ranges` read them:
        draw once before each scan. ``jitter=False`` leaves out the jitter normals (for
        :meth:`measure`, which casts no rays).
        """
        if not self._random:  # noise-free sensors draw nothing: skip the compiled call
            return
        draw_scan_noise(rng, self.offsets, self.jittered if jitter else self._unjittered, self.noisy,
                        self.dropout, self._eps_jitter, self._eps_noise, self._dropped)

    def rays(self, poses: np.ndarray, domain: tuple[float, float, float, float],
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Ray segments for sensors at ``poses``, jittered by the last :meth:`draw`.

        Parameters
        ----------
        poses : (k, 3) float64
            Sensor ``(x, y, yaw)`` per lidar, world frame.
        domain : (xmin, ymin, xmax, ymax)

        Returns
        -------
        starts, ends : (N, 3) float64, metres
            Each segment runs from :attr:`start` to ``d1`` metres from its sensor.
        d1 : (N,) float64, metres
        wall : (N,) float64
            Distance from the sensor to the domain wall along the beam, metres.

        The four arrays are this plan's scratch: the next call overwrites them.
        """
        starts, ends, d1, wall = self._starts, self._ends, self._d1, self._wall
        ray_segments(self.offsets, np.ascontiguousarray(poses, dtype=float), self.jitter, self.max_range,
                     self.height, self.angles, self.cos0, self.sin0, self._eps_jitter, self.start,
                     np.asarray(domain, dtype=float), starts, ends, d1, wall, self._dirs)
        return starts, ends, d1, wall

    @property
    def directions(self) -> np.ndarray:
        """``(N, 2)`` float64: the unit world direction of each beam of the last
        :meth:`rays` (scratch, overwritten by the next call)."""
        return self._dirs

    def fractions_buffer(self) -> np.ndarray:
        """``(N,)`` scratch for the ray hit fractions of one scan (reused by every scan)."""
        return self._fractions

    def ranges(self, fractions: np.ndarray, d1: np.ndarray, wall: np.ndarray) -> np.ndarray:
        """Measured ranges (m, inf = no return) from ray hit fractions (1 = no hit), with
        the noise and dropout of the last :meth:`draw`.

        The result is this plan's scratch, overwritten by the next call: copy what must
        outlive it (a :class:`perception.Scan` copies its ranges).
        """
        return self._measured(fractions, self.start, d1, wall, self._ranges)

    def measure(self, true: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Measured ranges (m, inf = no return) from true ranges (m, inf = no hit)."""
        hit = np.isfinite(true)
        at = np.where(hit, true, 0.0)
        self.draw(rng, jitter=False)
        return self._measured(np.where(hit, 0.0, 1.0), at, at, np.full(self.n, np.inf), np.empty(self.n))

    def _measured(self, fractions: np.ndarray, d0: np.ndarray, d1: np.ndarray, wall: np.ndarray,
                  out: np.ndarray) -> np.ndarray:
        measured_ranges(self.offsets, np.ascontiguousarray(fractions, dtype=float), d0, d1, wall,
                        self.min_range, self.max_range, self.sigma_m, self.sigma_rel, self.quantum,
                        self.dropout, self._eps_noise, self._dropped, out)
        return out
