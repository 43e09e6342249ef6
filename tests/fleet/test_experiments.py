"""``fleet reproduce``: experiments end to end, their tables against their files, the verdict
rule, how runs are classified, and the RESULTS.md generator on a fixture report."""

from __future__ import annotations

import copy
import json
import re

import numpy as np
import pytest
import shapely

from fleet.cli import main
from fleet.experiments import EXPERIMENTS, Claim, Rule, Check, Verdict, end_class, explored, true_occupancy
from fleet.experiments.base import Context
from fleet.experiments.results_md import DO_NOT_EDIT, render_results
from fleet.experiments.tables import claims_table
from worlds import Obstacle, ObstacleKind, Pose2, World

ISSUE_ITEMS = {"fig1", "fig2", "fig3", "fig4a", "fig4b", "fig4c", "fig5", "fig6", "fig7", "fig8", "fig9",
               "fig10", "fig11", "fig12", "fig13", "fig14", "appA", "appC", "compare", "platform"}


def test_every_item_of_the_issue_has_an_experiment():
    from fleet.experiments.convex import cases
    from fleet.experiments.registry import APPC_CASES

    assert set(EXPERIMENTS) - ISSUE_ITEMS == {"fig5robust"}  # beyond the paper
    assert ISSUE_ITEMS <= set(EXPERIMENTS)
    assert len(cases()) == APPC_CASES  # the progress bar's count


def test_help_lists_every_experiment_with_a_time_estimate(capsys):
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    for name in [*EXPERIMENTS, "all"]:
        m = re.search(rf"^  {re.escape(name)}\s+\*?\s.*\n\s+(~\d+(\.\d)? (s|min|h))", text, re.M)
        assert m, f"{name} has no time estimate in --help"
    # the statistical ones say how they scale with --runs
    assert re.search(r"^  fig5\s+\*.*\n\s+~.* at --runs 20, ~.* at 1000", text, re.M)


@pytest.mark.parametrize(("test", "ours", "verdict"), [
    (Check.ABOUT, 7, Verdict.MATCH), (Check.ABOUT, 8, Verdict.CLOSE), (Check.ABOUT, 5, Verdict.CLOSE),
    (Check.ABOUT, 10, Verdict.DIFFERS), (Check.AT_MOST, 3, Verdict.MATCH), (Check.AT_MOST, 9, Verdict.CLOSE),
    (Check.AT_MOST, 9.5, Verdict.DIFFERS), (Check.AT_LEAST, 11, Verdict.MATCH), (Check.AT_LEAST, 5, Verdict.CLOSE),
    (Check.AT_LEAST, 4.9, Verdict.DIFFERS), (Check.ABOUT, None, Verdict.DIFFERS),
    (Check.ABOUT, float("nan"), Verdict.DIFFERS),
])
def test_verdict_rule(test, ours, verdict):
    assert Rule(test, 0, 2, "steps").verdict(ours, 7) is verdict


def test_a_rule_needs_ordered_tolerances():
    with pytest.raises(ValueError, match="match <= close"):
        Rule(Check.ABOUT, 2, 1)


@pytest.mark.parametrize(("row", "end"), [
    ({"ended": "completed", "stop_reason": "finished"}, "finished"),
    ({"ended": "completed", "stop_reason": "nothing reachable"}, "unreachable"),
    ({"ended": "completed", "planner_end": {"reason": "finished"}}, "finished"),
    ({"ended": "finished"}, "finished"),
    ({"ended": "unreachable", "stop_reason": "unreachable"}, "unreachable"),
    ({"ended": "step_cap", "stop_reason": "step cap"}, "step cap"),
    ({"ended": "horizon_list_empty", "stop_reason": "horizon list empty"}, "work left"),
    ({"ended": "no_move_to_reachable_work"}, "work left"),
    ({"ended": "target_visible"}, "other"),
    ({"ended": "interrupted"}, "other"),
    ({"ended": "time_cap"}, "time cap"),
    ({"ended": "failed: ValueError: x"}, "failed"),
    ({"ended": "lost: BrokenProcessPool"}, "failed"),
    ({"ended": "completed", "stop_reason": None}, "other"),
    ({"ended": "completed", "stop_reason": "step cap"}, "other"),
])
def test_how_a_run_ended_is_read_from_its_own_fields(row, end):
    assert end_class(row) == end
    assert explored(row) is (end == "finished")


