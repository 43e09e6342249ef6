"""Drawing a world with matplotlib (object-oriented API on the Agg canvas: no pyplot, no
global backend switch)."""

from __future__ import annotations

import math
import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch, Rectangle
from matplotlib.path import Path as MplPath

from worlds.model import World
from worlds.palette import robot_hex

_OBSTACLE_FACE = "#8c8c8c"
_OBSTACLE_EDGE = "#303030"


def _polygon_path(geom) -> MplPath:
    verts, codes = [], []
    for poly in getattr(geom, "geoms", [geom]):
        for ring in [poly.exterior, *poly.interiors]:
            xy = np.asarray(ring.coords)
            verts.extend(xy.tolist())
            codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
    return MplPath(verts, codes)


def draw_world(world: World, ax, *, labels: bool = True) -> None:
    """Draw domain, obstacles, start poses and target on ``ax``.

    Start ``k`` is robot ``k``'s (numbered from 0, as runs and recordings number robots),
    drawn in that robot's colour (:mod:`worlds.palette`)."""
    x0, y0, x1, y1 = world.domain
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=2.0, ec="black"))
    for ob in world.obstacles:
        ax.add_patch(PathPatch(_polygon_path(ob.geometry), fc=_OBSTACLE_FACE, ec=_OBSTACLE_EDGE, lw=0.8))
    arrow = 0.06 * max(world.width_m, world.height_m)
    for k, pose in enumerate(world.starts):
        colour = robot_hex(k)
        ax.plot([pose.x], [pose.y], marker="o", ms=7, color=colour)
        ax.annotate("", xy=(pose.x + arrow * math.cos(pose.yaw), pose.y + arrow * math.sin(pose.yaw)),
                    xytext=(pose.x, pose.y), arrowprops=dict(arrowstyle="->", color=colour, lw=1.5))
        if labels:
            ax.text(pose.x, pose.y - 0.6 * arrow, f"robot {k}", color=colour, ha="center",
                    va="top")
    if world.target is not None:
        ax.plot([world.target[0]], [world.target[1]], marker="D", ms=9, color="gold", mec="black")
    pad = 0.03 * max(world.width_m, world.height_m)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if labels:
        n_ob, n_st = len(world.obstacles), len(world.starts)
        ax.set_title(f"{world.name}: {n_ob} obstacle{'s' * (n_ob != 1)}, {n_st} start{'s' * (n_st != 1)}")


def render_png(world: World, path: str | os.PathLike, *, size_px: int = 800) -> None:
    """Write a PNG of ``world`` about ``size_px`` pixels on its longer side."""
    if size_px < 100:
        raise ValueError(f"render_png: size_px must be >= 100, got {size_px}")
    dpi = 100
    aspect = world.height_m / world.width_m
    w_in = size_px / dpi
    fig = Figure(figsize=(w_in, max(w_in * aspect, 0.3 * w_in)) if aspect <= 1 else (w_in / aspect, w_in),
                 dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_world(world, ax)
    fig.tight_layout()
    fig.savefig(os.fspath(path), format="png")
