"""The dispatcher's own promises: one line and exit 2 for mistakes, quiet on a closed pipe."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.cli import VERBS, main


def test_unknown_verb_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["fly"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fly" in err[0]


@pytest.mark.parametrize("verb", VERBS)
def test_every_verb_has_help(verb: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main([verb, "--help"])
    assert exc.value.code == 0
    assert f"fleet {verb}" in capsys.readouterr().out


def test_closed_pipe_ends_quietly() -> None:
    exe = shutil.which("fleet", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("the fleet console script is not installed")
    proc = subprocess.Popen([exe, "worlds", "list"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before the first line
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert err == ""
    assert proc.returncode == 141


@pytest.mark.parametrize("argv", [
    ["worlds", "show", "fig7", "--png", "{dir}"],
    ["worlds", "show", "fig7", "--png", "{file}/x.png"],
    ["run", "--world", "fig6", "--record", "{dir}", "--out", "{dir}"],
    ["run", "--world", "{dir}"],
    ["vehicles", "--world", "fig6", "--serve", "udpout:127.0.0.1:99999"],
])
def test_path_and_value_mistakes_are_one_line(argv: list[str], tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    folder = tmp_path / "adir"
    folder.mkdir()
    afile = tmp_path / "afile"
    afile.write_text("")
    args = [a.format(dir=folder, file=afile) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"fleet {argv[0]}: error:"), err
