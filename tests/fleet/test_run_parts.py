"""Pieces of the run: seeded streams, run ids, shared link, placement."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from fleet.run.ids import create_run_dir
from fleet.run.outputs import strip_wall_clock, write_json
from fleet.run.placement import start_poses
from fleet.run.seeds import STREAMS, RunRandom
from fleet.run.shared_link import SharedLink
from worlds import Obstacle, ObstacleKind, Pose2, World


def test_streams_are_reproducible_and_independent():
    a, b = RunRandom.from_seed(5), RunRandom.from_seed(5)
    for name in STREAMS:
        assert np.array_equal(getattr(a, name).random(4), getattr(b, name).random(4))
    c = RunRandom.from_seed(5)
    draws = {name: getattr(c, name).random(3).tolist() for name in STREAMS}
    assert len({tuple(v) for v in draws.values()}) == len(STREAMS)
    assert RunRandom.from_seed(6).lidar.random() != RunRandom.from_seed(5).lidar.random()
    with pytest.raises(ValueError, match="seed"):
        RunRandom.from_seed(-1)


def test_run_folders_never_overwrite(tmp_path):
    first = create_run_dir(tmp_path, None, "fig7", 0)
    second = create_run_dir(tmp_path, None, "fig7", 0)
    assert first != second and first.name.startswith("fig7-s0-")
    named = create_run_dir(tmp_path, "mine", "fig7", 0)
    (named / "summary.json").write_text("{}")
    with pytest.raises(ValueError, match="already holds a run"):
        create_run_dir(tmp_path, "mine", "fig7", 0)


def test_summary_json_is_compact_and_nan_free(tmp_path):
    p = tmp_path / "s.json"
    write_json(p, {"a": [1.0, math.nan], "b": {"c": np.float64(2.5), "d": np.arange(3)},
                   "wall_time_s": 1.0})
    text = p.read_text()
    assert '"a": [1.0, null]' in text and '"d": [0, 1, 2]' in text
    assert strip_wall_clock({"wall_time_s": 1, "x": 2}) == {"x": 2}


class _Pipe:
    def __init__(self, chunks):
        self.chunks = list(chunks)
        self.sent = []

    def send(self, data):
        self.sent.append(data)

    def recv(self):
        return self.chunks.pop(0) if self.chunks else b""


def test_shared_link_gives_every_end_a_copy():
    pipe = _Pipe([b"ab", b"c"])
    hub = SharedLink(pipe)
    e1, e2 = hub.end(), hub.end()
    assert hub.pump() == 2 and hub.pump() == 1 and hub.pump() == 0
    assert e1.recv() == b"abc" and e2.recv() == b"abc" and e1.recv() == b""
    e2.send(b"z")
    assert pipe.sent == [b"z"]


def test_extra_robots_are_placed_clear_of_obstacles_and_each_other():
    box = Obstacle("b", ObstacleKind.BOX, shapely.box(-0.5, -0.5, 0.5, 0.5))
    world = World("w", (-2.0, -2.0, 2.0, 2.0), (box,), (Pose2(-1.5, -1.5),))
    poses = start_poses(world, 6, 0.2, np.random.default_rng(3), body=None)
    assert poses[0] == Pose2(-1.5, -1.5)
    free = world.free_space().buffer(-0.2)
    assert all(shapely.contains_xy(free, p.x, p.y) for p in poses)
    d = [math.hypot(a.x - b.x, a.y - b.y) for i, a in enumerate(poses) for b in poses[i + 1:]]
    assert min(d) >= 0.4
    assert start_poses(world, 6, 0.2, np.random.default_rng(3), body=None) == poses
    assert start_poses(world, 6, 0.2, np.random.default_rng(4), body=None) != poses
    with pytest.raises(ValueError, match="holds at most"):
        start_poses(world, 200, 0.2, np.random.default_rng(3), body=None)
