"""Contacts of the tanks with the walls, obstacles and each other, with their times."""

from __future__ import annotations

import math

import pytest

import sim
from sim.contacts import ContactMonitor
from worlds import Pose2, parse_world

WORLD = """name = "box"
domain = [-1, -1, 1, 1]
scale = 1.0
[[obstacles]]
name = "pillar"
kind = "box"
center = [0.55, -0.5]
size = [0.2, 0.2]
[[starts]]
x = -0.6
y = -0.5
[[starts]]
x = -0.6
y = 0.5
yaw_deg = 0
"""


def _drive(scene, monitor, tanks_speeds, seconds):
    for _ in range(round(seconds / scene.dt_s)):
        for tank, (left, right) in tanks_speeds:
            tank.set_track_speeds(left, right)
        scene.step()


@pytest.fixture
def scene():
    world = parse_world(WORLD)
    s = sim.Scene(world)
    yield s
    s.close()


def test_a_tank_driven_into_an_obstacle_and_back_is_one_timed_contact(scene):
    tank = scene.add_tank(Pose2(0.0, -0.5, 0.0))  # 0.30 m of the pillar's face ahead
    other = scene.add_tank(Pose2(-0.6, 0.5, 0.0))
    monitor = ContactMonitor.for_scene(scene, every=1)
    scene.contacts = monitor
    _drive(scene, monitor, [(tank, (0.0, 0.0)), (other, (0.0, 0.0))], 1.0)
    assert monitor.contacts() == []  # the casters on the ground are no contact
    _drive(scene, monitor, [(tank, (0.3, 0.3))], 2.0)  # 0.6 m: into the pillar
    spells = monitor.contacts()
    assert [(c.robot, c.kind, c.other) for c in spells] == [(0, "obstacle", "'pillar'")]
    # the drive starts at 1.0 s; the bumper is 0.30 m from the pillar's face (centres 0.55 m
    # apart, less half the pillar and half the tank): 1.0 s at the commanded 0.3 m/s, plus
    # the tracks' spin-up
    assert 2.0 < spells[0].start_s < 2.3 and spells[0].end_s is None
    _drive(scene, monitor, [(tank, (-0.3, -0.3))], 1.0)
    (spell,) = monitor.contacts()
    assert spell.end_s is not None and spell.end_s > spell.start_s
    d = monitor.as_dict()
    assert (d["robot_obstacle"], d["robot_wall"], d["robot_robot"]) == (1, 0, 0)
    assert d["contacts"][0]["with"] == "'pillar'" and d["contacts"][0]["end_s"] == pytest.approx(spell.end_s)


def test_walls_and_other_robots_are_contacts_too_and_sampling_thins_them(scene):
    a = scene.add_tank(Pose2(-0.6, 0.0, 0.0))
    b = scene.add_tank(Pose2(0.0, 0.0, math.pi))  # facing a, 0.30 m apart
    c = scene.add_tank(Pose2(-0.7, -0.6, math.pi))  # backed against nothing, facing the wall
    monitor = ContactMonitor.for_scene(scene, every=4)
    scene.contacts = monitor
    _drive(scene, monitor, [(a, (0.25, 0.25)), (b, (0.25, 0.25)), (c, (0.3, 0.3))], 2.5)
    kinds = sorted((s.kind, s.robot, s.other) for s in monitor.contacts())
    assert ("robot", 0, "robot 1") in kinds  # one spell for the pair, kept by the lower index
    assert ("wall", 2, "domain wall") in kinds
    assert not any(k == "robot" and r == 1 for k, r, _ in kinds)
    assert monitor.samples == round(2.5 / scene.dt_s) // 4
    for s in monitor.contacts():  # sample times: every fourth step
        assert round(s.start_s / scene.dt_s) % 4 == 0


def test_a_monitor_needs_a_sane_period():
    with pytest.raises(ValueError, match="every"):
        ContactMonitor(0, [], [], [], 1, 0, every=0)
