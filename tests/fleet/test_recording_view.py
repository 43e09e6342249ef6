"""What a viewer of a run's recording sees: the map on the world, views that can draw what
they hold, the ``step`` timeline first and explained.

Orientation: rerun draws a ``GridMap``'s data as an image: its first row at the top (the +y side, away
from the ``translation`` corner), its first column at the left (-x). This test reads the
raw image of a recorded run back with ``rerun.chunk.RrdReader`` and places every cell by
that rule alone (not by :func:`fleet.recording.mapgrid.decode`), then checks the cells
against the true obstacles of ``fig7``, which no mirror maps onto itself.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import worlds
from fleet.config import OutputConfig, RunConfig
from fleet.recording import Recording, mapgrid
from fleet.recording import entities as ent
from fleet.recording.blueprint_read import blueprint_layout
from fleet.run import run

#: What each of rerun's view classes draws (archetype names); components that are no
#: archetype's (``AnyValues``: ``curvature_per_m``...) and ``Clear`` go anywhere.
DRAWS = {
    "3D": {"Points3D", "LineStrips3D", "Boxes3D", "Arrows3D", "Transform3D", "GridMap",
           "ViewCoordinates"},
    "2D": {"Points2D", "LineStrips2D", "Boxes2D", "Arrows2D", "Transform3D"},
    "TimeSeries": {"Scalars", "SeriesLines", "SeriesPoints"},
    "TextLog": {"TextLog"},
    "TextDocument": {"TextDocument"},
}


def _as_drawn(recording: Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The last map as the viewer draws it: ``(codes (h, w) image rows, x (h, w), y (h, w))``
    with the world coordinates (metres) of each cell centre."""
    rows = recording.rows(ent.MAP_GRID)
    fmt = rows.values("GridMap:format")[-1]
    fmt = fmt[0] if isinstance(fmt, list) else fmt
    w, h = int(fmt["width"]), int(fmt["height"])
    data = np.asarray(rows.values("GridMap:data")[-1], dtype=np.uint8).reshape(-1)
    cell = float(np.ravel(rows.values("GridMap:cell_size")[-1])[0])
    tx, ty, _ = np.asarray(rows.values("GridMap:translation")[-1], dtype=float).reshape(3)
    image = data.reshape(h, w)
    col, row = np.meshgrid(np.arange(w), np.arange(h))
    x = tx + (col + 0.5) * cell
    y = ty + (h - row - 0.5) * cell  # image row 0 is the top: the north edge
    return image, x, y


@pytest.fixture(scope="module")
def fig7_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("view")
    result = run(RunConfig(world="fig7", max_steps=3),
                 OutputConfig(out_dir=out, run_id="o", progress=False))
    return result.recording, Recording(result.recording)


@pytest.fixture(scope="module")
def fig7_map(fig7_run):
    return (*_as_drawn(fig7_run[1]), worlds.load_world("fig7"))


def _fractions(image, x, y, world, *, mirror: bool):
    union = world.obstacle_union()
    yy = -y if mirror else y  # fig7's domain is centred on y = 0
    # The arena's walls are boundaries too, and a mirror maps them onto themselves: only
    # the cells away from them tell.
    inner = shapely.buffer(shapely.box(*world.domain).exterior, 3.0 * (x[0, 1] - x[0, 0]))
    away = ~shapely.contains_xy(inner, x, yy)
    occ = (image == mapgrid.OCCUPIED) & away
    free = (image == mapgrid.FREE) & away
    d_occ = shapely.distance(union, shapely.points(x[occ], yy[occ]))
    inside_free = shapely.contains_xy(union, x[free], yy[free])
    return int(occ.sum()), int(free.sum()), d_occ, inside_free


def test_occupied_cells_lie_on_the_obstacles_and_free_cells_off_them(fig7_map):
    image, x, y, world = fig7_map
    res = float(x[0, 1] - x[0, 0])
    n_occ, n_free, d_occ, inside_free = _fractions(image, x, y, world, mirror=False)
    assert n_occ > 100 and n_free > 1000  # cells away from the walls
    # Occupied cells mark observed boundaries: within two cells of an obstacle.
    assert np.mean(d_occ <= 2.0 * res) >= 0.98, np.percentile(d_occ, [50, 90, 99])
    # Free cells are seen free space: almost none inside an obstacle (cells that straddle
    # a boundary may).
    assert np.mean(inside_free) <= 0.01


def test_the_mirrored_reading_fails_the_same_check(fig7_map):
    """The check above tells a mirrored map apart: the map upside down lies off the
    obstacles."""
    image, x, y, world = fig7_map
    res = float(x[0, 1] - x[0, 0])
    _, _, d_occ, inside_free = _fractions(image, x, y, world, mirror=True)
    assert np.mean(d_occ <= 2.0 * res) < 0.6
    assert np.mean(inside_free) > 0.05



def _archetypes(recording: Recording, path: str) -> set[str]:
    return {c.split(":", 1)[0] for c in recording.rows(path).columns if ":" in c} - {"Clear"}


