"""The import layers of DESIGN.md, checked two ways: by reading every module's imports, and
by the import-linter contracts in pyproject.toml."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = {"sim", "fleet", "perception", "planning", "worlds"}

# package -> top-level names it must never import
FORBIDDEN = {
    "worlds": PROJECT - {"worlds"} | {"pybullet", "pymavlink", "rerun"},
    "perception": PROJECT - {"perception"} | {"pybullet", "pymavlink", "rerun", "shapely"},
    "planning": PROJECT - {"planning", "perception"} | {"pybullet", "pymavlink", "rerun"},
    "sim": {"planning", "fleet", "pymavlink", "rerun"},
    "fleet": {"pybullet"},
}


def _imported_top_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_respect_layers(package: str) -> None:
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"{package}/ has no modules"
    offences = [
        f"{f.relative_to(ROOT)} imports {name}"
        for f in files
        for name in sorted(_imported_top_names(f) & FORBIDDEN[package])
    ]
    assert offences == []


def test_the_checker_sees_a_forbidden_import(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("import os\nfrom pybullet import rayTestBatch\nimport rerun as rr\n")
    assert _imported_top_names(bad) == {"os", "pybullet", "rerun"}


def test_import_linter_contracts_are_kept() -> None:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("import-linter is not installed")
    done = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:]
    assert "0 broken" in done.stdout
