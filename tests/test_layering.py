"""Dependencies flow one way: pushdata <- pushmodels <- pushcontrol <- cli; pushdata never imports torch."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = {"pushdata": 0, "pushmodels": 1, "pushcontrol": 2, "cli": 3}
IMPORT_NAME = {"pushdata": "pushdata", "pushmodels": "pushmodels", "pushcontrol": "pushcontrol", "pushctl": "cli"}


def _imported_top_levels(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("folder", sorted(LAYERS))
def test_no_package_imports_a_package_above_it(folder: str) -> None:
    for path in (ROOT / folder).rglob("*.py"):
        for name in _imported_top_levels(path):
            if name in IMPORT_NAME:
                above = LAYERS[IMPORT_NAME[name]] > LAYERS[folder]
                assert not above, f"{path.relative_to(ROOT)} imports {name}, a layer above {folder}"


def test_pushdata_imports_without_torch() -> None:
    code = (
        "import sys, importlib, pkgutil, pushdata\n"
        "for m in pkgutil.walk_packages(pushdata.__path__, 'pushdata.'):\n"
        "    importlib.import_module(m.name)\n"
        "assert 'torch' not in sys.modules, 'pushdata pulled in torch'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
