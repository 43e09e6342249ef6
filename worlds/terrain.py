"""Obstacles from a terrain raster: the region above (or below) one elevation level.

The elevation raster is cropped to a pixel window, optionally downsampled, laid onto a
rectangle of the world, and its level set is traced with :mod:`contourpy` (matplotlib's
contouring engine) as filled polygons with holes. The polygons are simplified to about a
millimetre, clipped to the rectangle, and pieces (and enclosed free pockets) smaller than a
minimum area are dropped (pockets are filled), so that the result is a handful of solid,
reasonably sized obstacles.

Raster sources: ``"jacksboro_fault_dem"`` is the digital elevation model that matplotlib ships
as sample data (read with :func:`matplotlib.cbook.get_sample_data`; nothing is downloaded);
any other name is a ``.npy`` file or an ``.npz`` file with an ``elevation`` array, relative
to the world file.
"""

from __future__ import annotations

from pathlib import Path

import contourpy
import numpy as np
import shapely
from shapely.geometry import Polygon

SAMPLE_RASTERS = ("jacksboro_fault_dem",)


def load_raster(name: str, base_dir: Path | None) -> np.ndarray:
    """The elevation raster ``(rows, cols)`` float64 named ``name``; row 0 is north.

    Raises
    ------
    ValueError
        If the file is missing, unreadable, or not a 2-D finite array.
    """
    if name in SAMPLE_RASTERS:
        from matplotlib import cbook

        with cbook.get_sample_data(f"{name}.npz") as data:
            z = np.asarray(data["elevation"], dtype=float)
    else:
        path = Path(name)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.is_file():
            raise ValueError(f"raster file {str(path)!r} not found (sample rasters: {', '.join(SAMPLE_RASTERS)})")
        try:
            loaded = np.load(path)
            if isinstance(loaded, np.lib.npyio.NpzFile):
                with loaded:
                    key = "elevation" if "elevation" in loaded else loaded.files[0]
                    z = np.asarray(loaded[key], dtype=float)
            else:
                z = np.asarray(loaded, dtype=float)
        except (OSError, ValueError, IndexError) as exc:
            raise ValueError(f"cannot read raster {str(path)!r}: {exc}") from None
    if z.ndim != 2 or min(z.shape) < 2:
        raise ValueError(f"raster {name!r} must be a 2-D array, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError(f"raster {name!r} has non-finite elevations")
    return z


def terrain_polygons(
    z: np.ndarray,
    *,
    window: tuple[int, int, int, int],
    step: int,
    level: float,
    region_m: tuple[float, float, float, float],
    solid_above: bool,
    min_area_m2: float,
    tol_m: float,
    free_seed_m: tuple[float, float] | None = None,
) -> list[Polygon]:
    """The level-set obstacles of raster ``z`` on the rectangle ``region_m``.

    Parameters
    ----------
    z : (rows, cols) float64
        Elevations; row 0 is the northern edge.
    window : (row0, row1, col0, col1)
        Pixel crop, half-open, laid onto ``region_m`` (row0 along its top edge).
    step : int
        Keep every ``step``-th pixel of the crop.
    level : float
        Elevation of the obstacle boundary, raster units.
    region_m : (xmin, ymin, xmax, ymax), metres
    solid_above : bool
        Obstacles are where ``z > level`` (else where ``z < level``).
    min_area_m2 : float
        Pieces, and free pockets enclosed in a piece, smaller than this are dropped / filled.
    tol_m : float
        Simplification tolerance, metres.
    free_seed_m : (x, y) or None, metres
        If given, only the free component of the region containing this point stays free;
        every other free pocket is filled into the obstacles, so the free space is connected.

    Returns
    -------
    list of Polygon, largest first, pairwise disjoint.
    """
    r0, r1, c0, c1 = window
    crop = z[r0:r1:step, c0:c1:step][::-1]  # south row first, so y increases with the index
    if min(crop.shape) < 2:
        raise ValueError(f"terrain window {window} with step {step} leaves fewer than 2x2 samples")
    x0, y0, x1, y1 = region_m
    x = np.linspace(x0, x1, crop.shape[1])
    y = np.linspace(y0, y1, crop.shape[0])
    gen = contourpy.contour_generator(x, y, crop, fill_type=contourpy.FillType.OuterOffset)
    lo, hi = float(crop.min()), float(crop.max())
    lower, upper = (level, hi + 1.0) if solid_above else (lo - 1.0, level)
    points, offsets = gen.filled(lower, upper)
    polys = []
    for pts, offs in zip(points, offsets):
        rings = [pts[offs[k] : offs[k + 1]] for k in range(len(offs) - 1)]
        holes = [h for h in rings[1:] if Polygon(h).area >= min_area_m2]
        polys.append(shapely.make_valid(Polygon(rings[0], holes)))
    merged = shapely.union_all(polys) if polys else shapely.Polygon()
    merged = merged.intersection(shapely.box(*region_m))
    merged = merged.simplify(tol_m, preserve_topology=True)
    pieces = [g for g in getattr(merged, "geoms", [merged]) if g.geom_type == "Polygon"]
    out = []
    for piece in pieces:
        if piece.area < min_area_m2:
            continue
        holes = [h for h in piece.interiors if Polygon(h).area >= min_area_m2]
        poly = shapely.make_valid(Polygon(piece.exterior, holes))
        for g in getattr(poly, "geoms", [poly]):
            if g.geom_type == "Polygon" and g.area >= min_area_m2:
                out.append(shapely.geometry.polygon.orient(g, sign=1.0))
    if free_seed_m is not None:
        seed = shapely.Point(free_seed_m)
        free = shapely.box(*region_m).difference(shapely.union_all(out))
        comps = [g for g in getattr(free, "geoms", [free]) if g.geom_type == "Polygon"]
        keep = [g for g in comps if g.covers(seed)]
        if not keep:
            raise ValueError(f"free_seed ({free_seed_m[0]:.3f}, {free_seed_m[1]:.3f}) m is not in the free space")
        solid = shapely.box(*region_m).difference(keep[0])
        out = [shapely.geometry.polygon.orient(g, sign=1.0)
               for g in getattr(solid, "geoms", [solid]) if g.geom_type == "Polygon" and g.area > 0]
    out.sort(key=lambda p: -p.area)
    return out
