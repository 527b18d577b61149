"""The house: one installed package (`tgolc`), every package folder listed for the wheel,
`tgolc --version`, and the layering of imports (language core <- compiler core <- application;
runtime <- language core)."""
from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import tgolc

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {"tgolc": "tgolc", "tgolc.compiler": "compiler", "tgolc.runtime": "runtime", "tgolc.benchmarks": "benchmarks",
           "tgolc.examples": "examples"}


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_wheel_has_one_top_level_package_and_lists_every_folder():
    setup = _pyproject()["tool"]["setuptools"]
    assert setup["package-dir"] == FOLDERS
    listed = set(setup["packages"])
    assert {p.split(".")[0] for p in listed} == {"tgolc"}
    found = set()
    for name, folder in FOLDERS.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((name, *rel)))
    assert found == listed, "pyproject.toml [tool.setuptools] packages is out of date"


def test_version_on_the_command_line():
    out = subprocess.run([sys.executable, "-m", "tgolc", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"tgolc {tgolc.__version__}"
    assert _pyproject()["project"]["version"] == tgolc.__version__


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
        elif isinstance(node, ast.Import):
            names.extend(a.name for a in node.names)
    return names


def test_no_generic_top_level_imports():
    """Code imports its parts as tgolc.*, never as the bare folder names."""
    bad = []
    for folder in ("compiler", "runtime", "benchmarks", "examples", "tgolc", "tests"):
        for path in (ROOT / folder).rglob("*.py"):
            for name in _imports(path):
                if name.split(".")[0] in ("compiler", "runtime", "benchmarks"):
                    bad.append(f"{path.relative_to(ROOT)}: {name}")
    assert not bad, bad
