"""What beams are tested against, and how a batch is handed to pybullet."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

import sim
from sim.raybatch import MASK_ALL, RAYS_PER_CALL, ray_fractions
from tests.sim.helpers import box, make_world
from worlds import Pose2


@pytest.fixture(scope="module")
def boxed_tank():
    """A tank at the origin facing +x and a box whose near face is at x = 2 m."""
    with sim.Scene(make_world(box("crate", 2.0, -1.0, 2.5, 1.0), half=4.0)) as scene:
        yield scene, scene.add_tank(Pose2(0.0, 0.0, 0.0))


def raw_hits(scene, starts, ends):
    """pybullet's own answer with no filter mask: ``(body id, fraction)`` per ray."""
    res = p.rayTestBatch(np.asarray(starts, dtype=float), np.asarray(ends, dtype=float),
                         collisionFilterMask=MASK_ALL, physicsClientId=scene.client_id)
    return [(r[0], r[2]) for r in res]


def test_ground_walls_and_wheels_are_never_ray_tested(boxed_tank):
    # With no filter mask at all, Bullet itself must skip these bodies (their masks leave the
    # ray callback's group out): a ray into the ground, one into a domain wall, one through a
    # wheel below the chassis.
    scene, tank = boxed_tank
    c = tank.config
    y_wheel = c.track_width_m / 2
    z_below_chassis = c.ground_clearance_m / 2  # under the chassis box, through the wheel
    hits = raw_hits(scene, [[-3.0, 3.0, 0.3], [-3.0, 3.0, 0.1], [-1.0, y_wheel, z_below_chassis]],
                    [[-3.0, 3.0, -0.3], [-4.1, 3.0, 0.1], [1.0, y_wheel, z_below_chassis]])
    assert hits == [(-1, 1.0), (-1, 1.0), (-1, 1.0)]
    # Beyond the wheel, the crate is hit at its true distance, and the chassis blocks beams.
    (body, f), (chassis, _) = raw_hits(scene, [[-1.0, y_wheel, z_below_chassis], [-1.0, 0.0, 0.1]],
                                       [[3.0, y_wheel, z_below_chassis], [1.0, 0.0, 0.1]])
    assert body == scene.statics.obstacles[0]
    assert f * 4.0 == pytest.approx(3.0, abs=1e-6)
    assert chassis == tank.body_id


def test_skipped_bodies_still_touch_the_robots():
    # Walls and ground are out of the beams' way but not out of the physics: a tank driven
    # blind into the domain wall rests on the ground and is stopped by the wall.
    with sim.Scene(make_world(half=2.0)) as scene:
        tank = scene.add_tank(Pose2(1.0, 0.0, 0.0))
        tank.set_track_speeds(0.3, 0.3)
        scene.step(round(4.0 / scene.dt_s))
        s = tank.state()
        z, tilt = tank.base_z_tilt()
        front = s.x + tank.config.length_m / 2
        assert front == pytest.approx(2.0, abs=5e-3)
        assert abs(s.v) < 0.01
        assert z == pytest.approx(tank.config.body_z_m, abs=5e-3)
        assert tilt < math.radians(3.0)
        assert p.getContactPoints(tank.body_id, scene.statics.walls, physicsClientId=scene.client_id) != ()


def test_a_batch_split_into_calls_equals_one_call(boxed_tank):
    scene, _ = boxed_tank
    n = 3 * RAYS_PER_CALL + 17
    a = np.linspace(-math.pi, math.pi, n, endpoint=False)
    starts = np.column_stack((0.3 * np.cos(a), 0.3 * np.sin(a), np.full(n, 0.1)))
    ends = np.column_stack((3.9 * np.cos(a), 3.9 * np.sin(a), np.full(n, 0.1)))
    got = ray_fractions(scene.client_id, starts, ends)
    one = p.rayTestBatch(starts, ends, collisionFilterMask=sim.raybatch.GROUP_SOLID,
                         physicsClientId=scene.client_id)
    np.testing.assert_array_equal(got, np.array([r[2] for r in one]))
    assert 0 < np.count_nonzero(got < 1.0) < n  # the crate is hit, the open side is not
