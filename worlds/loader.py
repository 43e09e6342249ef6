"""Reading and validating world files.

A world file is TOML, in the paper's units (its worlds live in ``[-1, 1]^2``) multiplied by
``scale`` metres per unit on load; angles in degrees where a key ends in ``_deg``.

=====================  =================================================================
top-level key          meaning
=====================  =================================================================
``name``               optional; default: the file stem
``note``               which paper figure the world stands for, and what was guessed
``scale = 2.0``        metres per unit
``domain``             ``[xmin, ymin, xmax, ymax]``, units (required)
``disjoint = false``   if true, obstacles must not touch or overlap
``robot_radius_m``     footprint radius, metres (default 0.2), that starts must keep clear
``target = [x, y]``    optional target, units
``origin``             optional ``[lat_deg, lon_deg]`` or ``[lat_deg, lon_deg, alt_m]``: where
                       the world's (0, 0) is on the Earth (WGS 84), for the vehicles'
                       HOME_POSITION (default: :data:`worlds.model.DEFAULT_ORIGIN`)
``[[starts]]``         ``x``, ``y``, ``yaw_deg = 0``: one table per robot (required unless a
                       generator supplies them)
``[[obstacles]]``      see :mod:`worlds.obstacle_specs`
``[generator]``        ``kind = "fig5"`` (``seed``) or ``kind = "random"`` (``seed``,
                       ``count``, ``size_range = [min, max]`` units, ``nonconvexity``,
                       ``min_gap`` units, ``lobes = [1, 2, 3]``, ``n_starts = 1``): the
                       obstacles (and, without ``[[starts]]``, the starts) are generated
=====================  =================================================================

Every problem is reported as ``file:line: key: problem`` and the loader keeps going, so one
:class:`~worlds.errors.WorldError` lists them all.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from pathlib import Path

import numpy as np

from worlds import checks
from worlds.errors import WorldError
from worlds.generate import (FIG5_COUNT, FIG5_LOBES, FIG5_MIN_GAP_M, FIG5_NONCONVEXITY,
                             FIG5_SIZE_RANGE_M, fig5_world, random_obstacles, random_starts)
from worlds.model import MAX_EXTENT_M, MAX_SCALE, Obstacle, Pose2, World, origin_problem
from worlds.obstacle_specs import ObstacleContext, read_obstacle
from worlds.reader import Reader
from worlds.toml_lines import key_lines

LIBRARY_DIR = Path(__file__).with_name("library")
MAX_GENERATED = 1000
"""Largest ``count`` of obstacles (and ``n_starts``) a ``[generator]`` may ask for."""

_TOP_KEYS = ("name", "note", "scale", "domain", "disjoint", "robot_radius_m", "target",
             "origin", "starts", "obstacles", "generator")
_START_KEYS = ("x", "y", "yaw_deg")
_GEN_KEYS = {
    "fig5": ("kind", "seed"),
    "random": ("kind", "seed", "count", "size_range", "nonconvexity", "min_gap", "lobes", "n_starts"),
}


def library_names() -> list[str]:
    """Names of the worlds in the library, sorted."""
    return sorted(p.stem for p in LIBRARY_DIR.glob("*.toml"))


def library_path(name: str) -> Path:
    return LIBRARY_DIR / f"{name}.toml"


def _display(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)


def resolve(ref: str | os.PathLike) -> Path:
    """The file a world reference names: a library name (``"fig7"``) or a path."""
    text = os.fspath(ref)
    if text in library_names():
        return library_path(text)
    path = Path(text)
    if path.is_file():
        return path
    if path.is_dir():
        raise WorldError([f"{text}:0: (file): is a folder, not a world file"])
    raise WorldError([f"{text}:0: (file): no such file or library world "
                      f"(library: {', '.join(library_names())})"])


def load_world(ref: str | os.PathLike) -> World:
    """Load and validate a world: a library name (``"fig7"``), a path to a TOML file, or
    ``fig5@<seed>``, the generated world of the paper's statistics experiment
    (:func:`worlds.generate.fig5_world`, twelve random non-convex obstacles).

    Raises
    ------
    WorldError
        Listing every problem as ``"file:line: key: problem"``.
    """
    text = os.fspath(ref)
    name, sep, seed_text = text.partition("@")
    if sep and not Path(text).exists():
        return _generated(text, name, seed_text)
    path = resolve(ref)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError([f"{_display(path)}:0: (file): cannot read: {exc}"]) from None
    return parse_world(text, source=path)


def _generated(ref: str, name: str, seed_text: str) -> World:
    if name != "fig5":
        raise WorldError([f"{ref}:0: (world): only fig5@<seed> names a generated world"])
    try:
        seed = int(seed_text)
    except ValueError:
        raise WorldError([f"{ref}:0: (world): the seed after @ must be an integer"]) from None
    if seed < 0:
        raise WorldError([f"{ref}:0: (world): the seed after @ must be >= 0"])
    return fig5_world(seed)


def check_world_file(ref: str | os.PathLike) -> list[str]:
    """Every problem of a world file (empty when it loads)."""
    try:
        load_world(ref)
    except WorldError as err:
        return err.problems
    return []


def parse_world(text: str, *, source: str | os.PathLike | None = None, name: str | None = None) -> World:
    """Validate the TOML text of a world file and build the :class:`World`.

    ``source`` names the file in messages (and is where relative raster paths start);
    ``name`` overrides the world's name (default: ``name`` key, else the file stem).
    """
    src = Path(source) if source is not None else None
    shown = _display(src) if src is not None else "<string>"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column \d+\)", msg)
        line = int(m.group(1)) if m else (text.count("\n") + 1 if "end of document" in msg else 0)
        raise WorldError([f"{shown}:{line}: (syntax): {msg}"]) from None
    rd = Reader(shown, key_lines(text))
    world = _build(rd, data, src, name)
    if rd.count or world is None:
        raise WorldError(rd.messages())
    return world


def _build(rd: Reader, data: dict, src: Path | None, name_override: str | None) -> World | None:
    top = ()
    rd.check_keys(data, top, _TOP_KEYS)
    name = rd.string(data, top, "name", None) or name_override or (src.stem if src else "world")
    note = rd.string(data, top, "note", "")
    scale = rd.number(data, top, "scale", 2.0, positive=True, maximum=MAX_SCALE)
    disjoint = rd.boolean(data, top, "disjoint", False)
    robot_r = rd.number(data, top, "robot_radius_m", 0.2, positive=True)
    dom = rd.numbers(data, top, "domain", length=4)
    if dom is not None and not (dom[0] < dom[2] and dom[1] < dom[3]):
        rd.problem(("domain",), f"needs xmin < xmax and ymin < ymax, got {dom.tolist()}")
        dom = None
    s = scale if scale is not None else 1.0
    if dom is not None and float(np.max(np.abs(dom))) * s > MAX_EXTENT_M:
        rd.problem(("domain",), f"reaches {float(np.max(np.abs(dom))) * s:.4g} m from the origin "
                   f"(scale {s:g} m per unit): a world must lie within {MAX_EXTENT_M:g} m of it")
        dom = None
    domain = None if dom is None else tuple(float(v) * s for v in dom)

    # obstacles, listed or generated
    items: list[tuple[tuple, Obstacle]] = []
    ctx = ObstacleContext(rd, s, None if dom is None else tuple(dom), src.parent if src else None)
    for i, table in enumerate(rd.tables(data, top, "obstacles")):
        items.extend((("obstacles", i), ob) for ob in read_obstacle(ctx, table, ("obstacles", i)))
    generated_starts: tuple[Pose2, ...] = ()
    gen = rd.table(data, top, "generator", None)
    if gen is not None:
        if data.get("obstacles"):
            rd.problem(("generator",), "cannot be combined with [[obstacles]]: the generator makes them all")
        elif domain is not None and robot_r is not None:
            generated = _generate(rd, gen, domain, s, robot_r, wants_starts="starts" not in data)
            if generated is not None:
                obstacles, generated_starts = generated
                items.extend((("generator",), ob) for ob in obstacles)

    # starts and target
    starts: list[tuple[tuple, Pose2]] = []
    for i, table in enumerate(rd.tables(data, top, "starts")):
        path = ("starts", i)
        rd.check_keys(table, path, _START_KEYS)
        x = rd.number(table, path, "x")
        y = rd.number(table, path, "y")
        yaw = rd.number(table, path, "yaw_deg", 0.0)
        if None not in (x, y) and max(abs(x), abs(y)) * s > 2.0 * MAX_EXTENT_M:
            rd.problem(path, f"({x:.4g}, {y:.4g}) (x {s:g} m per unit) is far outside the world")
            x = None
        if None not in (x, y, yaw):
            wrapped = (math.radians(yaw) + math.pi) % (2.0 * math.pi) - math.pi
            starts.append((path, Pose2(x * s, y * s, wrapped)))
    if "starts" in data and not data["starts"] and isinstance(data["starts"], list):
        rd.problem(("starts",), "needs at least one start")
    if "starts" not in data:
        if gen is None:
            rd.problem(("starts",), "missing (required): at least one [[starts]] table with x and y",
                       line=1)
        else:
            starts = [(("generator",), p) for p in generated_starts]
    target_xy = rd.numbers(data, top, "target", None, length=2)
    origin = _origin(rd, data)

    if rd.count or domain is None:
        return None
    checks.check_obstacles(rd, domain, items, bool(disjoint))
    checks.check_starts(rd, domain, items, starts, robot_r)
    target = None
    if target_xy is not None:
        target = (float(target_xy[0]) * s, float(target_xy[1]) * s)
        checks.check_target(rd, domain, items, ("target",), np.asarray(target))
    if rd.count:
        return None
    return World(name=name, domain=domain, obstacles=tuple(ob for _, ob in items),
                 starts=tuple(p for _, p in starts), target=target, scale=s, note=note,
                 disjoint=bool(disjoint), source=src, robot_radius_m=robot_r, origin=origin)


def _origin(rd: Reader, data: dict) -> tuple[float, float, float] | None:
    if "origin" not in data:
        return None
    values = rd.numbers(data, (), "origin", None)
    if values is None:
        return None
    if len(values) not in (2, 3):
        rd.problem(("origin",), f"expected [lat_deg, lon_deg] or [lat_deg, lon_deg, alt_m], "
                   f"got {len(values)} numbers")
        return None
    origin = (float(values[0]), float(values[1]), float(values[2]) if len(values) == 3 else 0.0)
    problem = origin_problem(origin)
    if problem:
        rd.problem(("origin",), problem)
        return None
    return origin


def _generate(rd: Reader, gen: dict, domain, s: float, robot_r: float, wants_starts: bool):
    path = ("generator",)
    kind = rd.string(gen, path, "kind", choices=tuple(_GEN_KEYS))
    if kind is None:
        return None
    rd.check_keys(gen, path, _GEN_KEYS[kind])
    seed = rd.integer(gen, path, "seed", minimum=0)
    if kind == "fig5":
        params = dict(count=FIG5_COUNT, size_range_m=FIG5_SIZE_RANGE_M, nonconvexity=FIG5_NONCONVEXITY,
                      min_gap_m=FIG5_MIN_GAP_M, lobes=FIG5_LOBES)
        n_starts = 1
    else:
        count = rd.integer(gen, path, "count", minimum=0, maximum=MAX_GENERATED)
        size = rd.numbers(gen, path, "size_range", length=2)
        nonconvexity = rd.number(gen, path, "nonconvexity", 0.5, minimum=0.0, maximum=0.9)
        gap = rd.number(gen, path, "min_gap", minimum=0.0)
        lobes = rd.numbers(gen, path, "lobes", [1, 2, 3], min_length=1, integer=True)
        n_starts = rd.integer(gen, path, "n_starts", 1, minimum=1, maximum=MAX_GENERATED)
        if size is not None and not (0 < size[0] <= size[1]):
            rd.problem(path + ("size_range",), f"needs 0 < min <= max, got {size.tolist()}")
            size = None
        if lobes is not None and np.any(lobes < 1):
            rd.problem(path + ("lobes",), f"must all be >= 1, got {lobes.tolist()}")
            lobes = None
        if any(v is None for v in (count, size, nonconvexity, gap, lobes, n_starts)):
            return None
        params = dict(count=count, size_range_m=(size[0] * s, size[1] * s), nonconvexity=nonconvexity,
                      min_gap_m=gap * s, lobes=tuple(int(k) for k in lobes))
    if seed is None:
        return None
    rng = np.random.default_rng(seed)
    try:
        obstacles = random_obstacles(rng, domain=domain, **params)
        starts = random_starts(rng, obstacles, domain, n_starts, max(0.3, robot_r)) if wants_starts else ()
    except ValueError as exc:
        rd.problem(path, str(exc))
        return None
    return obstacles, starts
