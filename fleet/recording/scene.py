"""Static world geometry for the recording: domain, obstacle outlines, starts, target."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import rerun as rr

from fleet.recording import colors
from fleet.recording import entities as ent

#: Height at which obstacle outlines are drawn a second time, metres (a 3-D cue only).
OUTLINE_TOP_M = 0.25


def polygon_rings(geometry: object) -> Iterator[np.ndarray]:
    """Every exterior and interior ring of a shapely (multi)polygon as ``(k, 2)`` arrays."""
    geoms = getattr(geometry, "geoms", None)
    if geoms is not None:
        for part in geoms:
            yield from polygon_rings(part)
        return
    exterior = getattr(geometry, "exterior", None)
    if exterior is None:
        coords = getattr(geometry, "coords", None)
        if coords is not None:
            arr = np.asarray(coords, dtype=float)
            if arr.ndim == 2 and arr.shape[0] >= 2:
                yield arr[:, :2]
        return
    yield np.asarray(exterior.coords, dtype=float)[:, :2]
    for ring in geometry.interiors:  # type: ignore[attr-defined]
        yield np.asarray(ring.coords, dtype=float)[:, :2]


def _lift(xy: np.ndarray, z: float) -> np.ndarray:
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack((xy, np.full(len(xy), z)))


def log_world(rec: rr.RecordingStream, world: object) -> None:
    """Log a world's static geometry and the ENU, z-up convention."""
    rec.log(ent.ROOT, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    xmin, ymin, xmax, ymax = (float(v) for v in world.domain)  # type: ignore[attr-defined]
    box = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax], [xmin, ymin]])
    rec.log(
        ent.WORLD_DOMAIN,
        rr.LineStrips3D([_lift(box, 0.0)], colors=[colors.DOMAIN], radii=0.01),
        static=True,
    )
    strips: list[np.ndarray] = []
    labels: list[str] = []
    for obstacle in getattr(world, "obstacles", ()):
        for ring in polygon_rings(obstacle.geometry):
            strips.append(_lift(ring, 0.0))
            strips.append(_lift(ring, OUTLINE_TOP_M))
            labels.extend([str(obstacle.name), ""])
    rec.log(
        ent.WORLD_OBSTACLES,
        rr.LineStrips3D(strips, colors=[colors.OBSTACLE], radii=0.008, labels=labels or None),
        static=True,
    )
    starts = [(float(p.x), float(p.y), 0.0) for p in getattr(world, "starts", ())]
    rec.log(
        ent.WORLD_STARTS,
        rr.Points3D(
            np.asarray(starts, dtype=float).reshape(-1, 3),
            colors=[colors.robot_color(i) for i in range(len(starts))] or None,
            radii=0.03,
            labels=[f"start {i}" for i in range(len(starts))] or None,
        ),
        static=True,
    )
    target = getattr(world, "target", None)
    if target is not None:
        rec.log(
            ent.WORLD_TARGET,
            rr.Points3D([[float(target[0]), float(target[1]), 0.0]], colors=[colors.TARGET],
                        radii=0.05, labels=["target"]),
            static=True,
        )
