"""Scenes: true geometry for rays, isolation, clean close, bit-identical determinism."""

from __future__ import annotations

import math
import sys

import numpy as np
import pybullet as p
import pytest
from shapely.geometry import Polygon

import sim
from sim import LidarConfig, WaypointController, meshes
from tests.sim.helpers import box, circle, exact_ranges, make_world, mixed_world
from worlds import Obstacle, ObstacleKind, Pose2

AGREE_M = 5e-3


def well_conditioned(world, origin, angles, max_range_m, delta=1e-3, jump_m=0.02):
    """Beams whose exact range moves by less than ``jump_m`` within +-``delta`` rad.

    The others graze a surface or sit on a range jump: there any geometric difference
    below a micrometre moves the range by centimetres, so no caster can be compared there.
    """
    lo = exact_ranges(world, origin, angles - delta, max_range_m)
    hi = exact_ranges(world, origin, angles + delta, max_range_m)
    mid = exact_ranges(world, origin, angles, max_range_m)
    with np.errstate(invalid="ignore"):
        ok = (np.abs(lo - mid) < jump_m) & (np.abs(hi - mid) < jump_m)
    return ok & np.isfinite(mid), mid


@pytest.fixture(scope="module")
def mixed_scene():
    with sim.Scene(mixed_world()) as scene:
        yield scene


@pytest.mark.parametrize("origin", [(0.0, 0.0), (-3.0, 2.5), (2.5, 3.25), (0.5, -3.5), (-4.5, -4.5)])
def test_rays_match_exact_geometry_within_5mm(mixed_scene, origin):
    world = mixed_scene.world
    angles = np.linspace(-math.pi, math.pi, 1440, endpoint=False) + 1e-4
    ok, exact = well_conditioned(world, np.array(origin), angles, 20.0)
    got = mixed_scene.raycast(np.array(origin), angles, 20.0)
    assert ok.mean() > 0.9  # the comparison covers nearly every beam
    err = np.abs(got[ok] - exact[ok])
    assert err.max() <= AGREE_M
    # The exact polygons are reproduced to float precision; only circles are tessellated.
    assert np.median(err) < 1e-3


def test_hole_in_polygon_is_hollow(mixed_scene):
    # From inside the court's hole (2..3 x 3..3.5) every beam ends on the hole's boundary.
    origin = np.array([2.5, 3.25])
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False)
    got = mixed_scene.raycast(origin, angles, 20.0)
    assert np.all(got <= math.hypot(0.5, 0.25) + 1e-6)
    assert got[0] == pytest.approx(0.5, abs=1e-5)  # -pi: the hole's west edge at x = 2


@pytest.mark.parametrize("radius", [0.05, 0.3, 1.0, 5.0])
@pytest.mark.parametrize("tol", [1e-4, 5e-4, 2e-3])
def test_circle_tessellation_is_minimal_and_within_tolerance(radius, tol):
    n = meshes.circle_sides(radius, tol)
    poly = meshes.circle_polygon(0.0, 0.0, radius, tol)
    pts = np.asarray(poly.exterior.coords)[:-1]
    mids = 0.5 * (pts + np.roll(pts, -1, axis=0))
    out = np.hypot(*pts.T).max() - radius
    inn = radius - np.hypot(*mids.T).min()
    assert max(out, inn) <= tol * (1 + 1e-9)
    assert out == pytest.approx(inn, rel=1e-6)  # balanced about the true circle
    if meshes.MIN_CIRCLE_SIDES < n < meshes.MAX_CIRCLE_SIDES:
        c = math.cos(math.pi / (n - 1))
        assert radius * (1 - c) / (1 + c) > tol  # one side fewer would not do


def test_scenes_side_by_side_are_isolated_and_close_frees_the_client(rng):
    world = make_world(half=4.0)
    a, b = sim.Scene(world), sim.Scene(world)
    assert a.client_id != b.client_id
    ta = a.add_tank(Pose2(0.0, 0.0, 0.0))
    a.add_tank(Pose2(1.0, 0.0, 0.0))
    tb = b.add_tank(Pose2(0.0, 0.0, 0.0))
    front = 360
    ra = a.scan([sim.Lidar(ta, LidarConfig.preset("ideal"))], rng)[0].ranges[front]
    rb = b.scan([sim.Lidar(tb, LidarConfig.preset("ideal"))], rng)[0].ranges[front]
    assert ra == pytest.approx(0.85, abs=1e-3)  # a's second tank
    assert rb == pytest.approx(4.0, abs=1e-3)  # b has only the wall
    cid = a.client_id
    a.close()
    a.close()  # idempotent
    assert p.getConnectionInfo(physicsClientId=cid)["isConnected"] == 0
    assert p.getConnectionInfo(physicsClientId=b.client_id)["isConnected"] == 1
    b.close()


def _drive_and_record(scene, seed):
    rng = np.random.default_rng(seed)
    tanks = [scene.add_tank(Pose2(-2.0, -1.0, 0.0)), scene.add_tank(Pose2(1.0, 1.5, math.pi))]
    lidars = [sim.Lidar(t, LidarConfig.preset("rplidar")) for t in tanks]
    ctls = [WaypointController(t) for t in tanks]
    ctls[0].set_target((1.0, -1.5))
    ctls[1].set_target((-2.0, 2.0))
    scans = [None, None]
    for _ in range(360):
        due = [l for l in lidars if l.due(scene.time_s)]
        got = dict(zip(map(id, due), scene.scan(due, rng)))
        scans = [got.get(id(l)) for l in lidars]
        for ctl, s in zip(ctls, scans):
            ctl.update(s)
        scene.step()
        yield [t.state() for t in tanks], [None if s is None else s.ranges for s in scans], [c.status for c in ctls]