@pytest.mark.parametrize(("row", "text"), [
    ({"boundary_coverage": 0.932, "reachable_coverage": 0.9446}, "boundary coverage 0.932 of the 0.945 its body can see"),
    ({"boundary_coverage": 1.0, "reachable_coverage": 1.0}, "boundary coverage 1.000"),
    ({"boundary_coverage": 0.98}, "boundary coverage 0.980"),  # a table from before the figure
    ({}, ""),
])
def test_an_outcome_holds_its_coverage_against_what_its_body_can_see(row, text):
    from fleet.config import RunConfig
    from fleet.experiments.base import Outcome

    assert Outcome(RunConfig(), row, None).coverage_text() == text


def _fixture_report() -> dict:
    claims = [
        Claim("fig4a.steps", "Fig. 4a: steps", "7 steps", 7, Rule(Check.ABOUT, 0, 1, "steps"), 7, "7", 1,
              why="ended finished"),
        Claim("fig5.max", "Fig. 5: most steps", "at most 26", 26, Rule(Check.AT_MOST, 0, 4, "steps"), 31, "31",
              1000, why="three runs took 31 steps"),
    ]
    return {"experiment": "fig4a", "title": "fixture", "explores": True, "runs": 20, "seed": 0, "jobs": 2,
            "run_count": 1, "wall_time_s": 3.0, "claims": [c.as_dict() for c in claims],
            "figures": ["fig4a.png"], "tables": [{"title": "extra", "markdown": "| a |\n|---|\n| 1 |\n"}]}


def test_results_md_rows_follow_the_numbers():
    report = _fixture_report()
    text = render_results([report], made_from="abc123", date="2026-01-01 00:00 UTC", command="fleet reproduce all")
    assert text.startswith(DO_NOT_EDIT)
    assert "commit `abc123` on 2026-01-01 00:00 UTC" in text and "2 results: 1 match, 0 close, 1 differ" in text
    assert "| Fig. 4a: steps | 7 steps | 7 | 1 | ≈ 7 ± 0 (close ± 1) steps | **match** | — |" in text
    assert "| Fig. 5: most steps | at most 26 | 31 | 1000 | ≤ 26 + 0 (close + 4) steps | **differs** | three runs took 31 steps |" in text
    assert "![fig4a: fig4a.png](figures/fig4a/fig4a.png)" in text and "**extra**" in text
    changed = copy.deepcopy(report)
    changed["claims"][1].update(ours=28.0, ours_text="28")
    changed["claims"][1]["verdict"] = "differs"  # a stale stored verdict is ignored: it is derived
    text2 = render_results([changed], made_from="abc123", date="2026-01-01 00:00 UTC", command="fleet reproduce all")
    assert "| Fig. 5: most steps | at most 26 | 28 | 1000 | ≤ 26 + 0 (close + 4) steps | **close** | three runs took 31 steps |" in text2
    assert "1 match, 1 close, 0 differ" in text2
    diff = [(a, b) for a, b in zip(text.splitlines(), text2.splitlines()) if a != b]
    assert len(diff) == 3  # the count line and the row, in both tables; nothing else
    broken = dict(report, experiment="fig9", claims=[], figures=[], error="ValueError: no world")
    text3 = render_results([report, broken], made_from="abc123", date="2026-01-01 00:00 UTC", command="x")
    assert "1 experiment(s) failed to run and gave no result: fig9." in text3
    assert "**The experiment failed**: ValueError: no world" in text3


def _printed_table(out: str) -> str:
    return out[out.index("| result |"):out.index("\nreport: ")].split("\n\n")[0] + "\n"


