"""``fleet worlds``: list the world library, show a world (and draw it), check world files."""

from __future__ import annotations

import argparse
import math
import sys

#: ``fleet worlds check`` warns when the body can see less of the boundary than this share.
REACH_WARN = 0.995


def add_parser(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "worlds", help="list, show and check world files",
        description="List the world library, show or draw one world, check world files.",
    )
    verbs = parser.add_subparsers(dest="worlds_verb", metavar="ACTION", parser_class=type(parser))
    verbs.required = True

    p_list = verbs.add_parser("list", help="the library worlds, one line each",
                              description="List the library worlds: name, obstacles, starts, figure.")
    p_list.set_defaults(func=_list)

    p_show = verbs.add_parser("show", help="describe one world (optionally draw it to a PNG)",
                              description="Describe one world; --png draws it.")
    p_show.add_argument("world", metavar="NAME|PATH", help="library name (e.g. fig7) or world file")
    p_show.add_argument("--png", metavar="FILE", help="write a drawing of the world to FILE")
    p_show.add_argument("--size", type=int, default=800, metavar="PX",
                        help="longer side of the PNG in pixels (default 800)")
    p_show.set_defaults(func=_show)

    p_check = verbs.add_parser("check", help="validate world files; exit 2 on any problem",
                               description="Validate world files: each problem is printed as "
                               "file:line: key: problem; exit code 2 if there is any.")
    p_check.add_argument("paths", nargs="+", metavar="PATH", help="world files or library names")
    p_check.add_argument("--body", choices=("tank", "point"), default="tank",
                         help="also warn where this body does not fit: gaps narrower than it "
                         "needs, room it cannot get to from the first start (default tank)")
    p_check.set_defaults(func=_check)


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else ""


def _list(args: argparse.Namespace) -> int:
    import worlds

    for name in worlds.library_names():
        w = worlds.load_world(name)
        n_ob, n_st = len(w.obstacles), len(w.starts)
        print(f"{name:10s} {n_ob:3d} obstacle{'s' * (n_ob != 1)} {' ' * (n_ob == 1)} "
              f"{n_st} start{'s' * (n_st != 1)}  "
              f"{w.width_m:.2f} x {w.height_m:.2f} m  {_first_line(w.note)}")
    return 0


def _show(args: argparse.Namespace) -> int:
    import worlds

    w = worlds.load_world(args.world)
    x0, y0, x1, y1 = w.domain
    print(f"world    {w.name}" + (f"  ({w.source})" if w.source else ""))
    print(f"domain   [{x0:.3f}, {y0:.3f}, {x1:.3f}, {y1:.3f}] m  (scale {w.scale:g} m per unit)")
    print(f"disjoint {str(w.disjoint).lower()}   robot radius {w.robot_radius_m:g} m")
    print(f"obstacles {len(w.obstacles)}:")
    for ob in w.obstacles:
        if ob.circle is not None:
            cx, cy, r = ob.circle
            shape = f"centre ({cx:.3f}, {cy:.3f}) m, radius {r:.3f} m"
        else:
            n = sum(len(p.exterior.coords) - 1 + sum(len(h.coords) - 1 for h in p.interiors)
                    for p in getattr(ob.geometry, "geoms", [ob.geometry]))
            shape = f"{n} vertices"
        print(f"  {ob.name:14s} {ob.kind.value:8s} area {ob.geometry.area:7.4f} m^2  {shape}")
    print(f"starts {len(w.starts)}:")
    for k, s in enumerate(w.starts):
        print(f"  robot {k}: ({s.x:.3f}, {s.y:.3f}) m, yaw {math.degrees(s.yaw):.1f} deg")
    if w.target is not None:
        print(f"target ({w.target[0]:.3f}, {w.target[1]:.3f}) m")
    if w.note:
        print("note:")
        for line in w.note.strip().splitlines():
            print(f"  {line}")
    if args.png:
        from worlds.draw import render_png

        render_png(w, args.png, size_px=args.size)
        print(f"wrote {args.png}", file=sys.stderr)
    return 0


def _check(args: argparse.Namespace) -> int:
    import worlds

    bad = 0
    for path in args.paths:
        problems = worlds.check_world_file(path)
        if problems:
            bad += 1
            for line in problems:
                print(line)
            continue
        warnings = _fit_warnings(path, args.body)
        for line in warnings:
            print(f"{path}: warning: {line}")
        print(f"{path}: ok" + (f" ({len(warnings)} warning(s) for the {args.body})" if warnings else ""),
              file=sys.stderr)
    return 2 if bad else 0


def _fit_warnings(path: str, body: str) -> list[str]:
    """:func:`worlds.gaps.fit_report` for ``body`` in the world as a run would build it
    (a generated Fig. 5 world enlarged for the body)."""
    from fleet.config import RunConfig
    from fleet.run.bodies import body_plan, fit_world
    from fleet.run.runner import resolve_world
    from worlds.gaps import fit_report

    import numpy as np

    from fleet import metrics
    from fleet.reachable import reachable_mask

    world = resolve_world(path)
    plan = body_plan(RunConfig(world=path, body=body), world)
    world = fit_world(world, plan)
    lines = fit_report(world, plan.buffer_m)
    samples = metrics.boundary_samples(world)
    if world.starts and samples.shape[0]:
        start = np.array([[world.starts[0].x, world.starts[0].y]])
        share = float(reachable_mask(world, plan.buffer_m, start, samples).mean())
        if share < REACH_WARN:
            lines.append(f"the {body} can see at most {100 * share:.1f} % of the obstacle boundary "
                         f"from where it can go from start 0")
    return lines