def test_every_view_holds_only_what_it_can_draw(fig7_run):
    path, recording = fig7_run
    views = blueprint_layout(path)["views"]
    assert set(views) >= {"3-D scene", "Map (top-down)", "rho(theta) robot 0",
                          "rho(theta) robot 1", "Decisions and events"}
    for name, view in views.items():
        held = [p for p in recording.entity_paths if view.includes(p)]
        drawn = {p: _archetypes(recording, p) for p in held}
        wrong = {p: sorted(a - DRAWS[view.view_class]) for p, a in drawn.items()
                 if a - DRAWS[view.view_class]}
        assert wrong == {}, f"view {name!r} ({view.view_class}) holds what it cannot draw"
        if name != "Link latency (ms)":  # a run this short logs no link statistics
            assert any(drawn.values()), f"view {name!r} draws nothing"
    # The 2-D rho plots are in their own view and nowhere else.
    rho = [p for p in recording.entity_paths if "/rho/" in p]
    assert rho and all(_archetypes(recording, p) <= DRAWS["2D"] for p in rho)
    for p in rho:
        holders = [n for n, v in views.items() if v.includes(p)]
        assert holders == [f"rho(theta) robot {p.split('/')[2]}"]


def test_metric_plots_split_by_unit(fig7_run):
    path, recording = fig7_run
    views = blueprint_layout(path)["views"]
    plots = {n: v for n, v in views.items() if v.view_class == "TimeSeries"}
    assert len(plots) == 6
    where = {p: [n for n, v in plots.items() if v.includes(p)] for p in recording.entity_paths
             if p.startswith("/metrics/")}
    assert all(len(n) == 1 for n in where.values()), where  # every metric in one plot
    assert where["/metrics/path_length/0"] == ["Distance driven and planned (m)"]
    assert where["/metrics/steps/1"] == ["Vantage steps (count)"]
    assert where["/metrics/open_horizons/0"] == ["Open horizons (count)"]
    # On the step timeline too, where the viewer opens: plots follow the current timeline.
    for p in ("/metrics/explored_fraction", "/metrics/path_length/0", "/metrics/steps/0"):
        assert np.isfinite(recording.rows(p).times[ent.STEP]).any(), p
    assert where["/metrics/explored_fraction"] == ["Exploration (fraction)"]
    assert [n for n, v in plots.items() if v.includes(f"/{ent.link_loss(0)}")] == ["Link loss (fraction)"]


def test_the_viewer_opens_on_the_step_timeline_and_the_recording_explains_it(fig7_run):
    path, recording = fig7_run
    assert blueprint_layout(path)["timeline"] == ent.STEP
    about = recording.rows(ent.ABOUT).first("TextDocument:text")[0]
    assert "`step`" in about and "its step" in about and "robot 0" in about
    # The step timeline counts the fleet's vantage steps, each robot's own index is in the
    # decision log beside it: 2 robots x 3 steps.
    steps = recording.rows(ent.perception_polygon(0)).times[ent.STEP]
    steps1 = recording.rows(ent.perception_polygon(1)).times[ent.STEP]
    assert sorted(np.concatenate((steps, steps1)).tolist()) == [1, 2, 3, 4, 5, 6]
    texts = recording.rows(ent.EVENTS).first("TextLog:text")
    assert any(t.startswith("step 6: robot ") and ", its step 3: " in t for t in texts)


def test_horizon_numbers_are_values_not_labels(fig7_run):
    _, recording = fig7_run
    rows = recording.rows(ent.perception_horizons(0))
    assert "Points3D:labels" not in rows.columns
    k = [len(v or []) for v in rows.values("Points3D:positions")]
    curv = [len(v or []) for v in rows.values("curvature_per_m")]
    assert k == curv and sum(k) > 0
    edge = [v for v in recording.rows(ent.perception_edge(0)).first("Arrows3D:labels") if v]
    assert edge and all(" k=" in e and e.endswith("/m") for e in edge)


def test_boundary_coverage_is_plotted_step_by_step_up_to_the_summarys(fig7_run):
    """One ground-truth coverage value per observation (6 here) and the summary's at the
    end: rising, never falling, ending where the summary does."""
    import json
    from pathlib import Path

    path, recording = fig7_run
    summary = json.loads((Path(path).parent / "summary.json").read_text())
    rows = recording.rows("/metrics/boundary_coverage")
    cov = np.array([float(np.ravel(v)[0]) for v in rows.values("Scalars:scalars")])
    assert cov.size == 7
    assert np.all(np.diff(cov) >= 0.0)
    assert cov[0] < cov[-1]
    assert cov[-1] == pytest.approx(summary["coverage"]["boundary"], abs=1e-12)
    assert cov[-2] == pytest.approx(cov[-1], abs=1e-12)  # the last scan's is the summary's figure
    assert np.isfinite(rows.times[ent.STEP]).sum() >= 6
