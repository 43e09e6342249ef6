"""A planar ray-cast range sensor mounted on a robot body.

The beams of all sensors due at a tick are cast together by the scene's ``scan``
(:meth:`sim.scene_base.SceneBase.scan`, in either scene); this module holds the per-sensor
geometry (beam directions, where each beam leaves the own hull) and the noise model of
:class:`~sim.lidar_config.LidarConfig`. No pybullet here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from perception import Scan
from sim.beam_kernels import JITTER_CLIP
from sim.beams import HULL_MARGIN_M, BeamPlan, hull_exit, safe_exit
from sim.lidar_config import LidarConfig


class Lidar:
    """A :class:`LidarConfig` sensor on a body, on the body's x axis at ``mount_x_m``.

    Parameters
    ----------
    tank : a body of either scene
        A tank (:class:`sim.tank.Tank`, :class:`sim.bodies.PlanarTank`) or a point body
        (:class:`sim.bodies.PointBody`), whose ``half_extents`` (None for a point) give
        the hull the beams start outside of.
    config : LidarConfig, optional
        Defaults to ``LidarConfig()``.

    Notes
    -----
    The scan plane is horizontal at ``config.height_m`` (a levelled sensor), and each beam
    starts where it leaves the tank's own chassis rectangle: the own body can never block
    it, while every other robot's chassis does. Nothing can be inside the own hull, so no
    return is lost by starting there. On a point body the sensor is the point itself
    (``mount_x_m`` must be 0) and every beam starts there.
    """

    def __init__(self, tank: Any, config: LidarConfig | None = None) -> None:
        self.tank = tank
        self.config = config or LidarConfig()
        hull = tank.half_extents
        if hull is None:
            if self.config.mount_x_m != 0:
                raise ValueError(
                    f"LidarConfig.mount_x_m {self.config.mount_x_m}: the lidar of point body "
                    f"{tank.index} is the point itself (mount_x_m must be 0)"
                )
        elif abs(self.config.mount_x_m) >= hull[0]:
            raise ValueError(
                f"LidarConfig.mount_x_m {self.config.mount_x_m} puts the sensor outside tank "
                f"{tank.index}'s chassis (half length {hull[0]} m)"
            )
        top = tank.scene.config.obstacle_height_m
        if not self.config.height_m < top:
            raise ValueError(
                f"LidarConfig.height_m {self.config.height_m} m puts the scan plane above the "
                f"obstacles ({top} m high in this scene): the beams would fly over them"
            )
        n = self.config.n_beams
        self.angles = -math.pi + np.arange(n) * (2.0 * math.pi / n)
        self.angles.setflags(write=False)
        #: ``(n_beams,)`` float64, metres: where each beam starts, from the sensor (see
        #: :mod:`sim.beams`; 0 on a point body).
        self.start_m = (np.zeros(n) if hull is None else safe_exit(
            self.angles, hull[0], hull[1], self.config.mount_x_m,
            JITTER_CLIP * self.config.jitter_rad) + HULL_MARGIN_M)
        self.start_m.setflags(write=False)
        self._next_scan = 0
        self._due_s = -1e-9  # when the next scan falls due (checked every physics tick)
        self._own_plan: BeamPlan | None = None

    # -- timing -------------------------------------------------------------------------------
    def due(self, t_s: float) -> bool:
        """Whether a scan is due at sim time ``t_s``: scans fall at ``k / rate_hz``."""
        return t_s >= self._due_s

    @property
    def due_s(self) -> float:
        """Sim time (s) from which the next scan is due (:meth:`due` is ``t_s >= due_s``)."""
        return self._due_s

    def mark_scanned(self, t_s: float) -> None:
        """Record that a scan was taken at ``t_s``; the next falls on the next period."""
        self._next_scan = math.floor(t_s * self.config.rate_hz + 1e-6) + 1
        self._due_s = self._next_scan * self.config.period_s - 1e-9

    # -- geometry -----------------------------------------------------------------------------
    def sensor_pose(self, body: tuple[float, float, float]) -> tuple[float, float, float]:
        """Sensor ``(x, y, yaw)`` in the world for a body pose ``(x, y, yaw)``."""
        x, y, yaw = body
        m = self.config.mount_x_m
        return x + m * math.cos(yaw), y + m * math.sin(yaw), yaw

    def hull_exit(self, angles: np.ndarray) -> np.ndarray:
        """Distance (m) from the sensor to just outside the own chassis along each direction
        (0 on a point body).

        Parameters
        ----------
        angles : (n,) float64, sensor-frame radians
        """
        a = np.asarray(angles, dtype=float)
        hull = self.tank.half_extents
        if hull is None:
            return np.zeros(a.shape)
        return hull_exit(a, hull[0], hull[1], self.config.mount_x_m) + HULL_MARGIN_M

    # -- noise --------------------------------------------------------------------------------
    def measure(self, true_ranges: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Apply the sensor model to true ranges (see :mod:`sim.beams` for the draw order).

        Parameters
        ----------
        true_ranges : (n_beams,) float64, metres; inf where the beam hit nothing
        rng : numpy.random.Generator

        Returns
        -------
        (n_beams,) float64, metres; inf = no return
        """
        return self._plan().measure(np.asarray(true_ranges, dtype=float), rng)

    def _plan(self) -> BeamPlan:
        if self._own_plan is None:
            self._own_plan = BeamPlan([self])
        return self._own_plan

    def make_scan(self, ranges: np.ndarray, pose: tuple[float, float, float], t_s: float) -> Scan:
        """Wrap measured ranges into a :class:`perception.Scan`."""
        return Scan(
            angles=self.angles, ranges=ranges, pose=np.array(pose, dtype=float), t_s=t_s,
            max_range_m=self.config.max_range_m, min_range_m=self.config.min_range_m,
        )
