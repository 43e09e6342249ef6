"""The ``fleet`` verbs this package owns: help, one-line usage errors, a real run."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.cli import VERBS, main

SMALL = "fig8"  # four circles, three observers: a short run (two steps each)


@pytest.mark.parametrize("verb", VERBS)
def test_help_works_for_every_verb(verb, capsys):
    with pytest.raises(SystemExit) as exc:
        main([verb, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: fleet {verb}")


def _bad_world(tmp_path: Path) -> str:
    p = tmp_path / "broken.toml"
    p.write_text("name = \"broken\"\n[domain\nxmin = 0\n")
    return str(p)


BAD = [
    (["run", "--robots", "0"], "robots"),
    (["run", "--loss", "1.5"], "loss"),
    (["run", "--world", "nosuch"], "nosuch"),
    (["run", "--world", "<bad>"], "broken.toml"),
    (["run", "--max-sim-time", "-1"], "max_sim_time"),
    (["run", "--latency", "nan"], "latency"),
    (["run", "--seed", "-3"], "seed"),
    (["run", "--lidar-decimation", "0"], "lidar-decimation"),
    (["run", "--run-id", "../up"], "run-id"),
    (["run", "--robots", "two"], "invalid int value"),
    (["run", "--mode", "parallel"], "invalid choice"),
    (["run", "--config", "<missing>"], "cannot read config"),
    (["sweep", "--address", "auto"], "use it with --backend ray"),
    (["sweep", "--seeds", "9:3"], "seeds"),
    (["sweep", "--jobs", "0"], "--jobs"),
    (["reproduce", "fig99"], "unknown experiment"),
    (["run", "--connect", "localhost:9876"], "--connect must be a rerun viewer URL"),
    (["run", "--world", "fig8", "--planner", "target"], "has no target"),
    (["vehicles", "--serve", "nonsense:xx"], "cannot open link"),
    (["vehicles", "--serve", "udpout:127.0.0.1:9", "--speed", "0"], "--speed"),
    (["run", "--world", "fig1", "--gui"], "DISPLAY is not set"),
    (["vehicles", "--serve", "udpout:127.0.0.1:9", "--gui"], "DISPLAY is not set"),
    (["station", "--connect", "udpin:127.0.0.1:9"], "give --world"),
    (["station", "--connect", "udpin:127.0.0.1:9", "--arena", "1,2"], "--arena"),
]


@pytest.mark.parametrize(("argv", "words"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_is_one_stderr_line_and_exit_2(argv, words, tmp_path, capsys, monkeypatch):
    if "--gui" in argv and not sys.platform.startswith("linux"):
        pytest.skip("the display check is the Linux (X11) one")
    monkeypatch.delenv("DISPLAY", raising=False)  # no window opens, whatever the machine
    argv = [a.replace("<bad>", _bad_world(tmp_path)).replace(
        "<missing>", str(tmp_path / "missing.toml")) for a in argv]
    argv = argv + ["--out", str(tmp_path / "logs")] if argv[0] in ("run", "sweep") else argv
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2
    assert len(lines) == 1, captured.err
    assert words in lines[0]
    assert lines[0].startswith(f"fleet {argv[0]}")
    assert not (tmp_path / "logs").exists() or not any((tmp_path / "logs").iterdir())


def test_fleet_run_prints_a_summary_and_writes_the_folder(tmp_path, capsys):
    code = main(["run", "--world", SMALL, "--out", str(tmp_path), "--run-id", "cli",
                 "--no-record", "--seed", "2"])
    out = capsys.readouterr().out
    assert code == 0
    assert out.splitlines()[0] == "run cli: finished"
    assert "boundary coverage" in out and "fleet view" not in out
    s = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert s["seed"] == 2 and s["ended"] == "finished"


def test_console_script_bad_flag_in_a_real_subprocess(tmp_path):
    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    assert exe is not None, "the fleet console script is not installed"
    proc = subprocess.run([exe, "run", "--robots", "0", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["fleet run: error: robots must be in [1, 254], got 0"]
    assert proc.stdout == ""


def test_a_bad_origin_flag_is_one_line_and_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "--origin", "91,0"])
    assert info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--origin" in err[0] and "latitude" in err[0]
