"""Each kind of loader problem names the file, the line and the key."""

from __future__ import annotations

import math
import re

import pytest

import worlds
from worlds.loader import parse_world

PROBLEM = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+): (?P<key>[^:]+): (?P<msg>.+)$")

GOOD = """domain = [-1, -1, 1, 1]
[[obstacles]]
kind = "circle"
center = [0.0, 0.0]
radius = 0.2
[[starts]]
x = -0.8
y = -0.8
"""


def _problems(tmp_path, text, name="w.toml"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(worlds.WorldError) as info:
        worlds.load_world(path)
    out = []
    for p in info.value.problems:
        m = PROBLEM.match(p)
        assert m, p
        assert m["file"].endswith(name)
        out.append((int(m["line"]), m["key"], m["msg"]))
    return out, info.value


def test_good_world_scaled(tmp_path):
    (tmp_path / "g.toml").write_text(GOOD)
    w = worlds.load_world(tmp_path / "g.toml")
    assert w.name == "g" and w.scale == 2.0
    assert w.obstacles[0].circle == (0.0, 0.0, 0.4)
    assert (w.starts[0].x, w.starts[0].y) == (-1.6, -1.6)


@pytest.mark.parametrize("text, line, key, words", [
    ("colour = 1\n" + GOOD, 1, "colour", "unknown key"),
    (GOOD.replace("radius = 0.2", "radius = 0.2\nradus = 3"), 6, "obstacles[0].radus", "unknown key"),
    (GOOD.replace("radius = 0.2", 'radius = "x"'), 5, "obstacles[0].radius", "expected a number"),
    (GOOD.replace("x = -0.8", "x = [1]"), 7, "starts[0].x", "expected a number"),
    (GOOD.replace("radius = 0.2\n", ""), 2, "obstacles[0].radius", "missing"),
    (GOOD.replace("domain = [-1, -1, 1, 1]\n", ""), 1, "domain", "missing"),
    (GOOD.replace("radius = 0.2", "radius = nan"), 5, "obstacles[0].radius", "finite"),
    (GOOD.replace("center = [0.0, 0.0]", "center = [0.0, -inf]"), 4, "obstacles[0].center[1]", "finite"),
    (GOOD.replace("radius = 0.2", "radius = -0.2"), 5, "obstacles[0].radius", "> 0"),
    (GOOD.replace('kind = "circle"', 'kind = "blob"'), 3, "obstacles[0].kind", "must be one of"),
    (GOOD.replace("x = -0.8", "x = 0.05").replace("y = -0.8", "y = 0.0"), 6, "starts[0]", "inside obstacle"),
    (GOOD.replace("x = -0.8", "x = 1.5"), 6, "starts[0]", "outside the domain"),
    (GOOD.replace("x = -0.8", "x = -0.25").replace("y = -0.8", "y = 0.0"), 6, "starts[0]", "0.100 m from obstacle"),
    (GOOD + "[[starts]]\nx = -0.75\ny = -0.8\n", 9, "starts[1]", "overlaps starts[0]"),
    ("target = [0.0, 0.1]\n" + GOOD, 1, "target", "inside obstacle"),
    (GOOD.replace("domain = [-1, -1, 1, 1]", "domain = [1, -1, -1, 1]"), 1, "domain", "xmin < xmax"),
    (GOOD.replace("[[starts]]", '[[obstacles]]\nkind = "polygon"\npoints = [[0.5, 0.5], [0.9, 0.9], [0.9, 0.5], [0.5, 0.9]]\n[[starts]]'),
     8, "obstacles[1].points", "not simple"),
    ("disjoint = true\n" + GOOD.replace("[[starts]]", '[[obstacles]]\nkind = "box"\ncenter = [0.3, 0]\nsize = [0.3, 0.3]\n[[starts]]'),
     7, "obstacles[1]", "overlaps obstacles[0]"),
    (GOOD.replace("center = [0.0, 0.0]", "center = [0.9, 0.0]"), 2, "obstacles[0]", "outside the domain"),
    (GOOD.replace("x = -0.8", "x = = 1"), 7, "(syntax)", "Invalid"),
    ("origin = [91.0, 0.0]\n" + GOOD, 1, "origin", "latitude must be in [-90, 90]"),
    ("origin = [10.0, 190.0, 3.0]\n" + GOOD, 1, "origin", "longitude must be in [-180, 180]"),
    ("origin = [10.0]\n" + GOOD, 1, "origin", "expected [lat_deg, lon_deg]"),
    # absurd values: located problems, never a traceback from the geometry code
    (GOOD.replace("radius = 0.2", "radius = 1e20"), 5, "obstacles[0].radius", "far beyond the world"),
    ("scale = 1e308\n" + GOOD, 1, "scale", "must be <= 1000"),
    (GOOD.replace("domain = [-1, -1, 1, 1]", "domain = [-1e6, -1e6, 1e6, 1e6]"), 1, "domain",
     "within 100 m"),
    (GOOD.replace("center = [0.0, 0.0]", "center = [1e300, 0.0]"), 4, "obstacles[0].center", "far beyond"),
    (GOOD.replace("x = -0.8", "x = -1e300"), 6, "starts[0]", "far outside the world"),
    (GOOD.replace('kind = "circle"\ncenter = [0.0, 0.0]\nradius = 0.2',
                  'kind = "box"\ncenter = [0.0, 0.0]\nsize = [1e30, 0.1]'), 5, "obstacles[0].size", "far beyond"),
    (GOOD.replace('kind = "circle"\ncenter = [0.0, 0.0]\nradius = 0.2',
                  'kind = "polygon"\npoints = [[0, 0], [1e30, 0], [0, 0.1]]'), 4, "obstacles[0].points", "far beyond"),
    (GOOD.replace('kind = "circle"\ncenter = [0.0, 0.0]\nradius = 0.2',
                  'kind = "spiral"\ncenter = [0.0, 0.0]\nr_inner = 0.1\nr_outer = 0.5\nturns = 1e9\nthickness = 0.01'),
     7, "obstacles[0].turns", "must be <= 1000"),
    ('domain = [-1, -1, 1, 1]\n[generator]\nkind = "random"\nseed = 1\ncount = 1000000\n'
     'size_range = [0.1, 0.2]\nmin_gap = 0.05\n', 5, "generator.count", "must be <= 1000"),
])
def test_each_problem_names_file_line_key(tmp_path, text, line, key, words):
    problems, err = _problems(tmp_path, text)
    assert (line, key) in [(p[0], p[1]) for p in problems], problems
    msg = next(p[2] for p in problems if (p[0], p[1]) == (line, key))
    assert words in msg
    assert isinstance(err, ValueError)


def test_a_world_with_an_absurd_radius_is_one_line_and_exit_2_for_every_verb(tmp_path, capsys):
    from fleet.cli import main

    bad = tmp_path / "big.toml"
    bad.write_text(GOOD.replace("radius = 0.2", "radius = 1e20"))
    assert main(["worlds", "check", str(bad)]) != 0
    out = capsys.readouterr()
    assert [PROBLEM.match(line)["key"] for line in out.out.strip().splitlines()] == ["obstacles[0].radius"]
    for argv in (["worlds", "show", str(bad)], ["run", "--world", str(bad), "--out", str(tmp_path / "o")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and PROBLEM.match(err[0].split("error: ", 1)[1]), err
        assert "obstacles[0].radius" in err[0]
    assert not (tmp_path / "o").exists()  # nothing ran: no run folder


def test_fig5_at_a_seed_is_a_world_for_every_verb(capsys):
    from fleet.cli import main
    from fleet.run import resolve_world

    assert worlds.load_world("fig5@3") == worlds.fig5_world(3) == resolve_world("fig5@3")
    assert main(["worlds", "show", "fig5@3"]) == 0
    assert "fig5" in capsys.readouterr().out
    with pytest.raises(worlds.WorldError, match="only fig5@<seed>"):
        worlds.load_world("fig6@3")


def test_the_geodetic_origin_is_read_or_defaults_to_a_real_place(tmp_path):
    (tmp_path / "o.toml").write_text("origin = [48.2082, 16.3738, 190.5]\n" + GOOD)
    assert worlds.load_world(tmp_path / "o.toml").geodetic_origin == (48.2082, 16.3738, 190.5)
    (tmp_path / "p.toml").write_text("origin = [-33.8568, 151.2153]\n" + GOOD)
    assert worlds.load_world(tmp_path / "p.toml").origin == (-33.8568, 151.2153, 0.0)
    (tmp_path / "q.toml").write_text(GOOD)
    default = worlds.load_world(tmp_path / "q.toml").geodetic_origin
    assert default == worlds.DEFAULT_ORIGIN and abs(default[0]) > 1 and abs(default[1]) > 1


def test_all_problems_reported_and_summarised(tmp_path):
    text = 'colour = 1\nscale = "2"\ndomain = [-1, -1, 1, 1]\n[[starts]]\nx = nan\ny = 0\n'
    problems, err = _problems(tmp_path, text)
    assert [(p[0], p[1]) for p in problems] == [(1, "colour"), (2, "scale"), (5, "starts[0].x")]
    assert str(err) == err.problems[0] + " (and 2 more)"


def test_curve_kinds_and_their_problems(tmp_path):
    spiral = GOOD.replace("[[starts]]", """[[obstacles]]
kind = "spiral"
center = [0.5, 0.5]
r_inner = 0.05
r_outer = 0.3
turns = 2
thickness = 0.2
[[starts]]""")
    problems, _ = _problems(tmp_path, spiral)
    assert (12, "obstacles[1].thickness") in [(p[0], p[1]) for p in problems]
    star = GOOD.replace("radius = 0.2", "radius = 0.2\n", 1).replace('kind = "circle"', 'kind = "star"').replace(
        "radius = 0.2\n", "radius = 0.2\ncos = [0.0, 0.0, 0.3]")
    problems, _ = _problems(tmp_path, star)
    assert problems[0][:2] == (6, "obstacles[0].cos") and "not star-shaped" in problems[0][2]
    wall = GOOD.replace("[[starts]]", '[[obstacles]]\nkind = "wall"\npoints = [[0.5, 0.5], [0.5, 0.5]]\nthickness = 0.02\n[[starts]]')
    problems, _ = _problems(tmp_path, wall)
    assert problems[0][:2] == (8, "obstacles[1].points[1]")


def test_unknown_reference():
    with pytest.raises(worlds.WorldError, match=r"^nope:0: \(file\): no such file or library world"):
        worlds.load_world("nope")


def test_yaw_wrapped_and_kinds_built(tmp_path):
    text = """domain = [-1, -1, 1, 1]
scale = 1.0
[[obstacles]]
kind = "wall"
points = [[-0.5, 0.5], [0.5, 0.5], [0.5, 0.0]]
thickness = 0.1
[[obstacles]]
kind = "box"
center = [-0.5, -0.5]
size = [0.2, 0.1]
angle_deg = 90
[[starts]]
x = 0.0
y = -0.2
yaw_deg = 190
"""
    (tmp_path / "k.toml").write_text(text)
    w = worlds.load_world(tmp_path / "k.toml")
    assert w.starts[0].yaw == pytest.approx(math.radians(-170), abs=1e-12)
    wall, box = w.obstacles
    assert wall.geometry.area == pytest.approx(0.1 * (1.0 + 0.5), abs=1e-9)  # flat ends, mitred corner
    x0, y0, x1, y1 = box.geometry.bounds
    assert (x1 - x0, y1 - y0) == pytest.approx((0.1, 0.2), abs=1e-12)


def test_generator_cannot_mix_with_obstacles(tmp_path):
    text = GOOD.replace("[[starts]]", '[generator]\nkind = "fig5"\nseed = 1\n[[starts]]')
    problems, _ = _problems(tmp_path, text)
    assert (6, "generator") in [(p[0], p[1]) for p in problems]


def test_random_generator_section(tmp_path):
    text = """domain = [-1, -1, 1, 1]
[generator]
kind = "random"
seed = 4
count = 5
size_range = [0.15, 0.25]
min_gap = 0.25
n_starts = 2
"""
    (tmp_path / "r.toml").write_text(text)
    w = worlds.load_world(tmp_path / "r.toml")
    assert len(w.obstacles) == 5 and len(w.starts) == 2 and w.disjoint is False
    again = worlds.load_world(tmp_path / "r.toml")
    assert all(a.geometry.equals_exact(b.geometry, 0) for a, b in zip(w.obstacles, again.obstacles))
