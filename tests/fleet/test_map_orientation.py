"""The map in a recording lies on the world it maps, read as the viewer draws it.

Rerun draws a ``GridMap``'s data as an image: its first row at the top (the +y side, away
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
from fleet.run import run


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
def fig7_map(tmp_path_factory):
    out = tmp_path_factory.mktemp("orientation")
    result = run(RunConfig(world="fig7", max_steps=3),
                 OutputConfig(out_dir=out, run_id="o", progress=False))
    world = worlds.load_world("fig7")
    return (*_as_drawn(Recording(result.recording)), world)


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