def test_fig6_table_agrees_with_the_files_it_wrote(tmp_path, capsys):
    assert main(["reproduce", "fig6", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    (folder,) = list(tmp_path.glob("reproduce-fig6-*"))
    report = json.loads((folder / "report.json").read_text())
    md = (folder / "report.md").read_text()
    assert out.startswith(md)  # what is printed is the table written
    claims = [Claim.from_dict(c) for c in report["claims"]]
    assert _printed_table(out) == claims_table(claims)
    steps = next(c for c in claims if c.key == "fig6.steps")
    summary = json.loads(next((folder / "runs" / "fig6").glob("s*/summary.json")).read_text())
    assert steps.ours == max(summary["steps"]["per_robot"]) and steps.reference == 3
    assert f"{summary['steps']['per_robot']}" in steps.ours_text
    assert report["details"]["end"] == end_class(summary) and report["run_count"] == 1
    png = (folder / "fig6.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_fig5_small_table_agrees_with_the_files_it_wrote(tmp_path, capsys):
    assert main(["reproduce", "fig5", "--runs", "4", "--walk-cap", "3", "--seed", "5",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    (folder,) = list(tmp_path.glob("reproduce-fig5-*"))
    report = json.loads((folder / "report.json").read_text())
    claims = {c["key"]: Claim.from_dict(c) for c in report["claims"]}
    assert _printed_table(out) == claims_table(claims.values())
    rows = {}
    for planner in ("horizon", "random"):
        for d in sorted((folder / "runs" / planner).glob("s*")):
            rows[(planner, d.name)] = json.loads((d / "summary.json").read_text())
    assert sorted(k[1] for k in rows if k[0] == "horizon") == ["s5", "s6", "s7", "s8"]
    assert report["run_count"] == 8
    assert all(s["world_ref"] == f"fig5@{s['seed']}" for s in rows.values())  # each seed its own world
    h = report["details"]["horizon"]
    ends = [end_class(s) for (p, _), s in rows.items() if p == "horizon"]
    assert h["ends"] == {e: ends.count(e) for e in set(ends)} and sum(h["ends"].values()) == 4
    assert claims["fig5.finished"].ours == ends.count("finished") / 4
    walks = [s for (p, _), s in rows.items() if p == "random"]
    assert all(max(s["steps"]["per_robot"]) <= 3 for s in walks)
    assert claims["fig5.walk"].ours == 1 - sum(end_class(s) == "finished" for s in walks) / 4
    assert "cap 3, not the paper's 400" in claims["fig5.walk"].why
    covs = [s["coverage"]["boundary"] for (p, _), s in rows.items() if p == "horizon"]
    assert report["details"]["horizon"]["coverage_mean"] == pytest.approx(float(np.mean(covs)))
    for f in ("fig5.png", "fig5_coverage.png"):
        assert (folder / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fig5robust_runs_fig5s_worlds_with_the_robust_estimators(tmp_path, capsys):
    assert main(["reproduce", "fig5robust", "--runs", "3", "--seed", "5", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    (folder,) = list(tmp_path.glob("reproduce-fig5robust-*"))
    report = json.loads((folder / "report.json").read_text())
    claims = {c["key"]: Claim.from_dict(c) for c in report["claims"]}
    assert _printed_table(out) == claims_table(claims.values())
    runs = sorted((folder / "runs" / "horizon_robust").glob("s*"))
    assert [d.name for d in runs] == ["s5", "s6", "s7"]
    summaries = [json.loads((d / "summary.json").read_text()) for d in runs]
    assert all('perception = "robust"' in (d / "config.toml").read_text() for d in runs)
    assert [s["world_ref"] for s in summaries] == ["fig5@5", "fig5@6", "fig5@7"]
    fin = [max(s["steps"]["per_robot"]) for s in summaries if end_class(s) == "finished"]
    assert claims["fig5robust.finished"].ours == len(fin) / 3
    if fin:
        assert claims["fig5robust.max"].ours == max(fin) and claims["fig5robust.min"].ours == min(fin)
    assert (folder / "fig5robust.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fan_out_on_two_workers_keeps_order_and_seeds(tmp_path):
    from fleet.config import RunConfig
    from fleet.sweep import LocalBackend

    ctx = Context(tmp_path, backend=LocalBackend(2))
    outs = ctx.fan_out("b", [RunConfig(world=f"fig5@{s}", robots=1, max_steps=2, seed=s) for s in (3, 1)])
    assert [o.row["seed"] for o in outs] == [3, 1] and ctx.runs_done == 2
    assert [o.summary["world_ref"] for o in outs] == ["fig5@3", "fig5@1"]
    assert [o.end for o in outs] == ["step cap", "step cap"]
    with pytest.raises(ValueError, match="distinct"):
        ctx.fan_out("c", [RunConfig(world="fig7", seed=1), RunConfig(world="fig8", seed=1)])
    assert not (tmp_path / "runs" / "c").exists()


def test_fan_out_builds_only_the_file_worlds_it_pins(tmp_path, monkeypatch):
    """A batch pins a file world to its absolute path (its workers may start elsewhere) and
    leaves a library or generated world to the workers, without building it first."""
    import shutil

    import fleet.run.runner as runner
    from fleet.config import RunConfig, config_from_toml
    from tests.fleet.test_run import DATA

    built = []
    real = runner.resolve_world
    monkeypatch.setattr(runner, "resolve_world", lambda ref: built.append(ref) or real(ref))
    shutil.copy(DATA / "wide_door.toml", tmp_path / "door.toml")
    monkeypatch.chdir(tmp_path)
    sent = {}

    class Keep:
        def run(self, texts, runs_dir, record, emit):
            sent.update(texts)
            for seed in texts:
                emit(seed, {"seed": seed, "run_id": f"s{seed}", "ended": "finished"})

    ctx = Context(tmp_path / "out", backend=Keep())
    ctx.fan_out("b", [RunConfig(world="fig5@4", seed=1), RunConfig(world="fig7", seed=2),
                      RunConfig(world="door.toml", seed=3), RunConfig(world="door.toml", seed=4)])
    assert built == ["door.toml"]  # once, and only the file
    worlds_sent = {s: config_from_toml(t, source="test").world for s, t in sent.items()}
    assert worlds_sent[1] == "fig5@4" and worlds_sent[2] == "fig7"
    assert worlds_sent[3] == worlds_sent[4] == str((tmp_path / "door.toml").resolve())


def test_true_occupancy_rasterises_obstacles_and_walls():
    box = Obstacle("b", ObstacleKind.BOX, shapely.box(0.0, 0.0, 0.5, 0.25))
    world = World("w", (-1.0, -1.0, 1.0, 1.0), (box,), (Pose2(-0.5, -0.5),))
    occ, bounds = true_occupancy(world, 0.05)
    assert occ.shape == (40, 40) and bounds == (-1.0, -1.0, 1.0, 1.0)
    inner = occ[1:-1, 1:-1]
    assert inner.sum() == 10 * 5  # 0.5 m x 0.25 m in 5 cm cells
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()


def test_reproduce_refuses_bad_input_before_running(tmp_path, capsys):
    assert main(["reproduce", "fig99", "--out", str(tmp_path)]) == 2
    assert main(["reproduce", "fig6", "--summary", "--out", str(tmp_path)]) == 2
    assert main(["reproduce", "fig6", "--runs", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "unknown experiment" in err[0] and "with all" in err[1] and "--runs" in err[2]
    assert not list(tmp_path.iterdir())


def test_coverage_histogram_edges_split_the_runs_at_99_percent():
    from fleet.experiments.statistics import coverage_bins

    runs = [0.9867, 0.989, 0.99, 0.991, 1.0]
    edges = coverage_bins(runs)
    counts, _ = np.histogram(runs, bins=edges)
    at = int(np.flatnonzero(edges == 0.99)[0])
    assert counts[:at].sum() == 2 and counts[at:].sum() == 3  # 0.99 itself on the right
    assert edges[0] <= min(runs) and edges[-1] == 1.0 and counts[-1] == 1
    assert coverage_bins([0.4, 1.0])[0] == pytest.approx(0.39)  # a poor run: 1 % bars from below it


def test_the_recorded_command_keeps_what_decides_the_results_and_no_paths():
    import argparse

    from fleet.cli.reproduce_cmd import result_command

    args = argparse.Namespace(name="all", runs=20, jobs=2, seed=0, walk_cap=400, backend="local", record=False,
                              summary=True, out="/somewhere/out", docs="/elsewhere/docs", address=None, quiet=True)
    assert result_command(args) == "fleet reproduce all --runs 20 --jobs 2 --summary"
    args.seed, args.walk_cap = 5, 100
    assert result_command(args) == "fleet reproduce all --runs 20 --jobs 2 --seed 5 --walk-cap 100 --summary"
