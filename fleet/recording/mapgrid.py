"""The explored map as a rerun ``GridMap``: cell codes, encoding, and decoding.

Cells carry the ROS ``OccupancyGrid`` codes that rerun's ``RvizMap`` colour map expects:

=========  =====  ==================================================
class      code   meaning
=========  =====  ==================================================
free       0      seen and visible (``phi >= 0`` and not occupied)
occupied   100    on or next to an observed obstacle boundary
unknown    255    never seen (ROS writes -1 as a signed byte)
=========  =====  ==================================================

Grid orientation (a choice): row ``i`` of ``phi`` holds ``y = ymin + (i + 1/2) * res`` and
column ``j`` holds ``x = xmin + (j + 1/2) * res``; the image's first row is laid at the
grid's lower-left corner ``(xmin, ymin)``, as ROS occupancy grids are, so that the
recording and the planner's arrays index alike.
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


def decode(data: bytes | np.ndarray, width: int, height: int, origin: np.ndarray,
           resolution_m: float) -> MapGrid:
    """Rebuild a :class:`MapGrid` from a ``GridMap``'s raw bytes and format."""
    raw = np.frombuffer(bytes(np.asarray(data, dtype=np.uint8).tobytes()), dtype=np.uint8)
    if raw.size != width * height:
        raise ValueError(f"GridMap data has {raw.size} bytes, format says {width}x{height}")
    return MapGrid(raw.reshape(height, width).copy(), np.asarray(origin, float)[:2],
                   float(resolution_m))


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two equal-shape boolean masks (1.0 when both empty)."""
    a = np.asarray(a, dtype=bool)
    b = np.asarray(b, dtype=bool)
    if a.shape != b.shape:
        raise ValueError(f"masks differ in shape: {a.shape} vs {b.shape}")
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union
