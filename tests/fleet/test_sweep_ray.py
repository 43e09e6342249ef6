"""``fleet sweep --backend ray``: the same rows and run folders as the local backend,
failed tasks as failed rows, a node with other code refused, bad addresses refused fast."""

from __future__ import annotations

import json
import socket

import pytest
import ray

from fleet.cli import main
from fleet.config import RunConfig, config_to_toml
from fleet.run import strip_wall_clock
from fleet.sweep import run_sweep
from fleet.sweep_ray import RayBackend, code_fingerprint, run_packed, source_digest, unpack_run
from tests.fleet.sweep_support import SMALL, stopped_sweep, table

BASE = RunConfig(world=SMALL, lidar="rplidar", max_steps=2)


def _packets(run_dir):
    from fleet.recording.tlog_read import read_tlog

    return [(r.us, bytes(r.msg.get_msgbuf())) for r in read_tlog(run_dir / "telemetry.tlog")]


def _folder(path):
    return {p.relative_to(path).as_posix(): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def test_ray_sweep_gives_the_local_sweeps_rows_and_files(tmp_path):
    """The sweep starts its own Ray instance and stops it."""
    if ray.is_initialized():  # a session left by another module: this test needs none
        ray.shutdown()
    on_ray = run_sweep(BASE, [2, 1], jobs=2, out_dir=tmp_path, sweep_id="ray", backend="ray")
    assert not ray.is_initialized()
    local = run_sweep(BASE, [2, 1], jobs=1, out_dir=tmp_path, sweep_id="local")
    strip = ("wall_time_s",)
    assert [{k: v for k, v in r.items() if k not in strip} for r in on_ray.rows] == \
        [{k: v for k, v in r.items() if k not in strip} for r in local.rows]
    assert [r["ended"] for r in on_ray.rows] == ["step_cap", "step_cap"]  # 2 steps each: not failed
    assert all(r["steps_total"] >= 4 for r in on_ray.rows)
    for r in on_ray.rows:
        a = _folder(on_ray.sweep_dir / "runs" / r["run_id"])
        b = _folder(local.sweep_dir / "runs" / r["run_id"])
        assert sorted(a) == sorted(b) == ["config.toml", "summary.json", "telemetry.tlog"]
        assert a["config.toml"] == b["config.toml"]
        # the same packets; the stamps start at each run's own start time
        pa, pb = (_packets(sweep.sweep_dir / "runs" / r["run_id"]) for sweep in (on_ray, local))
        assert [p for _, p in pa] == [p for _, p in pb] and len({u - v for (u, _), (v, _) in zip(pa, pb)}) == 1
        sa, sb = json.loads(a["summary.json"]), json.loads(b["summary.json"])
        assert strip_wall_clock(sa) == strip_wall_clock(sb)
        assert sa["run_dir"] == str(on_ray.sweep_dir / "runs" / r["run_id"])
    assert table(on_ray.csv_path) == table(local.csv_path)


def test_a_node_with_other_code_refuses_the_run(tmp_path):
    row, files = run_packed(config_to_toml(BASE.replace(seed=7)), False, "0.0.0+000000000000")
    assert files == {}
    assert row["seed"] == 7 and row["run_id"] == "s7"
    assert row["ended"].startswith("failed: node ")
    assert f"horizon-fleet {code_fingerprint()}, the driver 0.0.0+000000000000" in row["ended"]


def test_the_fingerprint_follows_the_sources_only(tmp_path):
    for where in ("a", "b"):  # one tree installed in two places
        (tmp_path / where / "pkg" / "sub").mkdir(parents=True)
        (tmp_path / where / "pkg" / "mod.py").write_text("X = 1\n")
        (tmp_path / where / "pkg" / "sub" / "world.toml").write_text("name = 'w'\n")
    a, b = tmp_path / "a" / "pkg", tmp_path / "b" / "pkg"
    first = source_digest({"pkg": a})
    assert source_digest({"pkg": b}) == first
    (a / "mod.cpython-311.pyc").write_bytes(b"\x00cache")
    assert source_digest({"pkg": a}) == first
    (a / "sub" / "world.toml").write_text("name = 'v'\n")
    assert source_digest({"pkg": a}) != first
    assert source_digest({"other": b}) != first  # the package name counts too
    version, _, digest = code_fingerprint().partition("+")
    assert version and len(digest) == 12


def test_unpack_points_the_summary_at_the_drivers_folder(tmp_path):
    summary = json.dumps({"seed": 3, "run_dir": "/elsewhere/s3"}).encode()
    dest = unpack_run(tmp_path, "s3", {"summary.json": summary, "sub/x.bin": b"\x00\x01"})
    assert json.loads((dest / "summary.json").read_text())["run_dir"] == str(tmp_path / "s3")
    assert (dest / "sub" / "x.bin").read_bytes() == b"\x00\x01"
    for bad in ("../escape", "/abs/path", "a/../../b"):
        with pytest.raises(ValueError, match="outside its folder"):
            unpack_run(tmp_path, "s4", {"summary.json": summary, bad: b""})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s3"]  # no half folder, no leftovers


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(("address", "message"), [
    ("127.0.0.1:{port}", "cannot reach the Ray cluster at 127.0.0.1:"),
    ("ray://127.0.0.1:{port}", "cannot reach the Ray cluster at ray://127.0.0.1:"),
    ("no-port", "use auto, host:port or ray://host:port"),
    ("host:99999", "use auto, host:port or ray://host:port"),
])
def test_a_bad_address_is_one_line_and_makes_no_folder(tmp_path, capsys, address, message):
    address = address.format(port=_closed_port())
    code = main(["sweep", "--world", SMALL, "--seeds", "0:2", "--backend", "ray", "--address", address,
                 "--out", str(tmp_path / "logs")])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and message in err
    assert not (tmp_path / "logs").exists() or not any((tmp_path / "logs").iterdir())


def test_without_ray_installed_the_backend_is_a_usage_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "ray", None)
    code = main(["sweep", "--world", SMALL, "--seeds", "0:2", "--backend", "ray", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "pip install 'horizon-fleet[ray]'" in err
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def ray_session():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="error")
    yield
    ray.shutdown()


def test_a_task_that_raises_is_a_failed_row_and_the_others_finish(ray_session, tmp_path):
    texts = {0: config_to_toml(BASE.replace(seed=0)), 1: "[run\nseed = "}
    rows = {}
    with RayBackend(jobs=2) as backend:
        backend.run(texts, tmp_path, False, rows.__setitem__)
    assert ray.is_initialized()  # the caller's session is left open
    assert rows[0]["ended"] == "step_cap" and rows[0]["steps_total"] >= 4
    assert rows[1]["ended"].startswith("failed: ValueError: sweep: not valid TOML")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s0"]


def test_in_flight_tasks_stay_within_jobs(ray_session, tmp_path):
    texts = {s: config_to_toml(BASE.replace(seed=s, max_steps=1)) for s in range(3)}
    seen = []

    class Counting(RayBackend):
        def run(self, texts, runs_dir, record, emit):
            real_wait = ray.wait

            def wait(refs, num_returns=1):
                seen.append(len(refs))
                return real_wait(refs, num_returns=num_returns)

            ray.wait, saved = wait, ray.wait
            try:
                super().run(texts, runs_dir, record, emit)
            finally:
                ray.wait = saved

    rows = {}
    with Counting(jobs=1) as backend:
        backend.run(texts, tmp_path, False, rows.__setitem__)
    assert seen == [1, 1, 1]
    assert sorted(rows) == [0, 1, 2]


def test_an_address_with_ray_already_initialised_is_refused(ray_session):
    with pytest.raises(ValueError, match="already initialised"):
        with RayBackend(address="auto"):
            pass


def test_a_stopped_ray_sweep_keeps_every_finished_run(ray_session, tmp_path):
    first, rows, finished = stopped_sweep(tmp_path, 12, backend="ray")
    assert ray.is_initialized()
    assert first in finished
    assert sum(r["ended"] == "interrupted" for r in rows) >= 12 - 2  # 2 in flight at most
    folders = {int(p.name[1:]) for p in (tmp_path / "cut" / "runs").iterdir()}
    assert folders == finished  # a run's files arrive with its row, and only then


def test_a_recorded_run_comes_back_with_the_same_recording(ray_session, tmp_path):
    from fleet.recording.readback import summarize

    base = RunConfig(world=SMALL, max_steps=2)
    on_ray = run_sweep(base, [3], out_dir=tmp_path, sweep_id="ray", backend="ray", record=True)
    local = run_sweep(base, [3], out_dir=tmp_path, sweep_id="local", record=True)
    a, b = (summarize(r.sweep_dir / "runs" / "s3" / "recording.rrd") for r in (on_ray, local))
    assert sum(a["vantage_steps"].values()) >= 2 and a["rows"] > 0
    assert a["content_hash"] == b["content_hash"]  # the same content, shipped back whole
