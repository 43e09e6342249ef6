"""Shared by the sweep tests: a sweep stopped by Ctrl-C at its first finished run."""

from __future__ import annotations

import csv

import pytest

from fleet.config import RunConfig
from fleet.sweep import run_sweep

SMALL = "fig8"  # four circles, three observers: a short run (two steps each)


def children(pid: int) -> list[tuple[int, str]]:
    """``(pid, command line)`` of every live (not zombie) child of ``pid``, from /proc."""
    import os

    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat = fh.read()
            with open(f"/proc/{entry}/cmdline", "rb") as fh:
                cmd = fh.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[1]) == pid and fields[0] != "Z":
            out.append((int(entry), cmd))
    return out


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            stat = fh.read()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2:].split()[0] != "Z"


def table(path, drop=("wall_time_s",)):
    """The CSV table as rows, without the wall-clock column."""
    with path.open() as fh:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(fh)]


def stopped_sweep(tmp_path, n_seeds, **kwargs):
    """Run ``n_seeds`` two-step runs on two workers, Ctrl-C from the progress callback at
    the first row; returns the seed of that row, the table and the seeds whose rows say
    they finished (``step_cap``)."""
    calls = []

    def stop(row):
        calls.append(row["seed"])
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(RunConfig(world=SMALL, max_steps=2), list(range(n_seeds)), jobs=2, out_dir=tmp_path,
                  sweep_id="cut", on_result=stop, **kwargs)
    rows = table(tmp_path / "cut" / "results.csv")
    assert {r["ended"] for r in rows} <= {"step_cap", "interrupted"}
    return calls[0], rows, {int(r["seed"]) for r in rows if r["ended"] == "step_cap"}


def run_or_die(config_text, runs_dir, record):
    """A sweep worker whose process dies on seed 1, as a crash in native code would; the
    other seeds run as usual."""
    import os

    from fleet.config import config_from_toml
    from fleet.sweep import run_one

    if config_from_toml(config_text).seed == 1:
        os._exit(3)
    return run_one(config_text, runs_dir, record)
