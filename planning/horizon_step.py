r"""The geometry of one Algorithm 1 step past a horizon (steps 16-25).

Given the visibility ``rho`` from the vantage point ``x_k`` and a chosen horizon at angle
``theta_e`` with occluding range ``rho(theta_e)`` and curvature ``kappa``:

* direction (steps 16-20): :math:`\Theta = \theta_e \pm \delta`, on the side where ``rho``
  is larger (away from the occluder; the horizon's ``side`` says which that is), with
  :math:`\delta = \arcsin(\min(1, \lambda / \rho(\theta_e)))` so that the ray along
  :math:`\Theta` passes the occluding point at distance :math:`\lambda`;
* the half step (step 21):
  :math:`r_1 = \min\{\rho(\Theta),\ \rho(\theta_e) - \tan(\pi/3)/\kappa\}`, floored at 0;
* the overshoot (step 25) from :math:`x_{k+1/2}`:
  :math:`r_2 = \min\{\rho(\Theta) - r_1,\ 2\tan(\pi/3)/\kappa_e\}`.

Choices where the paper is silent, and why:

* ``kappa`` enters as ``|kappa|``: ``tan(pi/3)/kappa`` is a length (the tangent length of
  the equilateral triangle around a disc of radius ``1/kappa``, Claim C.2), whatever the
  sign convention of the curvature.
* ``kappa = 0`` (``|kappa| < kappa_min``): the paper shifts ``x_k`` "by a small amount to see
  the next edge"; ``r1 = flat_shift_m``. For the overshoot the literal
  ``2 tan(pi/3)/kappa = inf`` would run every step past a polygon corner (whose curvature is
  all in the corner, and reads 0 on the faces) to the far wall; the planner passes a
  finite ``flat_radius_m`` instead, the radius a corner is treated as having.
* ``kappa_e`` is the curvature of the same horizon as seen again from ``x_{k+1/2}`` when it
  is detected there, else ``kappa``.

The free-space trimming (buffer ``lambda`` to every seen boundary point, the whole segment
in seen free space) happens in :mod:`planning.free_space`; these functions do the paper's
arithmetic only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from perception import wrap_angle

if TYPE_CHECKING:
    from perception import Horizon, Visibility

TAN_PI_3 = math.tan(math.pi / 3.0)


@dataclass(frozen=True)
class StepGeometry:
    """The planned half step of one horizon.

    Attributes
    ----------
    origin : (2,) float64, metres
        ``x_k``.
    theta_e, direction : float, radians
        ``theta_e`` and ``Theta``.
    delta : float, radians
    rho_e, rho_dir : float, metres
        ``rho(theta_e)`` (the occluding range) and ``rho(Theta)``.
    kappa : float, 1/m
        ``|kappa|`` used (0 when flat).
    r1 : float, metres
    """

    origin: np.ndarray
    theta_e: float
    direction: float
    delta: float
    rho_e: float
    rho_dir: float
    kappa: float
    r1: float

    @property
    def unit(self) -> np.ndarray:
        """``(2,)`` unit vector along ``Theta``."""
        return np.array([math.cos(self.direction), math.sin(self.direction)])

    def point(self, r: float) -> np.ndarray:
        return self.origin + r * self.unit


def min_delta(rho_e: float, lam: float) -> float:
    """``asin(min(1, lam / rho_e))``: the ray then passes the occluding point at ``lam``."""
    return math.asin(min(1.0, lam / max(rho_e, 1e-12)))


def overshoot_length(
    rho_dir: float, r1: float, kappa_e: float, kappa_min: float, flat_radius_m: float = math.inf
) -> float:
    """``r2 = min(rho(Theta) - r1, 2 tan(pi/3) / kappa_e)``, metres (step 25).

    For ``kappa_e = 0`` the curvature radius is taken as ``flat_radius_m`` (``inf``: the
    paper's literal ``r2 = rho(Theta) - r1``).
    """
    k = abs(float(kappa_e))
    flat = not math.isfinite(k) or k < kappa_min
    cap = 2.0 * TAN_PI_3 * flat_radius_m if flat else 2.0 * TAN_PI_3 / k
    return max(0.0, min(rho_dir - r1, cap))


def plan_half_step(
    vis: Visibility,
    horizon: Horizon,
    *,
    lam: float,
    kappa_min: float,
    flat_shift_m: float,
    delta: float | None = None,
) -> StepGeometry:
    """Steps 16-21 for ``horizon`` seen in ``vis``.

    ``delta`` overrides the angle off the horizon (default: the ray passes the occluding
    point at distance ``lam``).
    """
    origin = np.asarray(vis.origin, dtype=float)
    near = np.asarray(horizon.near, dtype=float)
    theta_e = float(horizon.theta)
    rho_e = float(horizon.near_range) if math.isfinite(horizon.near_range) else float(
        np.hypot(*(near - origin))
    )
    if delta is None:
        delta = min_delta(rho_e, lam)
    # the free side is opposite the occluding piece (side = +1: occluder counter-clockwise)
    direction = theta_e - int(horizon.side) * delta
    direction = float(wrap_angle(direction))
    rho_dir = float(np.asarray(vis.rho_at(np.array([direction])), dtype=float)[0])
    kappa = abs(float(horizon.curvature))
    if not math.isfinite(kappa) or kappa < kappa_min:
        kappa = 0.0
        r1 = min(rho_dir, flat_shift_m)
    else:
        r1 = min(rho_dir, rho_e - TAN_PI_3 / kappa)
    return StepGeometry(origin, theta_e, direction, delta, rho_e, rho_dir, kappa, max(0.0, r1))
