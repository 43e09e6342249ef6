"""``fleet sweep``: seed parsing, worker fan-out, merged table in seed order."""

from __future__ import annotations

import csv
import json
import os
import shutil

import pyarrow.parquet as pq
import pytest

from fleet.cli import main
from fleet.config import RunConfig
from fleet.sweep import parse_seeds, resume_sweep, run_sweep
from fleet.sweep_table import COLUMNS, SCHEMA, write_results
from tests.fleet.sweep_support import SMALL, stopped_sweep, table



@pytest.mark.parametrize(
    ("text", "seeds"),
    [("0:3", [0, 1, 2]), ("5", [5]), ("1,4,2", [1, 4, 2]), ("0:2,10", [0, 1, 10])],
)
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a", "3:3", "-1", "1,1", "0:2,1", "1:2:3"])
def test_parse_seeds_rejects(text):
    with pytest.raises(ValueError, match="seed"):
        parse_seeds(text)


def test_sweep_on_two_workers_matches_single_runs(tmp_path):
    from multiprocessing import resource_tracker

    from tests.fleet.sweep_support import children

    resource_tracker._resource_tracker._stop()  # one an earlier test left (not a sweep's)
    base = RunConfig(world=SMALL, lidar="rplidar", max_steps=4)
    pooled = run_sweep(base, [2, 1], jobs=2, out_dir=tmp_path, sweep_id="pooled")
    # the finished sweep leaves no child behind: no worker, no resource tracker
    assert [c for c in children(os.getpid()) if "multiprocessing" in c[1]] == []
    inline = run_sweep(base, [1], jobs=1, out_dir=tmp_path, sweep_id="inline")
    assert [r["seed"] for r in pooled.rows] == [2, 1]
    strip = ("wall_time_s",)
    assert {k: v for k, v in pooled.rows[1].items() if k not in strip} == \
        {k: v for k, v in inline.rows[0].items() if k not in strip}
    assert pooled.rows[0]["map_mean_error_m"] != pooled.rows[1]["map_mean_error_m"]
    with pooled.csv_path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == COLUMNS
    assert [int(r["seed"]) for r in rows] == [2, 1]
    assert all(int(r["steps_max"]) <= 4 for r in rows)
    merged = json.loads(pooled.json_path.read_text())
    assert merged["runs"] == 2 and merged["failed"] == 0
    parquet = pq.read_table(pooled.parquet_path)
    assert parquet.schema == SCHEMA
    assert parquet.to_pylist() == [{k: r.get(k) for k in COLUMNS} for r in pooled.rows]
    for r in pooled.rows:  # every run left its own folder and summary
        s = json.loads((pooled.sweep_dir / "runs" / r["run_id"] / "summary.json").read_text())
        assert s["seed"] == r["seed"] and s["steps"]["total"] == r["steps_total"]


def test_sweep_cli(tmp_path, capsys):
    code = main(["sweep", "--world", SMALL, "--seeds", "0:2", "--jobs", "1", "--max-steps", "3",
                 "--out", str(tmp_path), "--sweep-id", "cli"])
    out = capsys.readouterr().out
    assert code == 0
    assert out.startswith("sweep cli: 2 runs")
    with (tmp_path / "cli" / "results.csv").open() as fh:
        cov = [100 * float(r["boundary_coverage"]) for r in csv.DictReader(fh)]
    assert f"  boundary coverage: min {min(cov):.1f} %, mean {sum(cov) / 2:.1f} %, max {max(cov):.1f} %\n" in out
    with (tmp_path / "cli" / "results.csv").open() as fh:
        assert [int(r["seed"]) for r in csv.DictReader(fh)] == [0, 1]


