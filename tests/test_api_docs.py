"""docs/API.md: every Python block runs, in order, in one namespace, from a fresh folder.

The page is the public API's documentation; this test keeps it true. The blocks print and
assert what they show, so a wrong example fails here.
"""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "API.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_readme_quick_start_links_the_api_page():
    readme = (ROOT / "README.md").read_text()
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert "docs/API.md" in quick


def test_every_example_of_the_api_page_runs(tmp_path, monkeypatch, capsys):
    blocks = python_blocks(PAGE.read_text())
    assert len(blocks) >= 10
    shutil.copytree(ROOT / "examples", tmp_path / "examples",
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", list(sys.path))  # the page puts examples on sys.path
    namespace: dict = {"__name__": "api_page"}
    for k, block in enumerate(blocks):
        try:
            exec(compile(block, f"{PAGE.name} block {k + 1}", "exec"), namespace)
        except Exception as exc:
            raise AssertionError(f"docs/API.md block {k + 1} failed:\n{block}") from exc
    out = capsys.readouterr().out
    assert "robots must be in [1, 254], got 0" in out
    assert "failed: PlannerPluginError: planner plug-in api_page:Wanderer" in out
    assert (tmp_path / "logs" / "fig6-noise" / "results.parquet").exists()


def test_fleet_re_exports_the_public_api_but_run_and_sweep():
    """``from fleet import X`` gives ``fleet.api.X`` for every public name but ``run`` and
    ``sweep`` (modules of ``fleet``: once imported, as the API page's sweep imports
    ``fleet.sweep``, they would shadow a lazy name), and the enums of every run field are
    public, so that a ``RunConfig`` can be built from the API's own names."""
    import dataclasses
    import enum

    import fleet
    import fleet.config
    from fleet import api

    import fleet.run
    import fleet.sweep  # noqa: F401  (the modules are loaded: no public name is shadowed)

    names = set(api.__all__) - {"run", "sweep"}
    assert [n for n in sorted(names) if getattr(fleet, n) is not getattr(api, n)] == []
    assert set(fleet.__all__) == names | {"api"}
    public = {getattr(api, n) for n in names}
    hints = {f.name: f.type for f in dataclasses.fields(api.RunConfig)}
    field_enums = {getattr(fleet.config, name) for name in _enum_names(hints)}
    assert {"Body", "Stop", "SceneKind", "Mode"} <= {e.__name__ for e in field_enums}
    assert field_enums <= public and all(issubclass(e, enum.Enum) for e in field_enums)


def _enum_names(hints: dict) -> set[str]:
    """Names of the enums of ``fleet.config`` that the annotations of RunConfig mention."""
    import enum

    import fleet.config as cfg

    names = {w for t in hints.values() for w in re.findall(r"[A-Za-z_]\w*", str(t))}
    return {n for n in names if isinstance(getattr(cfg, n, None), type)
            and issubclass(getattr(cfg, n), enum.Enum)}
