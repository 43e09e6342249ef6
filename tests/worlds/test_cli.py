"""``fleet worlds``: list, show (with a PNG), check (the bad-world fixtures), help."""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

import worlds
from fleet.cli import main

BAD = sorted((Path(__file__).parents[1] / "data" / "bad_worlds").glob("*.toml"))
EXPECT = re.compile(r"^# expect: (\d+) (\S+)$", re.M)
PROBLEM = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+): (?P<key>[^:]+): .+$")


def test_enough_bad_worlds():
    assert len(BAD) >= 8


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_check_rejects_each_bad_world_one_line_per_problem(path, capsys):
    expected = sorted((int(line), key) for line, key in EXPECT.findall(path.read_text()))
    assert expected, f"{path.name} lists no expected problems"
    assert main(["worlds", "check", str(path)]) == 2
    out = capsys.readouterr().out.splitlines()
    got = []
    for line in out:
        m = PROBLEM.match(line)
        assert m, line
        assert Path(m["file"]).name == path.name
        got.append((int(m["line"]), m["key"]))
    assert sorted(got) == expected


def test_check_good_files_exit_zero(capsys):
    assert main(["worlds", "check", "fig7", "platform"]) == 0
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count(": ok") == 2


def test_check_mixed_reports_only_the_bad(capsys):
    assert main(["worlds", "check", "fig8", str(BAD[0])]) == 2
    lines = capsys.readouterr().out.splitlines()
    assert lines and all(Path(PROBLEM.match(l)["file"]).name == BAD[0].name for l in lines)


def test_console_script_subprocess():
    exe = shutil.which("fleet") or str(Path(sys.executable).with_name("fleet"))
    bad = [str(p) for p in BAD[:2]]
    proc = subprocess.run([exe, "worlds", "check", *bad], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    n_expected = sum(len(EXPECT.findall(Path(p).read_text())) for p in bad)
    assert len(proc.stdout.splitlines()) == n_expected


def test_show_unknown_world_one_line_exit_2(capsys):
    assert main(["worlds", "show", "no_such_world"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such file or library world" in err[0]


def test_show_writes_png(tmp_path, capsys):
    png = tmp_path / "fig7.png"
    assert main(["worlds", "show", "fig7", "--png", str(png), "--size", "600"]) == 0
    out = capsys.readouterr().out
    assert "u_shape" in out and "starts 2" in out
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (600, 600)
    assert len(data) > 5000  # a drawing, not an empty canvas


def test_show_png_keeps_aspect(tmp_path, capsys):
    png = tmp_path / "p.png"
    assert main(["worlds", "show", "platform", "--png", str(png)]) == 0
    width, height = struct.unpack(">II", png.read_bytes()[16:24])
    assert width == 800 and height == pytest.approx(800 * 1.52 / 2.44, abs=2)


def test_list_names_every_library_world(capsys):
    assert main(["worlds", "list"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert names == worlds.library_names()


@pytest.mark.parametrize("argv", [["worlds", "--help"], ["worlds", "check", "--help"],
                                  ["worlds", "show", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: fleet worlds")
    assert ("list" in out and "check" in out) if argv[-2] == "worlds" else "PATH" in out
