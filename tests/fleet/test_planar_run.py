"""Runs on the planar scene: teleport motion end to end through vehicles, link and station,
the same exploration as on pybullet, reproducible bit for bit, chosen by config and flag."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from fleet.cli import main
from fleet.config import (Motion, OutputConfig, RunConfig, SceneKind, config_from_toml,
                          config_to_toml, load_config)
from fleet.run import run, strip_wall_clock


def _run(tmp_path, run_id, **kwargs):
    return run(RunConfig(**kwargs), OutputConfig(out_dir=tmp_path, run_id=run_id, no_record=True))


@pytest.mark.parametrize("world", ["fig8", "platform"])
def test_a_planar_run_explores_as_the_pybullet_run_does(tmp_path, world):
    """Same end, same steps per robot, same boundary coverage to 0.5 %, every vantage
    point within 1 cm (measured: fig8 2e-6 m, platform 1e-6 m apart)."""
    a = _run(tmp_path, "bullet", world=world, scene="bullet").summary
    b = _run(tmp_path, "planar", world=world, scene="planar").summary
    assert a["ended"] == b["ended"] and a["ended"] in ("finished", "unreachable")
    assert a["steps"]["per_robot"] == b["steps"]["per_robot"]
    assert b["coverage"]["boundary"] == pytest.approx(a["coverage"]["boundary"], abs=5e-3)
    for va, vb in zip(a["vantage_points"], b["vantage_points"]):
        np.testing.assert_allclose(np.asarray(vb)[:, :2], np.asarray(va)[:, :2], atol=1e-2)


def test_planar_runs_are_reproducible_bit_for_bit(tmp_path):
    """Two runs with the same seed (noisy lidar, a lossy link) give the same summary and the
    same telemetry log (the same packets, byte for byte, at the same times from the run's
    start: its stamps begin at the start's wall-clock time); another seed gives another run."""
    kwargs = dict(world="fig8", scene="planar", lidar="rplidar", seed=5, max_steps=4,
                  link={"loss": 0.1, "latency_s": 0.05})
    a = _run(tmp_path, "a", **kwargs)
    b = _run(tmp_path, "b", **kwargs)
    c = _run(tmp_path, "c", **{**kwargs, "seed": 6})
    assert a.ok and strip_wall_clock(a.summary) == strip_wall_clock(b.summary)
    from fleet.recording.tlog_read import read_tlog

    def packets(result):
        recs = list(read_tlog(result.run_dir / "telemetry.tlog"))
        return [(r.us - recs[0].us, bytes(r.msg.get_msgbuf())) for r in recs]

    assert (a.run_dir / "telemetry.tlog").stat().st_size > 10_000
    assert packets(a) == packets(b)
    assert strip_wall_clock(a.summary)["vantage_points"] != strip_wall_clock(c.summary)["vantage_points"]


def test_the_scene_round_trips_through_config_toml(tmp_path):
    config = RunConfig(world="fig8", scene="planar", seed=2)
    assert config.scene is SceneKind.PLANAR
    text = config_to_toml(config)
    assert 'scene = "planar"' in text.splitlines()
    assert config_from_toml(text) == config
    # unset, the scene follows the motion: the exact planar caster for teleport, pybullet
    # for physics and whenever a GUI is asked for
    assert RunConfig().scene is None and RunConfig().resolved_scene is SceneKind.PLANAR
    assert RunConfig(motion=Motion.PHYSICS).resolved_scene is SceneKind.BULLET
    assert RunConfig(gui=True).resolved_scene is SceneKind.BULLET
    first = run(config, OutputConfig(out_dir=tmp_path, run_id="first", no_record=True))
    again = run(load_config(first.config_path), OutputConfig(out_dir=tmp_path, run_id="again",
                                                             no_record=True))
    assert load_config(first.config_path).scene is SceneKind.PLANAR
    assert strip_wall_clock(again.summary) == strip_wall_clock(first.summary)


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"scene": "planar", "motion": "physics"}, "scene planar has no dynamics"),
    ({"scene": "planar", "gui": True}, "gui needs scene bullet"),
    ({"scene": "mujoco"}, "scene must be one of bullet, planar"),
])
def test_bad_scene_combinations_name_the_fields(kwargs, words):
    with pytest.raises(ValueError, match=words):
        RunConfig(**kwargs)
    assert RunConfig(scene="planar", motion=Motion.TELEPORT).scene is SceneKind.PLANAR


