"""The default viewer layout of a run recording.

Left: the 3-D scene (world, robots, LIDAR, visibility polygons, horizons, map), seen
obliquely from the south and framed on the arena, above a top-down view of the same
scene (the map: x east to the right, y north up). Right: one ``rho(theta)`` plot per robot
(tabs), the metric time series split by unit (fractions: exploration apart from the link's
loss, whose legend would otherwise cover the rising curves; a count, metres, milliseconds,
so that no series is flattened by another's scale; each legend in the corner its curves
leave empty: rising ones start low on the left, falling ones end low on the right, and
the fractions' axis reaches above 1), and the decision log beside a page that explains the recording.
The time panel opens on the ``step`` timeline.

Every view holds only what it can draw: the 3-D views take every 3-D path but the
``rho`` plots, which are 2-D (:func:`view_contents` lists each view's filter;
``tests/fleet/test_recording_view.py`` checks them against what a run logs).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import rerun as rr
import rerun.blueprint as rrb

from fleet.recording import colors
from fleet.recording import entities as ent

#: Per-robot series of the time series views: (entity path of a robot, legend name).
_ROBOT_SERIES = (
    (lambda r: ent.metric("steps", r), "steps"),
    (lambda r: ent.metric("open_horizons", r), "open horizons"),
    (lambda r: ent.metric("path_length", r), "driven"),
    (lambda r: ent.metric("planned_length", r), "planned"),
    (ent.link_loss, "loss"),
    (ent.link_latency, "latency"),
)


def series_styles(robot_ids: Sequence[int]) -> dict[str, rr.SeriesLines]:
    """Each robot's series drawn in the robot's colour and named after it (blueprint
    overrides: the recording's data stay as logged)."""
    return {
        f"/{path(r)}": rr.SeriesLines(colors=[colors.robot_color(r)], names=[f"{name} robot {r}"])
        for r in robot_ids for path, name in _ROBOT_SERIES
    }

def metric_views(robot_ids: Sequence[int]) -> list[tuple[str, list[str], str,
                                                          tuple[float, float] | None]]:
    """The time series views, one per unit: ``(name, entity filters, legend corner,
    y range or None)``. A metric whose name :mod:`.entities` gives no unit is in the
    recording but in none of these plots."""
    return [
        ("Exploration (fraction)",
         [f"+ /{ent.metric(m)}/**" for m in ent.FRACTION_METRICS], "LeftTop", (0.0, 1.6)),
        ("Link loss (fraction)", [f"+ /{ent.link_loss(r)}" for r in robot_ids], "RightTop", (0.0, 1.0)),
        ("Vantage steps (count)",
         [f"+ /{ent.metric(m)}/**" for m in ent.STEP_METRICS], "LeftTop", None),
        ("Open horizons (count)",
         [f"+ /{ent.metric(m)}/**" for m in ent.HORIZON_METRICS], "RightTop", None),
        ("Distance driven and planned (m)",
         [f"+ /{ent.metric(m)}/**" for m in ent.DISTANCE_METRICS], "LeftTop", None),
        ("Link latency (ms)", [f"+ /{ent.link_latency(r)}" for r in robot_ids],
         "RightBottom", None),
    ]


def _takes(rule: str, path: str) -> bool:
    """Whether an including rule (``"+ /a/**"`` or ``"+ /a/b"``) takes ``path``."""
    sign, _, expr = rule.partition(" ")
    if sign != "+":
        return False
    root = expr[:-3] if expr.endswith("/**") else expr
    return path == root or (expr.endswith("/**") and path.startswith(root + "/"))


def _top_down_eye(domain: tuple[float, float, float, float] | None) -> rrb.EyeControls3D | None:
    """Straight down on the arena's centre, +y (north) up on the screen."""
    if domain is None:
        return None
    xmin, ymin, xmax, ymax = domain
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    height = 1.25 * max(xmax - xmin, ymax - ymin, 1e-3)
    return rrb.EyeControls3D(
        kind=rrb.components.Eye3DKind.Orbital,
        position=(cx, cy, height), look_target=(cx, cy, 0.0), eye_up=(0.0, 1.0, 0.0),
    )


def _oblique_eye(domain: tuple[float, float, float, float] | None) -> rrb.EyeControls3D | None:
    """From the south, 40 degrees above the ground, the whole arena in sight."""
    if domain is None:
        return None
    xmin, ymin, xmax, ymax = domain
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    size = max(xmax - xmin, ymax - ymin, 1e-3)
    reach = 1.15 * size
    elevation = math.radians(40.0)
    return rrb.EyeControls3D(
        kind=rrb.components.Eye3DKind.Orbital,
        position=(cx, cy - reach * math.cos(elevation), reach * math.sin(elevation)),
        look_target=(cx, cy, 0.0), eye_up=(0.0, 0.0, 1.0),
    )


def _rho_bounds(domain: tuple[float, float, float, float] | None) -> rrb.VisualBounds2D:
    """Frame ``theta`` in ``[-pi, pi]`` and ranges up to the arena's diagonal (metres), in
    the view's frame, where the plots' flip puts range ``rho`` at ``y = -rho``."""
    top = 5.0 if domain is None else math.hypot(domain[2] - domain[0], domain[3] - domain[1])
    return rrb.VisualBounds2D(x_range=(-math.pi, math.pi), y_range=(-1.05 * top, 0.05 * top))


def scene_contents(robot_ids: Sequence[int]) -> list[str]:
    """The 3-D views' filter: every 3-D path, without the 2-D ``rho`` plots."""
    return [
        f"+ /{ent.WORLD}/**",
        f"+ /{ent.ROBOTS}/**",
        f"+ /{ent.PERCEPTION}/**",
        f"+ /{ent.MAP}/**",
        *(f"- /{ent.perception_rho_root(r)}/**" for r in robot_ids),
    ]


def view_contents(robot_ids: Sequence[int]) -> dict[str, tuple[str, list[str]]]:
    """Every view of the default layout: name -> (view class, entity filters).

    The classes are rerun's (``"3D"``, ``"2D"``, ``"TimeSeries"``, ``"TextLog"``,
    ``"TextDocument"``); a filter is ``"+ path"`` or ``"- path"``, ``/**`` taking a
    subtree (rerun has no other wildcard).
    """
    out = {
        "3-D scene": ("3D", scene_contents(robot_ids)),
        "Map (top-down)": ("3D", scene_contents(robot_ids)),
    }
    for r in robot_ids:
        out[f"rho(theta) robot {r}"] = ("2D", [f"+ /{ent.perception_rho_root(r)}/**"])
    for name, filters, _, _ in metric_views(robot_ids):
        out[name] = ("TimeSeries", filters)
    out["Decisions and events"] = ("TextLog", [f"+ /{ent.EVENTS}"])
    out["About this recording"] = ("TextDocument", [f"+ /{ent.ABOUT}"])
    return out


def default_blueprint(
    robot_ids: Sequence[int] = (),
    domain: tuple[float, float, float, float] | None = None,
) -> rrb.Blueprint:
    """Build the default layout.

    Parameters
    ----------
    robot_ids : sequence of int
        Robots that get their own ``rho(theta)`` tab.
    domain : (xmin, ymin, xmax, ymax) or None
        Arena rectangle in metres, to frame the 3-D views on it.
    """
    robot_ids = list(robot_ids)
    contents = view_contents(robot_ids)
    scene = rrb.Spatial3DView(name="3-D scene", origin="/", contents=contents["3-D scene"][1],
                              eye_controls=_oblique_eye(domain))
    top = rrb.Spatial3DView(name="Map (top-down)", origin="/",
                            contents=contents["Map (top-down)"][1],
                            eye_controls=_top_down_eye(domain))
    bounds = _rho_bounds(domain)
    rho_views = [
        rrb.Spatial2DView(name=f"rho(theta) robot {r}", origin=f"/{ent.perception_root(r)}",
                          contents=contents[f"rho(theta) robot {r}"][1], visual_bounds=bounds)
        for r in robot_ids
    ]
    styles = series_styles(robot_ids)
    series = [
        rrb.TimeSeriesView(
            name=name, origin="/", contents=contents[name][1],
            plot_legend=rrb.PlotLegend(corner=getattr(rrb.components.Corner2D, corner),
                                       visible=True),
            axis_y=rrb.ScalarAxis(range=y_range) if y_range is not None else None,
            overrides={p: style for p, style in styles.items()
                       if any(_takes(f, p) for f in filters)},
        )
        for name, filters, corner, y_range in metric_views(robot_ids)
    ]
    log = rrb.TextLogView(name="Decisions and events", origin="/",
                          contents=contents["Decisions and events"][1])
    about = rrb.TextDocumentView(name="About this recording", origin="/",
                                 contents=contents["About this recording"][1])
    right: list[rrb.Container | rrb.View] = []
    shares: list[float] = []
    if rho_views:
        right.append(rrb.Tabs(*rho_views))
        shares.append(2)
    right.extend([rrb.Grid(*series, grid_columns=2), rrb.Tabs(log, about)])
    shares.extend([5, 2])
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, top, row_shares=[1, 1]),
            rrb.Vertical(*right, row_shares=shares),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=ent.STEP, state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )
