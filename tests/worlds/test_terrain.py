"""Terrain level sets from matplotlib's sample elevation raster."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import worlds
from worlds import terrain


@pytest.fixture(scope="module")
def dem():
    return terrain.load_raster("jacksboro_fault_dem", None)


def test_sample_raster(dem):
    assert dem.shape == (344, 403) and dem.dtype == np.float64
    assert 200 < dem.min() < dem.max() < 1200


def test_level_set_matches_raster(dem):
    """Points well inside an obstacle piece are above the level (solid = above), points
    well outside are below it."""
    window, region = (100, 200, 200, 300), (0.0, 0.0, 4.0, 4.0)
    polys = terrain.terrain_polygons(dem, window=window, step=1, level=450.0, region_m=region,
                                     solid_above=True, min_area_m2=0.0, tol_m=1e-3)
    solid = shapely.union_all(polys)
    crop = dem[100:200, 200:300][::-1]
    ys, xs = np.mgrid[0:100, 0:100]
    px = shapely.points(xs.ravel() * 4.0 / 99, ys.ravel() * 4.0 / 99)
    inside = shapely.contains(solid.buffer(-0.05), px)
    outside = ~shapely.intersects(solid.buffer(0.05), px)
    z = crop.ravel()
    assert inside.sum() > 100 and outside.sum() > 100
    assert np.all(z[inside] >= 450.0) and np.all(z[outside] <= 450.0)
    for a in polys:
        assert a.is_valid


def test_min_area_and_free_seed(dem):
    kw = dict(window=(150, 330, 100, 280), step=1, level=600.0, region_m=(-2, -2, 2, 2),
              solid_above=False, tol_m=1e-3)
    raw = terrain.terrain_polygons(dem, min_area_m2=0.0, **kw)
    big = terrain.terrain_polygons(dem, min_area_m2=0.01, **kw)
    assert len(big) < len(raw) and min(p.area for p in big) >= 0.01
    seeded = terrain.terrain_polygons(dem, min_area_m2=0.01, free_seed_m=(0.35, -0.55), **kw)
    free = shapely.box(-2, -2, 2, 2).difference(shapely.union_all(seeded))
    assert free.geom_type == "Polygon" and free.contains(shapely.Point(0.35, -0.55))
    with pytest.raises(ValueError, match="not in the free space"):
        terrain.terrain_polygons(dem, min_area_m2=0.01, free_seed_m=(1.95, 1.95), **kw)


def test_simplification_within_a_millimetre(dem):
    kw = dict(window=(150, 330, 100, 280), step=1, level=600.0, region_m=(-2, -2, 2, 2),
              solid_above=False, min_area_m2=0.01)
    fine = shapely.union_all(terrain.terrain_polygons(dem, tol_m=1e-9, **kw))
    coarse = terrain.terrain_polygons(dem, tol_m=1e-3, **kw)
    assert shapely.union_all(coarse).boundary.hausdorff_distance(fine.boundary) <= 1e-3 + 1e-9
    n_fine = len(shapely.get_coordinates(fine))
    assert sum(len(shapely.get_coordinates(p)) for p in coarse) < 0.8 * n_fine


def test_library_terrain_worlds():
    for name in ("fig4c", "fig11"):
        w = worlds.load_world(name)
        pieces = [o for o in w.obstacles if o.kind is worlds.ObstacleKind.TERRAIN]
        assert len(pieces) >= 2
        free = w.free_space()
        assert free.geom_type == "Polygon"  # one free region: pockets were filled
        assert free.area > 0.3 * (w.width_m * w.height_m)


def test_missing_raster_named(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        terrain.load_raster("absent.npz", tmp_path)
    np.save(tmp_path / "flat.npy", np.zeros(5))
    with pytest.raises(ValueError, match="2-D"):
        terrain.load_raster("flat.npy", tmp_path)
