"""``fleet reproduce``: a multi-observer experiment end to end, and the true-map raster."""

from __future__ import annotations

import json

import numpy as np
import shapely

from fleet.experiments import EXPERIMENTS, reproduce, true_occupancy
from worlds import Obstacle, ObstacleKind, Pose2, World


def test_every_paper_figure_has_an_experiment():
    assert set(EXPERIMENTS) == {"fig4a", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11"}


def test_fig8_report_and_plot(tmp_path):
    folder, report = reproduce("fig8", tmp_path)
    on_disk = json.loads((folder / "report.json").read_text())
    assert on_disk == json.loads(json.dumps(report))
    assert report["experiment"] == "fig8" and report["robots"] == 3
    assert report["paper_steps_per_robot"] == 3
    assert len(report["steps_per_robot"]) == 3 and all(k >= 1 for k in report["steps_per_robot"])
    assert 0.0 <= report["boundary_coverage"] <= 1.0
    png = (folder / "fig8.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000


def test_true_occupancy_rasterises_obstacles_and_walls():
    box = Obstacle("b", ObstacleKind.BOX, shapely.box(0.0, 0.0, 0.5, 0.25))
    world = World("w", (-1.0, -1.0, 1.0, 1.0), (box,), (Pose2(-0.5, -0.5),))
    occ, bounds = true_occupancy(world, 0.05)
    assert occ.shape == (40, 40) and bounds == (-1.0, -1.0, 1.0, 1.0)
    inner = occ[1:-1, 1:-1]
    assert inner.sum() == 10 * 5  # 0.5 m x 0.25 m in 5 cm cells
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    rows, cols = np.nonzero(inner)
    assert (rows.min() + 1, cols.min() + 1) == (20, 20)  # the cell whose corner is (0, 0)


def test_fig5_worlds_are_swept_one_per_seed(tmp_path):
    from fleet.config import RunConfig
    from fleet.experiments import Context, _sweep_worlds

    base = RunConfig(world="fig5@0", robots=1, max_steps=2)
    rows = _sweep_worlds(Context(out_dir=tmp_path, jobs=2), base, [3, 1])
    assert [r["seed"] for r in rows] == [3, 1]
    assert [r["ended"] for r in rows] == ["step_cap", "step_cap"]
    summaries = [json.loads((tmp_path / "runs-horizon" / f"s{s}" / "summary.json").read_text())
                 for s in (3, 1)]
    assert [s["world_ref"] for s in summaries] == ["fig5@3", "fig5@1"]  # each seed its own world
    assert rows[0]["map_mean_error_m"] != rows[1]["map_mean_error_m"]
