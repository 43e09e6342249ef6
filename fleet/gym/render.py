"""The environment's picture: an RGB top-down map of what the fleet has explored.

Drawn with numpy on the explored map's grid, each cell ``scale`` pixels, north up:

===============================  ===================================================
colour                           meaning
===============================  ===================================================
dark grey                        not seen yet
light grey                       seen free space
black                            reconstructed boundary (scan hits)
faint red over the above         the true obstacles (ground truth, for the viewer)
small dots, one colour a robot   its vantage points
filled disc with a white centre  a robot now, footprint to scale
===============================  ===================================================
"""

from __future__ import annotations

import numpy as np

#: One colour per robot (RGB), repeating beyond eight robots.
ROBOT_COLOURS = np.array([(31, 119, 180), (255, 127, 14), (44, 160, 44), (148, 103, 189),
                          (214, 39, 40), (23, 190, 207), (188, 189, 34), (227, 119, 194)],
                         dtype=np.uint8)


def _disc(img: np.ndarray, centre_px: tuple[float, float], radius_px: float,
          colour: np.ndarray) -> None:
    h, w, _ = img.shape
    cx, cy = centre_px
    r = max(radius_px, 0.5)
    x0, x1 = max(0, int(cx - r)), min(w, int(cx + r) + 2)
    y0, y1 = max(0, int(cy - r)), min(h, int(cy + r) + 2)
    if x0 >= x1 or y0 >= y1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    inside = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2 <= r * r
    img[y0:y1, x0:x1][inside] = colour


def render_map(emap: object, truth: np.ndarray | None, poses: np.ndarray, alive: np.ndarray,
               vantages: list[np.ndarray], footprint_radius_m: float,
               scale: int = 4) -> np.ndarray:
    """``(ny * scale, nx * scale, 3)`` uint8 picture; see the module table.

    Parameters
    ----------
    emap : planning.ExploredMap
    truth : (ny, nx) bool or None
        True obstacles on the map's grid (``worlds.occupancy_grid``), or None.
    poses : (n, 3) float
        Robot poses, metres and radians.
    alive : (n,) bool
    vantages : list of (k, 2) float arrays
        Each robot's vantage points, metres.
    """
    free = np.asarray(emap.free_mask)
    hits = np.asarray(emap.occupied_mask)
    img = np.full(free.shape + (3,), 70, dtype=np.uint8)
    img[free] = 225
    img[hits] = 15
    if truth is not None and truth.shape == free.shape:
        tint = img[truth].astype(float)
        img[truth] = np.round(0.6 * tint + 0.4 * np.array([230.0, 60.0, 60.0])).astype(np.uint8)
    img = np.repeat(np.repeat(img, scale, axis=0), scale, axis=1)
    xmin, ymin = emap.bounds[0], emap.bounds[1]
    px_per_m = scale / emap.resolution_m

    def to_px(x: float, y: float) -> tuple[float, float]:
        return (x - xmin) * px_per_m, (y - ymin) * px_per_m

    for r, pts in enumerate(vantages):
        colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
        for x, y in np.asarray(pts, dtype=float).reshape(-1, 2):
            _disc(img, to_px(x, y), 2.5, colour)
    for r, ((x, y, _), ok) in enumerate(zip(poses, alive)):
        if not ok:
            continue
        colour = ROBOT_COLOURS[r % len(ROBOT_COLOURS)]
        _disc(img, to_px(x, y), footprint_radius_m * px_per_m, colour)
        _disc(img, to_px(x, y), 1.5, np.array([255, 255, 255], np.uint8))
    return np.ascontiguousarray(img[::-1])  # row 0 = north
