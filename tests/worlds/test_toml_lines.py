"""Line numbers of TOML keys, tables and array elements."""

from __future__ import annotations

import tomllib

from worlds.toml_lines import format_path, key_lines, line_of

TEXT = '''# comment with [brackets] and key = value
name = "a # not a comment [x]"
note = """two
lines with [[fake]] = table"""
domain = [-1, -1,   # trailing comment
  1, 1]
[[obstacles]]
kind = 'literal ]'
points = [
  [0, 0],
  [1, 0], [1, 1],
]
[[obstacles]]
center = { x = 1, y = 2 }
"quoted key" = 3
[generator]
seed = 3
'''


def test_key_lines():
    tomllib.loads(TEXT)  # the scanner only sees accepted documents
    lines = key_lines(TEXT)
    assert lines[("name",)] == 2
    assert lines[("note",)] == 3
    assert lines[("domain",)] == 5 and lines[("domain", 2)] == 6
    assert lines[("obstacles", 0)] == 7 and lines[("obstacles", 0, "kind")] == 8
    assert lines[("obstacles", 0, "points", 0)] == 10
    assert lines[("obstacles", 0, "points", 2)] == 11 and lines[("obstacles", 0, "points", 2, 1)] == 11
    assert lines[("obstacles", 1)] == 13 and lines[("obstacles", 1, "center", "y")] == 14
    assert lines[("obstacles", 1, "quoted key")] == 15
    assert lines[("generator", "seed")] == 17
    assert ("fake",) not in lines


def test_line_of_falls_back_to_ancestor():
    lines = key_lines(TEXT)
    assert line_of(lines, ("obstacles", 1, "radius")) == 13
    assert line_of(lines, ("nothing",)) == 1


def test_format_path():
    assert format_path(("obstacles", 2, "points", 3, 0)) == "obstacles[2].points[3][0]"
    assert format_path(()) == "(top)"