def test_an_interrupted_sweep_still_writes_its_table(tmp_path, capsys):
    """Ctrl-C after the first run: that run keeps its row, the others say interrupted;
    --resume then gives the table of a sweep never stopped."""
    def stop(row):
        raise KeyboardInterrupt

    base = RunConfig(world=SMALL, max_steps=2)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(base, [4, 5, 6], jobs=1, out_dir=tmp_path, sweep_id="cut", on_result=stop)
    rows = table(tmp_path / "cut" / "results.csv")
    assert [(int(r["seed"]), r["ended"]) for r in rows] == \
        [(4, "step_cap"), (5, "interrupted"), (6, "interrupted")]
    assert int(rows[0]["steps_total"]) >= 1
    merged = json.loads((tmp_path / "cut" / "results.json").read_text())
    assert (merged["runs"], merged["completed"], merged["interrupted"]) == (3, 1, 2)
    assert merged["ends"] == {"interrupted": 2, "step_cap": 1}
    assert sorted(p.name for p in (tmp_path / "cut" / "runs").iterdir()) == ["s4"]
    # The same --sweep-id again would overwrite it: refused, pointing to --resume.
    with pytest.raises(ValueError, match="already holds a sweep.*--resume"):
        run_sweep(base, [4, 5, 6], out_dir=tmp_path, sweep_id="cut")
    assert json.loads((tmp_path / "cut" / "results.json").read_text()) == merged
    (tmp_path / "cut" / "runs" / "s5").mkdir()  # a half-made folder of an interrupted run
    (tmp_path / "cut" / "runs" / "s5" / "summary.json").write_text('{"ended": "interrupted"}')
    capsys.readouterr()
    assert main(["sweep", "--resume", str(tmp_path / "cut"), "--jobs", "1"]) == 0
    assert capsys.readouterr().out.startswith("resumed 2 interrupted or lost run(s): 2 run again\nsweep cut: 3 runs")
    whole = run_sweep(base, [4, 5, 6], jobs=1, out_dir=tmp_path, sweep_id="whole")
    assert table(tmp_path / "cut" / "results.csv") == table(whole.csv_path)
    merged = json.loads((tmp_path / "cut" / "results.json").read_text())
    assert (merged["runs"], merged["interrupted"]) == (3, 0)
    assert [{k: v for k, v in r.items() if k != "wall_time_s"} for r in merged["rows"]] == \
        [{k: v for k, v in r.items() if k != "wall_time_s"} for r in whole.rows]
    for s in (4, 5, 6):
        summary = json.loads((tmp_path / "cut" / "runs" / f"s{s}" / "summary.json").read_text())
        assert summary["seed"] == s and summary["ended"] == "step_cap"
    before = (tmp_path / "cut" / "results.json").stat().st_mtime_ns
    again = resume_sweep(tmp_path / "cut")  # nothing left to run: nothing is rewritten
    assert [r["ended"] for r in again.rows] == ["step_cap"] * 3
    assert (tmp_path / "cut" / "results.json").stat().st_mtime_ns == before


def test_a_sweep_stopped_on_two_workers_keeps_every_finished_run(tmp_path):
    """The pool's stop: queued runs never start, runs that finished while it stopped keep
    their rows, and every row that says finished has its folder and summary."""
    first, rows, finished = stopped_sweep(tmp_path, 40)
    assert first in finished
    assert sum(r["ended"] == "interrupted" for r in rows) >= 1  # the queue was not run out
    folders = {int(p.name[1:]) for p in (tmp_path / "cut" / "runs").iterdir()}
    assert finished <= folders
    for s in folders:  # a run the stop cut short says so in its own summary
        summary = json.loads((tmp_path / "cut" / "runs" / f"s{s}" / "summary.json").read_text())
        assert summary["ended"] == ("step_cap" if s in finished else "interrupted")


def test_resume_refuses_what_is_not_a_stopped_sweep(tmp_path, capsys):
    with pytest.raises(ValueError, match="config.toml: no such file"):
        resume_sweep(tmp_path)
    (tmp_path / "config.toml").write_text('[run]\nworld = "fig8"\n')
    with pytest.raises(ValueError, match="results.json: no such file"):
        resume_sweep(tmp_path)
    for text in ("{", '{"seeds": [1, 2], "rows": [{"seed": 1, "ended": "completed"}]}', '{"rows": []}'):
        (tmp_path / "results.json").write_text(text)
        with pytest.raises(ValueError, match="results.json: not a sweep's results table"):
            resume_sweep(tmp_path)
    code = main(["sweep", "--resume", str(tmp_path), "--loss", "0.1", "--seeds", "0:3", "--record"])
    err = capsys.readouterr().err
    assert code == 2 and "drop --loss, --seeds, --record" in err and len(err.strip().splitlines()) == 1


def test_an_address_without_the_ray_backend_is_refused(tmp_path):
    with pytest.raises(ValueError, match="ray backend"):
        run_sweep(RunConfig(world=SMALL), [0], out_dir=tmp_path, address="auto")
    with pytest.raises(ValueError, match="backend must be one of local, ray"):
        run_sweep(RunConfig(world=SMALL), [0], out_dir=tmp_path, backend="slurm")
    assert list(tmp_path.iterdir()) == []


def test_the_parquet_table_keeps_its_types_when_no_run_finished(tmp_path):
    rows = [{"seed": 0, "run_id": "s0", "ended": "failed: ValueError: x"},
            {"seed": 1, "run_id": "s1", "ended": "interrupted"}]
    write_results(tmp_path, rows, [0, 1], record=False)
    parquet = pq.read_table(tmp_path / "results.parquet")
    assert parquet.schema == SCHEMA  # coverage and friends still float64, not null-typed
    assert parquet.column("ended").to_pylist() == ["failed: ValueError: x", "interrupted"]
    assert parquet.column("boundary_coverage").null_count == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv", "results.json", "results.parquet"]


