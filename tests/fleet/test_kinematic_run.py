"""Kinematic runs end to end: the planned path at the tank's limits, through vehicles, link,
station and planner, with the same summary and reproducibility as the other motions."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

import sim
from fleet.config import Motion, OutputConfig, RunConfig, config_from_toml, config_to_toml
from fleet.run import run, strip_wall_clock
from fleet.run.observed import ObservedPlanner
from fleet.run.bodies import TANK_MARGIN_M
from sim.kinematic import KinematicFleet

TANK = sim.TankConfig()


def _run(tmp_path, run_id, **kwargs):
    return run(RunConfig(**kwargs), OutputConfig(out_dir=tmp_path, run_id=run_id, no_record=True))


@pytest.fixture
def watched(monkeypatch):
    """Every planned path (the robot's pose, then the decision's waypoints) and every pose of
    every tick of the kinematic fleet of a run."""
    seen = {"fleet": None, "paths": {}, "poses": []}
    init, advance, ask = KinematicFleet.__init__, KinematicFleet.advance, ObservedPlanner.next_targets

    def fleet_init(self, *a, **k):
        init(self, *a, **k)
        seen["fleet"] = self
        seen["poses"].append(self.pose.copy())

    def fleet_advance(self, ticks=1):
        out = advance(self, ticks)
        seen["poses"].append(self.pose.copy())
        return out

    def next_targets(self, ready):
        out = ask(self, ready)
        for robot, d in out.items():
            if d.moves:
                here = seen["fleet"].pose[robot, :2]
                seen["paths"].setdefault(robot, []).append(np.vstack([here, d.waypoints]))
        return out

    monkeypatch.setattr(KinematicFleet, "__init__", fleet_init)
    monkeypatch.setattr(KinematicFleet, "advance", fleet_advance)
    monkeypatch.setattr(ObservedPlanner, "next_targets", next_targets)
    return seen


def test_a_kinematic_run_keeps_to_its_planned_paths_within_the_buffer(tmp_path, watched):
    result = _run(tmp_path, "k", world="fig8", scene="planar", motion="kinematic")
    s = result.summary
    assert s["ended"] in ("finished", "unreachable") and min(s["steps"]["per_robot"]) >= 2
    poses = np.array(watched["poses"])  # (ticks, robots, 3)
    buffer = TANK.footprint_radius_m + TANK_MARGIN_M
    dt = 1.0 / 240.0
    for robot, paths in watched["paths"].items():
        planned = shapely.MultiLineString([LineString(p) for p in paths if len(p) > 1])
        off = shapely.distance(planned, shapely.points(poses[:, robot, :2]))
        # the station sends the next waypoint 0.3 m before one is reached: corners are cut
        assert off.max() <= buffer, (robot, off.max())
        step = np.hypot(*np.diff(poses[:, robot, :2], axis=0).T)
        turn = np.abs((np.diff(poses[:, robot, 2]) + math.pi) % (2 * math.pi) - math.pi)
        assert step.max() <= TANK.max_track_speed_mps * dt * (1 + 1e-9)
        assert turn.max() <= TANK.max_turn_rate_radps * dt * (1 + 1e-9)
        assert s["path_length_m"]["per_robot"][robot] == pytest.approx(step.sum(), rel=1e-9)


def test_kinematic_runs_are_reproducible_and_the_same_on_either_scene(tmp_path):
    kwargs = dict(world="fig7", motion="kinematic", lidar="rplidar", seed=3, max_steps=4,
                  link={"loss": 0.05, "latency_s": 0.02})
    a = _run(tmp_path, "a", scene="planar", **kwargs)
    b = _run(tmp_path, "b", scene="planar", **kwargs)
    assert a.ok and strip_wall_clock(a.summary) == strip_wall_clock(b.summary)
    assert (a.run_dir / "telemetry.tlog").read_bytes() == (b.run_dir / "telemetry.tlog").read_bytes()
    c = _run(tmp_path, "c", scene="bullet", **kwargs)  # pybullet without dynamics
    assert c.summary["ended"] == a.summary["ended"]
    assert c.summary["steps"]["per_robot"] == a.summary["steps"]["per_robot"]
    assert c.summary["path_length_m"]["total"] == pytest.approx(a.summary["path_length_m"]["total"], abs=0.05)


def test_kinematic_motion_round_trips_through_config_toml():
    config = RunConfig(world="fig8", scene="planar", motion="kinematic")
    assert config.motion is Motion.KINEMATIC
    assert config_from_toml(config_to_toml(config)) == config
    with pytest.raises(ValueError, match="not physics"):
        RunConfig(scene="planar", motion="physics")


def test_a_kinematic_fleet_at_rest_skips_its_idle_ticks_and_the_run_is_the_same(tmp_path, monkeypatch):
    """While no body moves the loop steps straight to the next comms tick or scan; stepping
    through every tick instead gives the same run (summary and telemetry, bit for bit)."""
    from fleet.run.kinematic_loop import KinematicFleetLoop

    kwargs = dict(world="fig7", scene="planar", motion="kinematic", seed=2, max_steps=3)
    calls = {"steps": 0}
    step = sim.PlanarScene.step

    def counted(self, n=1):
        calls["steps"] += 1
        return step(self, n)

    monkeypatch.setattr(sim.PlanarScene, "step", counted)
    skipping = _run(tmp_path, "skip", **kwargs)
    skipped_calls, calls["steps"] = calls["steps"], 0
    monkeypatch.setattr(KinematicFleetLoop, "_idle", lambda self: False)
    every = _run(tmp_path, "every", **kwargs)
    assert skipping.ok and strip_wall_clock(skipping.summary) == strip_wall_clock(every.summary)
    assert ((skipping.run_dir / "telemetry.tlog").read_bytes()
            == (every.run_dir / "telemetry.tlog").read_bytes())
    # the ticks at rest (a robot's wait for its next target) were skipped, not stepped; a
    # kinematic fleet is at rest a small part of the time (here 3484 -> 3410 calls)
    assert skipped_calls < calls["steps"]


@pytest.mark.parametrize("motion", ["teleport", "kinematic"])
def test_64_tanks_explore_fig7_to_the_end(tmp_path, motion):
    """A fleet of 64 (placed on the lattice) runs through the station and the link to the
    end: every robot reports a vantage step and the boundary is all seen."""
    s = _run(tmp_path, motion, world="fig7", robots=64, motion=motion).summary
    assert s["ended"] == "finished", s["ended"]
    assert len(s["steps"]["per_robot"]) == 64 and min(s["steps"]["per_robot"]) >= 1
    assert s["coverage"]["boundary"] >= 0.99