def test_same_seed_same_commands_give_bit_identical_ticks():
    world = make_world(circle("pillar", 0.0, 0.0, 0.4), box("crate", 2.0, -3.0, 3.0, -2.0), half=4.0)
    with sim.Scene(world) as a, sim.Scene(world) as b:
        moved = 0.0
        for (sa, ra, ca), (sb, rb, cb) in zip(_drive_and_record(a, 11), _drive_and_record(b, 11)):
            assert sa == sb  # TankState equality: every float bit-identical
            assert ca == cb
            for x, y in zip(ra, rb):
                assert (x is None) == (y is None)
                if x is not None:
                    assert np.array_equal(x, y)
            moved = max(moved, abs(sa[0].v))
        assert moved > 0.2  # the tanks really drove


def test_world_with_polygon_obstacle_builds_and_bad_geometry_is_named():
    star = Polygon([(math.cos(t) * (1 if k % 2 else 0.4), math.sin(t) * (1 if k % 2 else 0.4))
                    for k, t in enumerate(np.linspace(0, 2 * math.pi, 10, endpoint=False))])
    world = make_world(Obstacle("star", ObstacleKind.STAR, star))
    with sim.Scene(world) as scene:
        r = scene.raycast(np.array([-3.0, 0.0]), np.array([0.0]), 10.0)
        exact = exact_ranges(world, np.array([-3.0, 0.0]), np.array([0.0]), 10.0)
        assert r[0] == pytest.approx(exact[0], abs=1e-5)
    bad = make_world(Obstacle("blob", ObstacleKind.POLYGON, Polygon()))
    with pytest.raises(ValueError, match="obstacle 'blob'"):
        sim.Scene(bad)


def test_every_pybullet_call_names_its_client():
    import ast
    from pathlib import Path

    missing = []
    for path in sorted(Path(sim.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "p"
                    and node.func.attr != "connect"
                    and not any(k.arg == "physicsClientId" for k in node.keywords)):
                missing.append(f"{path.name}:{node.lineno} p.{node.func.attr}")
    assert missing == []


def test_batches_beyond_pybullets_ray_limit_are_split(mixed_scene):
    from sim.raybatch import MAX_RAYS_PER_CALL

    n = MAX_RAYS_PER_CALL + 5000
    angles = np.linspace(-math.pi, math.pi, n, endpoint=False)
    whole = mixed_scene.raycast(np.array([0.0, 0.0]), angles, 20.0)
    parts = np.concatenate([mixed_scene.raycast(np.array([0.0, 0.0]), a, 20.0)
                            for a in np.array_split(angles, 4)])
    assert whole.shape == (n,)
    np.testing.assert_array_equal(whole, parts)
    assert np.all(np.isfinite(whole))  # inside walls every beam returns


def test_a_dropped_scene_frees_its_client():
    import gc

    scene = sim.Scene(make_world(half=2.0))
    cid = scene.client_id
    del scene
    gc.collect()
    assert p.getConnectionInfo(physicsClientId=cid)["isConnected"] == 0


def test_gui_without_a_display_is_refused_before_pybullet_ends_the_process(monkeypatch):
    """pybullet's GUI exits the process from C when it finds no X server; the scene checks
    first and raises an error that says what is missing."""
    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is the Linux (X11) one")
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(ValueError, match="DISPLAY is not set"):
        sim.Scene(make_world(), gui=True)
    with pytest.raises(ValueError, match="DISPLAY is not set"):
        sim.check_gui()


def test_gui_with_a_display_nobody_serves_is_refused_too(monkeypatch):
    """A DISPLAY left over from a dead X server (or a typo) is caught as well, and a
    display whose server takes connections passes."""
    import socket

    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is the Linux (X11) one")
    for display, words in ((":987", "no X server listening"), ("nonsense", "not of the form"),
                           ("127.0.0.1:987", "no X server that answers on 127.0.0.1:6987")):
        monkeypatch.setenv("DISPLAY", display)
        with pytest.raises(ValueError, match=words):
            sim.check_gui()
    # A stand-in server on Linux's abstract socket of display :986 (nothing on disk).
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as server:
        server.bind("\0/tmp/.X11-unix/X986")
        server.listen(1)
        monkeypatch.setenv("DISPLAY", ":986.0")
        sim.check_gui()  # no error: something answers there


def test_a_scan_keeps_its_ranges_when_the_scene_scans_again(rng):
    """The scene reuses its ray scratch arrays scan after scan; the scans it returned
    hold copies, so the next scan (from elsewhere) changes nothing in them."""
    with sim.Scene(mixed_world()) as scene:
        tank = scene.add_tank(Pose2(0.0, 0.0, 0.0))
        lidar = sim.Lidar(tank, LidarConfig.preset("rplidar"))
        first = scene.scan([lidar], rng)[0]
        kept = first.ranges.copy()
        tank.teleport(Pose2(-2.0, -1.0, 1.0))
        second = scene.scan([lidar], rng)[0]
        np.testing.assert_array_equal(first.ranges, kept)
        assert np.mean(first.ranges != second.ranges) > 0.5  # the second scan did differ
