"""The default viewer layout of a run recording.

Left: the 3-D scene (world, robots, LIDAR, visibility polygons, horizons, map) above a
top-down view of the same scene (the 2-D map). Right: ``rho(theta)`` plots per robot, the
metric time series and the text log of decisions and events.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import rerun.blueprint as rrb

from fleet.recording import entities as ent


def _top_down_eye(domain: tuple[float, float, float, float] | None) -> rrb.EyeControls3D | None:
    if domain is None:
        return None
    xmin, ymin, xmax, ymax = domain
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    height = 1.2 * max(xmax - xmin, ymax - ymin, 1e-3)
    return rrb.EyeControls3D(
        position=(cx, cy, height), look_target=(cx, cy, 0.0), eye_up=(0.0, 1.0, 0.0),
    )


def _rho_bounds(domain: tuple[float, float, float, float] | None) -> rrb.VisualBounds2D:
    """Frame ``theta`` in ``[-pi, pi]`` and ranges up to the arena's diagonal (metres)."""
    top = 5.0 if domain is None else math.hypot(domain[2] - domain[0], domain[3] - domain[1])
    return rrb.VisualBounds2D(x_range=(-math.pi, math.pi), y_range=(0.0, top))


def _scene_contents() -> list[str]:
    return [
        f"+ /{ent.WORLD}/**",
        f"+ /{ent.ROBOTS}/**",
        f"+ /{ent.PERCEPTION}/**",
        f"+ /{ent.MAP}/**",
    ]


def default_blueprint(
    robot_ids: Sequence[int] = (),
    domain: tuple[float, float, float, float] | None = None,
) -> rrb.Blueprint:
    """Build the default layout.

    Parameters
    ----------
    robot_ids : sequence of int
        Robots that get their own ``rho(theta)`` tab; empty: one plot of every robot.
    domain : (xmin, ymin, xmax, ymax) or None
        Arena rectangle in metres, to aim the top-down view at it.
    """
    scene = rrb.Spatial3DView(name="3-D scene", origin="/", contents=_scene_contents())
    top = rrb.Spatial3DView(
        name="Map (top-down)", origin="/", contents=_scene_contents(),
        eye_controls=_top_down_eye(domain),
    )
    bounds = _rho_bounds(domain)
    if robot_ids:
        rho_views = [
            rrb.Spatial2DView(
                name=f"rho(theta) robot {r}", origin=f"/{ent.perception_rho_root(r)}",
                visual_bounds=bounds,
            )
            for r in robot_ids
        ]
        rho: rrb.Container | rrb.View = rrb.Tabs(*rho_views)
    else:
        rho = rrb.Spatial2DView(name="rho(theta)", origin=f"/{ent.PERCEPTION}",
                                visual_bounds=bounds)
    series = rrb.TimeSeriesView(
        name="Metrics", origin="/", contents=[f"+ /{ent.METRICS}/**", f"+ /{ent.LINK}/**"],
    )
    log = rrb.TextLogView(name="Decisions and events", origin=f"/{ent.EVENTS}")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, top, row_shares=[3, 2]),
            rrb.Vertical(rho, series, log, row_shares=[2, 2, 2]),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )
