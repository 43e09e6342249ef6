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
    assert "robots must be in [1, 64], got 0" in out
    assert "failed: PlannerPluginError: planner plug-in api_page:Wanderer" in out
    assert (tmp_path / "logs" / "fig6-noise" / "results.parquet").exists()
