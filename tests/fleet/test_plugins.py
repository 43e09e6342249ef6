"""Planner plug-ins: loaded by ``module:Class`` and by entry point, held to the protocol.

The example plug-in of ``examples/plugin_planner`` explores ``fig6`` both ways; broken
plug-ins end their run with a reason naming them and exit code 2; plug-ins that cannot be
found are one-line errors before any run folder is made.
"""

from __future__ import annotations

import importlib
import json
import tomllib
from pathlib import Path

import pytest

from fleet.cli import main
from fleet.config import PlannerKind, PluginRef, RunConfig, config_from_toml, config_to_toml
from fleet.run import OutputConfig, run
from fleet.run.plugins import installed_plugins

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "plugin_planner"
SPEC = "gain_planner:GainPlanner"


@pytest.fixture
def example_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    yield EXAMPLE


def _installed(tmp_path: Path, monkeypatch) -> str:
    """Make the example look installed: a dist-info folder with the entry points of its own
    pyproject.toml, on sys.path (importlib.metadata finds distributions there)."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    group = project["entry-points"]["horizon_fleet.planners"]
    site = tmp_path / "site"
    info = site / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {project['name']}\n"
                                   f"Version: {project['version']}\n")
    (info / "entry_points.txt").write_text(
        "[horizon_fleet.planners]\n" + "".join(f"{k} = {v}\n" for k, v in group.items()))
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    (name,) = group
    return name


def test_plugin_by_module_path_explores_fig6(tmp_path, example_on_path):
    result = run(RunConfig(world="fig6", planner=SPEC),
                 OutputConfig(out_dir=tmp_path, no_record=True, progress=False))
    s = result.summary
    assert result.ended == "no_gain_left", result.ended  # the plug-in's own reason
    assert s["planner"] == SPEC and s["planner_end"]["reason"] == "no gain left"
    assert all(n >= 3 for n in s["steps"]["per_robot"])  # both robots moved, more than once
    assert s["coverage"]["boundary"] >= 0.85
    assert 'planner = "gain_planner:GainPlanner"' in result.config_path.read_text()


def test_plugin_by_entry_point_runs_the_same_class(tmp_path, example_on_path, monkeypatch, capsys):
    name = _installed(tmp_path, monkeypatch)
    assert installed_plugins()[name] == SPEC
    code = main(["run", "--world", "fig6", "--planner", name, "--no-record",
                 "--out", str(tmp_path / "logs"), "--run-id", "ep"])
    assert code == 0, capsys.readouterr().err
    by_name = json.loads((tmp_path / "logs" / "ep" / "summary.json").read_text())
    by_path = run(RunConfig(world="fig6", planner=SPEC),
                  OutputConfig(out_dir=tmp_path / "logs", run_id="path", no_record=True,
                               progress=False)).summary
    assert by_name["planner"] == name
    assert by_name["vantage_points"] == by_path["vantage_points"]
    assert by_name["coverage"]["boundary"] >= 0.85


BROKEN = '''
import numpy as np
from gain_planner import GainPlanner
from planning import Decision, DecisionKind


class Raises(GainPlanner):
    def next_targets(self, ready):
        return {r: 1 / 0 for r in ready}


class ReturnsList(GainPlanner):
    def next_targets(self, ready):
        return list(super().next_targets(ready).values())


class Outside(GainPlanner):
    def next_targets(self, ready):
        far = np.array([50.0, 0.0])
        return {r: Decision(r, far, far[None, :], DecisionKind.RANDOM, "away") for r in ready}


class NotAVisibility(GainPlanner):
    def observe(self, robot, scan):
        super().observe(robot, scan)
        return {"rho": 1.0}


class BreaksWhenBuilt(GainPlanner):
    def __init__(self, n_robots, setup, rng):
        raise RuntimeError("no licence for this fleet")


class NoNextTargets:
    def __init__(self, n_robots, setup, rng):
        pass

    def observe(self, robot, scan):
        pass
'''

VIOLATIONS = [
    ("Raises", "raised in next_targets([0, 1]): ZeroDivisionError: division by zero"),
    ("ReturnsList", "broke the Planner protocol: next_targets([0, 1]) returned list, not a dict"),
    ("Outside", "sent robot 0 to a target (50.000, 0.000) outside the arena x in [-2, 2]"),
    ("NotAVisibility", "observe(robot 0) returned dict, not a perception.Visibility"),
    ("BreaksWhenBuilt", "raised while being built: RuntimeError: no licence for this fleet"),
]


@pytest.fixture
def broken(tmp_path, example_on_path, monkeypatch):
    """``broken_planners`` (the classes above) importable; ``fleet run`` of a plug-in in
    ``tmp_path/logs``, returning the exit code and the one line it wrote to stderr."""
    (tmp_path / "broken_planners.py").write_text(BROKEN)
    monkeypatch.syspath_prepend(str(tmp_path))

    def fleet_run(spec, capsys, *more):
        code = main(["run", "--world", "fig6", "--planner", spec, "--out",
                     str(tmp_path / "logs"), *more])
        err = capsys.readouterr().err
        assert "Traceback" not in err
        (line,) = err.strip().splitlines()
        return code, line

    return fleet_run


@pytest.mark.parametrize(("cls", "reason"), VIOLATIONS, ids=[c for c, _ in VIOLATIONS])
def test_a_broken_plugin_ends_its_run_with_its_reason_and_exit_2(cls, reason, broken, tmp_path,
                                                                  capsys):
    code, line = broken(f"broken_planners:{cls}", capsys, "--no-record", "--run-id", "b")
    assert code == 2
    assert line.startswith(f"fleet run: failed: PlannerPluginError: planner plug-in "
                           f"broken_planners:{cls} ")
    assert reason in line
    summary = json.loads((tmp_path / "logs" / "b" / "summary.json").read_text())
    assert summary["ended"] == line.removeprefix("fleet run: ")
    assert summary["planner"] == f"broken_planners:{cls}"


MISSING = [
    ("no_such_module:Planner", "no module named 'no_such_module'"),
    ("gain_planner:NoSuchClass", "gain_planner has no attribute 'NoSuchClass'"),
    ("broken_planners:NoNextTargets", "does not meet planning.protocol.Planner: no next_targets"),
    ("no-such-plugin", "no built-in planner or installed plug-in of that name"),
    ("bad spec:", "planner must be one of horizon, frontier, random, target, a plug-in class"),
]


@pytest.mark.parametrize(("spec", "words"), MISSING, ids=[s for s, _ in MISSING])
def test_a_plugin_that_cannot_be_loaded_is_one_line_and_no_folder(spec, words, broken, tmp_path,
                                                                   capsys):
    code, line = broken(spec, capsys)
    assert code == 2
    assert line.startswith("fleet run: error: ") and words in line
    assert not (tmp_path / "logs").exists()


def test_planner_names_parse_and_round_trip_through_toml():
    assert RunConfig(planner="FRONTIER").planner is PlannerKind.FRONTIER
    for spec in ("pkg.mod:Cls", "pkg.mod:Outer.Inner", "my-planner", "gain"):
        config = RunConfig(planner=spec)
        assert config.planner == PluginRef(spec)
        assert config_from_toml(config_to_toml(config)) == config
    assert PluginRef("pkg.mod:Cls").by_path and not PluginRef("gain").by_path
    for bad in ("pkg mod:Cls", "pkg.mod:", ":Cls", "-x", "a:b:c", "", 3):
        with pytest.raises(ValueError, match="planner must be one of"):
            RunConfig(planner=bad)


def test_a_plugin_sweeps(tmp_path, example_on_path):
    """Each run rebuilt from its TOML text, as a sweep worker does (in this process: worker
    processes get this sys.path from multiprocessing, and cost seconds to start)."""
    from fleet import api

    table = api.sweep(api.RunConfig(world="fig6", planner=SPEC, lidar="rplidar"), seeds=[0, 1],
                      jobs=1, out_dir=tmp_path, sweep_id="gain")
    assert [row["ended"] for row in table.rows] == ["no_gain_left", "no_gain_left"]
    assert all(row["boundary_coverage"] >= 0.85 for row in table.rows)
    with pytest.raises(ValueError, match="no module named 'no_such_module'"):
        api.sweep(api.RunConfig(world="fig6", planner="no_such_module:P"), seeds=[0, 1],
                  jobs=2, out_dir=tmp_path, sweep_id="none")
    assert not (tmp_path / "none").exists()
