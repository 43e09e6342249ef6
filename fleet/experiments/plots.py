"""Figures drawn as the paper draws them, in the paper's units.

The paper plots every world on ``[-1, 1]^2`` with axes ``x`` and ``y`` in its own units;
our worlds are scaled (``scale`` metres per unit, 2 by default), so the figures divide
every length by the world's scale and say so on the axes (a world written in metres, such
as ``platform``, keeps metres). matplotlib's object-oriented API on the Agg canvas: no
pyplot state, nothing global switched.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath

import worlds

from worlds.palette import ROBOT_HEX as ROBOT_COLOURS  # each robot's colour in every output


def figure(nrows: int = 1, ncols: int = 1, *, size: tuple[float, float] = (4.6, 4.4)) -> tuple[Figure, list]:
    """A figure of ``nrows x ncols`` panels of ``size`` inches each; the panels row by row."""
    fig = Figure(figsize=(size[0] * ncols, size[1] * nrows), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return fig, [ax for row in axes for ax in row]


def save(fig: Figure, path: Path, *, legend_from: Any = None, ncol: int = 4) -> str:
    """Write ``fig`` as PNG to ``path``; returns the file name. With ``legend_from`` (an
    axes), its labelled artists make one legend below all panels, covering none of them."""
    if legend_from is not None:
        handles, labels = legend_from.get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.09, 1, 1))
    else:
        fig.tight_layout()
    fig.savefig(path, format="png", dpi=100)
    return Path(path).name


def unit_of(world: worlds.World) -> tuple[float, str]:
    """``(divide_by, label)``: the world's length unit for the axes."""
    if world.scale == 1.0:
        return 1.0, "m"
    return float(world.scale), f"paper units, 1 = {world.scale:g} m"


def _rings(geom) -> list[np.ndarray]:
    out = []
    for poly in getattr(geom, "geoms", [geom]):
        if poly.is_empty:
            continue
        out.append(np.asarray(poly.exterior.coords))
        out.extend(np.asarray(r.coords) for r in poly.interiors)
    return out


def draw_obstacles(ax: Any, world: worlds.World, *, face: str | None = "0.55", edge: str = "0.2",
                   lw: float = 0.8, label: str | None = None, zorder: float = 2) -> None:
    """The obstacles in the world's unit (:func:`unit_of`): filled with ``face`` (None for
    outlines only), outlined in ``edge``; the domain's walls in black; the axes fitted."""
    k, unit = unit_of(world)
    first = True
    for ob in world.obstacles:
        rings = _rings(ob.geometry)
        if face is not None:
            verts, codes = [], []
            for ring in rings:
                verts.extend((ring / k).tolist())
                codes.extend([MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 2) + [MplPath.CLOSEPOLY])
            ax.add_patch(PathPatch(MplPath(verts, codes), fc=face, ec="none", zorder=zorder))
        for ring in rings:
            ax.plot(ring[:, 0] / k, ring[:, 1] / k, "-", color=edge, lw=lw, zorder=zorder + 0.1,
                    label=label if first else None)
            first = False
    x0, y0, x1, y1 = (v / k for v in world.domain)
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], "-", color="black", lw=1.2, zorder=zorder)
    pad = 0.02 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")


def draw_paths(ax: Any, world: worlds.World, vantage_points: list, *, upto: int | None = None,
               labels: bool = True, colour: str | None = None, lw: float = 1.3) -> None:
    """Each robot's vantage points as a path: circle at the start, dots at the vantage
    points, star at the last one drawn (the first ``upto`` of each robot, all by default).
    Robots are numbered from 0 and drawn in their colours, as everywhere in the project."""
    k, _ = unit_of(world)
    for i, path in enumerate(vantage_points):
        p = np.asarray(path, dtype=float).reshape(-1, 3)[: upto if upto is not None else None, :2] / k
        if not p.size:
            continue
        c = colour or ROBOT_COLOURS[i % len(ROBOT_COLOURS)]
        ax.plot(p[:, 0], p[:, 1], "-o", color=c, ms=4, lw=lw, zorder=5,
                label=f"robot {i} ({len(p)} vantage points)" if labels else None)
        ax.plot(p[0, 0], p[0, 1], "o", color=c, ms=10, mfc="none", mew=2, zorder=6)
        ax.plot(p[-1, 0], p[-1, 1], "*", color=c, ms=14, mec="black", mew=0.6, zorder=6)


def shade_visible(ax: Any, world: worlds.World, xs: np.ndarray, ys: np.ndarray, visible: np.ndarray,
                  *, light: str = "#f4f1de", dark: str = "#3d405b",
                  labels: tuple[str, str] | None = None) -> None:
    """Light where ``visible (ny, nx)`` holds on the grid nodes ``xs``, ``ys`` (metres),
    dark elsewhere, as the paper's visibility maps; ``labels`` (light, dark) put both
    shades in the legend."""
    from matplotlib.colors import ListedColormap

    k, _ = unit_of(world)
    hx = (xs[1] - xs[0]) / 2
    hy = (ys[1] - ys[0]) / 2
    ax.imshow(visible.astype(float), origin="lower", cmap=ListedColormap([dark, light]), vmin=0, vmax=1,
              extent=((xs[0] - hx) / k, (xs[-1] + hx) / k, (ys[0] - hy) / k, (ys[-1] + hy) / k),
              interpolation="nearest", zorder=0)
    if labels is not None:
        for colour, label in zip((light, dark), labels):
            ax.plot([], [], "s", color=colour, mec="0.5", mew=0.4, label=label)


def marker_legend(ax: Any, **kw: Any) -> None:
    """A legend of everything labelled on ``ax``, small, outside nothing."""
    ax.legend(fontsize=7, framealpha=0.85, **kw)