def test_runs_lost_with_a_dead_worker_are_lost_rows_that_resume_runs(tmp_path, monkeypatch):
    import fleet.sweep
    from tests.fleet.sweep_support import run_or_die

    base = RunConfig(world=SMALL, max_steps=2)
    monkeypatch.setattr(fleet.sweep, "run_one", run_or_die)  # pickled by name: the workers run it
    broken = run_sweep(base, [0, 1, 2, 3], jobs=2, out_dir=tmp_path, sweep_id="broken")
    ended = {r["seed"]: r["ended"] for r in broken.rows}
    assert ended[1].startswith("lost: BrokenProcessPool")
    assert all(e == "step_cap" or e.startswith("lost: BrokenProcessPool") for e in ended.values())
    merged = json.loads(broken.json_path.read_text())
    assert merged["lost"] == sum(e.startswith("lost: ") for e in ended.values()) >= 1
    assert merged["failed"] == 0
    monkeypatch.undo()
    resumed = resume_sweep(broken.sweep_dir, jobs=2)
    whole = run_sweep(base, [0, 1, 2, 3], jobs=1, out_dir=tmp_path, sweep_id="whole")
    assert table(resumed.csv_path) == table(whole.csv_path)


def test_a_killed_sweep_resumes_from_its_run_folders(tmp_path, capsys):
    """A sweep killed outright (no chance to write its table) leaves the table it wrote at
    the start, every seed 'interrupted'; --resume takes the runs that had finished from
    their summaries and runs only the others."""
    seen = []

    def look(row):  # the table on disk while the sweep runs
        seen.append(json.loads((tmp_path / "k" / "results.json").read_text())["interrupted"])

    base = RunConfig(world=SMALL, max_steps=2)
    whole = run_sweep(base, [0, 1, 2], jobs=1, out_dir=tmp_path, sweep_id="k", on_result=look)
    assert seen == [3, 3, 3]  # listed from the start, rewritten only at the end
    before = table(whole.csv_path, drop=())
    data = json.loads(whole.json_path.read_text())  # as if killed before the end:
    data["rows"] = [{"seed": s, "run_id": f"s{s}", "ended": "interrupted"} for s in (0, 1, 2)]
    whole.json_path.write_text(json.dumps(data))
    (tmp_path / "k" / "runs" / "s2" / "summary.json").unlink()  # ... and seed 2's run with it
    capsys.readouterr()
    assert main(["sweep", "--resume", str(tmp_path / "k"), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("resumed 3 interrupted or lost run(s): 1 run again (1 crashed: a run "
                          "folder without its summary), 2 found finished in their folders"), out
    after = table(tmp_path / "k" / "results.csv", drop=())
    assert after[:2] == before[:2]  # taken from the summaries, wall times and all
    drop = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in (before[2], after[2])]
    assert drop[0] == drop[1] and after[2]["ended"] == "step_cap"  # seed 2 run again, same row


def test_a_run_folder_counts_as_finished_only_with_its_own_ended_summary(tmp_path):
    from fleet.sweep import finished_row

    done = run_sweep(RunConfig(world=SMALL, max_steps=2), [7], out_dir=tmp_path, sweep_id="one")
    folder = done.sweep_dir / "runs" / "s7"
    assert finished_row(folder, 7) == done.rows[0]
    assert finished_row(folder, 8) is None  # another seed's folder
    text = (folder / "summary.json").read_text()
    cases = {"interrupted": text.replace('"ended": "step_cap"', '"ended": "interrupted"'),
             "cut short": text[: len(text) // 2], "no steps": text.replace('"steps"', '"stepz"')}
    assert cases["interrupted"] != text and cases["no steps"] != text
    for name, broken in cases.items():
        (folder / "summary.json").write_text(broken)
        assert finished_row(folder, 7) is None, name
    assert finished_row(tmp_path / "nowhere", 7) is None


def test_a_sweep_killed_while_its_workers_start_leaves_none_and_resumes(tmp_path):
    """kill -9 of fleet sweep while its two workers are still starting (importing): both
    end at once (a worker still starting used to run on for minutes, finish a seed while
    --resume ran and make it fail), and --resume then completes the table."""
    import signal
    import subprocess
    import sys
    import time

    from tests.fleet.sweep_support import alive, children

    exe = shutil.which("fleet", path=os.path.dirname(sys.executable)) or shutil.which("fleet")
    sweep = subprocess.Popen([exe, "sweep", "--world", SMALL, "--max-steps", "2", "--seeds", "0:2",
                              "--jobs", "2", "--out", str(tmp_path), "--sweep-id", "k"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    workers: list[int] = []
    deadline = time.monotonic() + 60
    while len(workers) < 2 and time.monotonic() < deadline and sweep.poll() is None:
        workers = [pid for pid, cmd in children(sweep.pid) if "spawn_main" in cmd]
        time.sleep(0.005)
    assert len(workers) == 2, "the sweep never started its workers"
    os.kill(sweep.pid, signal.SIGKILL)
    sweep.communicate(timeout=10)
    deadline = time.monotonic() + 5
    while any(alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(alive(w) for w in workers)
    resumed = resume_sweep(tmp_path / "k", jobs=1)
    assert [r["ended"] for r in resumed.rows] == ["step_cap", "step_cap"]
    assert [r["ended"] for r in table(tmp_path / "k" / "results.csv")] == ["step_cap", "step_cap"]