@pytest.mark.parametrize("argv", [
    ["run", "--scene", "planar", "--motion", "physics"],
    ["sweep", "--scene", "planar", "--motion", "physics", "--seeds", "0:2"],
    ["run", "--scene", "planar", "--gui"],
    ["run", "--scene", "ode"],
])
def test_cli_refuses_planar_with_physics_in_one_line(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)  # no window opens, whatever the machine
    try:
        code = main([*argv, "--out", str(tmp_path)])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("scene" in err[0]), err
    assert not any(tmp_path.iterdir())  # nothing was run


def test_cli_refuses_a_config_file_asking_for_planar_physics(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[run]\nworld = "fig8"\nscene = "planar"\nmotion = "physics"\n')
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "logs")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "c.toml" in err[0] and "no dynamics" in err[0]


def test_the_planar_scene_and_a_planar_run_never_load_pybullet(tmp_path):
    """In a fresh process: ``import sim``, every pybullet-free name, a planar scene with a
    tank and a point and their scans, then a whole planar run; pybullet never enters
    ``sys.modules``, until ``sim.Scene`` is asked for."""
    code = f"""
import sys
import numpy as np
import sim, sim.planar
from sim import (PlanarScene, Lidar, LidarConfig, TankConfig, TankState, TeleportError, Motion,
                 WaypointController, ControllerStatus, SceneConfig, PointBody, PlanarTank, check_gui)
import fleet.sim_body
import worlds
w = worlds.load_world("fig7")
with PlanarScene(w) as scene:
    lidars = [Lidar(scene.add_tank(w.starts[0])), Lidar(scene.add_point(w.starts[1]))]
    scene.step(24)
    scans = scene.scan(lidars, np.random.default_rng(0))
print(len(scans), "pybullet" in sys.modules)
from fleet.config import OutputConfig, RunConfig
from fleet.run import run
r = run(RunConfig(world="fig8", scene="planar", max_steps=2),
        OutputConfig(out_dir={str(tmp_path)!r}, run_id="p", no_record=True, progress=False))
print(r.ended, "pybullet" in sys.modules)
sim.Scene
print("pybullet" in sys.modules)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split() == ["2", "False", "step_cap", "False", "True"]
    assert done.stderr == ""


def test_sim_body_teleports_planar_tanks_and_points():
    """The vehicle's body adapter on planar bodies: a go_to sets the body at the target,
    facing the direction of travel; a refused one moves nothing; physics motion is refused
    for a body that cannot drive."""
    import math

    import sim
    import worlds
    from fleet.sim_body import SimBody
    from sim.controller import ControllerStatus

    world = worlds.load_world("fig8")
    with sim.PlanarScene(world) as scene:
        tank = scene.add_tank(worlds.Pose2(-1.5, -1.6, 0.0))
        eye = scene.add_point(worlds.Pose2(1.5, -1.6, 0.0))
        for body_of, start in ((tank, (-1.5, -1.6)), (eye, (1.5, -1.6))):
            body = SimBody(body_of, sim.Lidar(body_of), motion=sim.Motion.TELEPORT)
            assert body.controller is None
            target = np.array([start[0] + 0.3, start[1] + 0.4])
            body.go_to(target, 0.3)
            s = body.state()
            assert (s.x, s.y) == (target[0], target[1]) and body.status is ControllerStatus.ARRIVED
            assert s.yaw == pytest.approx(math.atan2(0.4, 0.3))
            with pytest.raises(sim.TeleportError):
                body.go_to(np.array([-0.9, 0.9]), 0.3)  # the centre of a circle obstacle
            assert (body.state().x, body.state().y) == (target[0], target[1])
            body.tick(scene.scan([body.lidar], np.random.default_rng(0))[0])
            assert body.state().pose == s.pose and len(body.take_scans()) == 1
        with pytest.raises(ValueError, match="physics motion drives a pybullet sim.Tank; robot 1"):
            SimBody(eye, motion=sim.Motion.PHYSICS)
