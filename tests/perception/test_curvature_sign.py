"""The documented sign choice: our curvature is minus eq. 28 as printed, so that a convex
disc seen from outside has +1/r and a round room seen from its centre -1/R."""

from __future__ import annotations

import numpy as np

from perception.curvature import obstacle_curvature_array, polar_curvature_eq28


def _disc(theta: np.ndarray, d: float, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rho of a disc of radius r centred at (d, 0) seen from the origin, with its first two
    theta-derivatives by central differences on the fine grid ``theta``."""
    rho = d * np.cos(theta) - np.sqrt(r * r - (d * np.sin(theta)) ** 2)
    h = theta[1] - theta[0]
    rho_t = np.gradient(rho, h, edge_order=2)
    rho_tt = np.gradient(rho_t, h, edge_order=2)
    return rho[5:-5], rho_t[5:-5], rho_tt[5:-5]


def test_a_convex_disc_is_positive_and_minus_eq28() -> None:
    theta = np.linspace(-0.2, 0.2, 4001)
    r = 0.5
    rho, rho_t, rho_tt = _disc(theta, 2.0, r)
    ours = obstacle_curvature_array(rho, rho_t, rho_tt)
    printed = polar_curvature_eq28(rho, rho_t, rho_tt)
    assert np.allclose(ours, 1.0 / r, rtol=1e-4)
    assert np.allclose(printed, -ours, rtol=1e-12)


def test_a_round_room_from_its_centre_is_negative() -> None:
    rho = np.full(16, 3.0)
    zero = np.zeros(16)
    assert np.allclose(obstacle_curvature_array(rho, zero, zero), -1.0 / 3.0)
    assert np.allclose(polar_curvature_eq28(rho, zero, zero), 1.0 / 3.0)
