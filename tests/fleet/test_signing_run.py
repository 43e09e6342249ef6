"""``--signing-key`` end to end: a signed run explores as an unsigned one does, and a key file
that others can read, or that is missing, is one line and exit 2."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from fleet.cli import main


def _key(tmp_path: Path, mode: int) -> Path:
    key = tmp_path / "fleet.key"
    key.write_bytes(bytes(range(32)))
    os.chmod(key, mode)
    return key


def _run(tmp_path: Path, run_id: str, *extra: str) -> dict:
    code = main(["run", "--world", "fig6", "--out", str(tmp_path), "--run-id", run_id,
                 "--no-record", "--max-steps", "6", *extra])
    assert code == 0
    return json.loads((tmp_path / run_id / "summary.json").read_text())


def test_signed_run_takes_the_same_steps_as_unsigned(tmp_path: Path) -> None:
    key = _key(tmp_path, 0o600)
    signed = _run(tmp_path, "signed", "--signing-key", str(key))
    plain = _run(tmp_path, "plain")
    assert signed["ended"] == plain["ended"]
    assert signed["steps"] == plain["steps"]
    for a, b in zip(signed["final_poses"], plain["final_poses"]):
        assert a == pytest.approx(b, abs=1e-9)


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604])
def test_a_key_others_can_read_is_refused(tmp_path: Path, mode: int,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    key = _key(tmp_path, mode)
    code = main(["run", "--world", "fig6", "--out", str(tmp_path), "--signing-key", str(key)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "chmod 600" in err[0] and str(key) in err[0]
    assert not any(p.is_dir() for p in tmp_path.iterdir())  # no half-made run folder


def test_a_missing_key_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "--world", "fig6", "--out", str(tmp_path),
                 "--signing-key", str(tmp_path / "none.key")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "none.key" in err[0]
