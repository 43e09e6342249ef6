"""Reading back the default layout a recording stores: its views, their entity filters, the
time panel's timeline (to check what a viewer will show without opening one)."""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rerun.chunk import RrdReader

from fleet.recording.readback import _norm, _one


@dataclass(frozen=True)
class BlueprintView:
    """One view of a recording's stored layout.

    Attributes
    ----------
    name : str
    view_class : str
        Rerun's view class: ``"3D"``, ``"2D"``, ``"TimeSeries"``, ``"TextLog"``...
    origin : str
        The view's space origin (leading ``/``).
    contents : tuple of str
        Its entity filter, one rule a line (``"+ /world/**"``), ``$origin`` substituted.
    """

    name: str
    view_class: str
    origin: str
    contents: tuple[str, ...]

    def includes(self, path: str) -> bool:
        """Whether the view's filter takes entity ``path``, by rerun's rule: the most
        specific matching rule wins (an exact path over a subtree, a longer subtree over
        a shorter one), the last of equally specific ones; no match excludes."""
        p = _norm(path).rstrip("/") or "/"
        best: tuple[int, int, int] | None = None
        keep = False
        for order, rule in enumerate(self.contents):
            sign, _, expr = rule.strip().partition(" ")
            expr = expr.strip() if sign in "+-" and expr else rule.strip()
            sign = sign if sign in ("+", "-") else "+"
            subtree = expr.endswith("/**")
            root = (expr[:-3] if subtree else expr).rstrip("/") or "/"
            if subtree:
                hit = root == "/" or p == root or p.startswith(root + "/")
            else:
                hit = p == root
            if not hit:
                continue
            rank = (0 if root == "/" else root.count("/"), 0 if subtree else 1, order)
            if best is None or rank >= best:
                best, keep = rank, sign == "+"
        return keep


def blueprint_layout(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The default layout stored in a recording: ``{"views": {name: BlueprintView},
    "timeline": the time panel's timeline or None}``; no views without a blueprint."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = RrdReader(Path(path))
        stores = reader.blueprints()
        if not stores:
            return {"views": {}, "timeline": None}
        views: dict[str, dict[str, Any]] = {}
        timeline = None
        for chunk in reader.stream(store=stores[0]):
            batch = chunk.to_record_batch()
            names = batch.schema.names
            parts = chunk.entity_path.strip("/").split("/")
            if parts[0] == "view" and len(parts) >= 2:
                entry = views.setdefault(parts[1], {})
                for column, key in (("ViewBlueprint:display_name", "name"),
                                    ("ViewBlueprint:class_identifier", "view_class"),
                                    ("ViewBlueprint:space_origin", "origin"),
                                    ("ViewContents:query", "contents")):
                    if column in names:
                        values = [v for v in batch.column(column).to_pylist() if v]
                        if values:
                            entry[key] = values[-1] if key == "contents" else _one(values[-1])
            for name in names:
                if name.endswith(":timeline") and "TimePanel" in name:
                    values = [v for v in batch.column(name).to_pylist() if v]
                    if values:
                        timeline = _one(values[-1])
    out = {}
    for entry in views.values():
        if "name" not in entry:
            continue
        origin = _norm(str(entry.get("origin") or "/"))
        rules = tuple(str(r).replace("$origin", origin.rstrip("/"))
                      for r in entry.get("contents") or ["$origin/**"])
        out[entry["name"]] = BlueprintView(entry["name"], str(entry.get("view_class", "")),
                                           origin, rules)
    return {"views": dict(sorted(out.items())), "timeline": timeline}


def blueprint_views(path: str | os.PathLike[str]) -> dict[str, str]:
    """The default layout stored in a recording: view name -> view class
    (``"3D"``, ``"2D"``, ``"TimeSeries"``, ``"TextLog"``...); empty without a blueprint."""
    return {name: v.view_class for name, v in blueprint_layout(path)["views"].items()}
