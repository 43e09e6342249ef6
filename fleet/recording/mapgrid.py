"""The explored map as a rerun ``GridMap``: cell codes, encoding, and decoding.

Cells carry the ROS ``OccupancyGrid`` codes that rerun's ``RvizMap`` colour map expects:

=========  =====  ==================================================
class      code   meaning
=========  =====  ==================================================
free       0      seen and visible (``phi >= 0`` and not occupied)
occupied   100    on or next to an observed obstacle boundary
unknown    255    never seen (ROS writes -1 as a signed byte)
=========  =====  ==================================================

Orientation. The planner's arrays (and :class:`MapGrid`) hold the cell of row ``i`` and
column ``j`` at ``x = xmin + (j + 1/2) * res``, ``y = ymin + (i + 1/2) * res``: row 0 at
the south edge, as in the ENU world frame. Rerun draws a ``GridMap``'s data as an image,
with its first row at the top (the far side from its ``translation``, the lower-left
corner, along +y) and its first column at the left (+x from the corner). The recording
therefore stores the rows north first (:func:`to_image`), and :func:`decode` turns them
back, so that a map drawn in the viewer lies on the world it maps, seen from above with x
east and y north; ``tests/fleet/test_recording_view.py`` checks it against the true
obstacles of an asymmetric world, and ``bench/viewer_check.py`` in the viewer itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FREE = 0
OCCUPIED = 100
UNKNOWN = 255


@dataclass(frozen=True, eq=False)
class MapGrid:
    """A decoded map grid.

    Attributes
    ----------
    codes : (ny, nx) uint8
        Cell codes (see the module table); row 0 at ``ymin``.
    origin : (2,) float64, metres
        World position of the lower-left corner ``(xmin, ymin)``.
    resolution_m : float
        Cell edge length, metres.
    """

    codes: np.ndarray
    origin: np.ndarray
    resolution_m: float

    def __post_init__(self) -> None:
        codes = np.asarray(self.codes)
        if codes.ndim != 2:
            raise ValueError(f"MapGrid.codes must be 2-D, got shape {codes.shape}")
        if not (self.resolution_m > 0):
            raise ValueError(f"MapGrid.resolution_m must be > 0, got {self.resolution_m!r}")

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x (nx,), y (ny,))`` world coordinates of the cell centres, metres."""
        ny, nx = self.codes.shape
        x = self.origin[0] + (np.arange(nx) + 0.5) * self.resolution_m
        y = self.origin[1] + (np.arange(ny) + 0.5) * self.resolution_m
        return x, y

    @property
    def free_mask(self) -> np.ndarray:
        return self.codes == FREE

    @property
    def occupied_mask(self) -> np.ndarray:
        return self.codes == OCCUPIED

    @property
    def unknown_mask(self) -> np.ndarray:
        return self.codes == UNKNOWN


def map_bounds(explored_map: object) -> tuple[float, float, float, float]:
    """``(xmin, ymin, xmax, ymax)`` of an explored map, metres."""
    bounds = getattr(explored_map, "bounds", None)
    if bounds is None:
        raise ValueError(f"{type(explored_map).__name__} has no 'bounds' attribute")
    b = tuple(float(v) for v in bounds)
    if len(b) != 4:
        raise ValueError(f"explored map bounds must be (xmin, ymin, xmax, ymax), got {bounds!r}")
    return b  # type: ignore[return-value]


def map_resolution(explored_map: object) -> float:
    """Cell size of an explored map, metres."""
    for name in ("resolution_m", "resolution"):
        value = getattr(explored_map, name, None)
        if value is not None:
            return float(value)
    raise ValueError(f"{type(explored_map).__name__} has no 'resolution_m' attribute")


def encode(explored_map: object) -> np.ndarray:
    """Cell codes ``(ny, nx)`` uint8 of an explored map (``free_mask``, ``occupied_mask``).

    A cell that is neither free nor occupied is unknown; occupied wins over free.
    """
    free = np.asarray(getattr(explored_map, "free_mask"), dtype=bool)
    occupied = np.asarray(getattr(explored_map, "occupied_mask"), dtype=bool)
    if free.shape != occupied.shape or free.ndim != 2:
        raise ValueError(
            f"explored map masks must be equal 2-D shapes, got free {free.shape} "
            f"and occupied {occupied.shape}"
        )
    codes = np.full(free.shape, UNKNOWN, dtype=np.uint8)
    codes[free] = FREE
    codes[occupied] = OCCUPIED
    return codes


def to_image(codes: np.ndarray) -> np.ndarray:
    """The ``(ny, nx)`` image a ``GridMap`` carries: rows north first (see the module
    docstring), C-contiguous."""
    return np.ascontiguousarray(np.asarray(codes)[::-1])


def decode(data: bytes | np.ndarray, width: int, height: int, origin: np.ndarray,
           resolution_m: float) -> MapGrid:
    """Rebuild a :class:`MapGrid` (row 0 at ``ymin``) from a ``GridMap``'s raw bytes
    (rows north first, as :func:`to_image` wrote them) and format."""
    raw = np.frombuffer(bytes(np.asarray(data, dtype=np.uint8).tobytes()), dtype=np.uint8)
    if raw.size != width * height:
        raise ValueError(f"GridMap data has {raw.size} bytes, format says {width}x{height}")
    return MapGrid(raw.reshape(height, width)[::-1].copy(), np.asarray(origin, float)[:2],
                   float(resolution_m))


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two equal-shape boolean masks (1.0 when both empty)."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"masks differ in shape: {a.shape} vs {b.shape}")
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union
