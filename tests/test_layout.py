"""The house: one installed package (`tgolc`), every package folder listed for the wheel,
`tgolc --version`, and the layering of imports (language core <- compiler core <- application;
runtime <- language core)."""
from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from functools import cache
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


def _imports(path: Path, at_import_time: bool = False) -> list[str]:
    """The modules a file imports; with `at_import_time`, only those imported when it is loaded (not the
    lazy imports inside functions, nor those under `if TYPE_CHECKING:`)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: list[str] = []

    def visit(node) -> None:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.extend(f"{node.module}.{a.name}" for a in node.names)  # a module, or trimmed to one
        elif isinstance(node, ast.Import):
            names.extend(a.name for a in node.names)
        if at_import_time and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            return
        if at_import_time and isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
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


# ---- layering: language core <- compiler core <- application; runtime <- language core
CORE = ("tgolc.compiler.frontend", "tgolc.compiler.semantics", "tgolc.compiler.errors", "tgolc.compiler.source",
        "tgolc.compiler.quiet", "tgolc.compiler.output", "tgolc.compiler.deadline",
        "tgolc.compiler.result")  # result: the values every layer passes (Objective, Status, CompileResult)
COMPILER = ("tgolc.compiler.passes", "tgolc.compiler.backends")
RUNTIME = ("tgolc.runtime",)


def _layer(module: str) -> str:
    if module.startswith(CORE):
        return "core"
    if module.startswith(COMPILER):
        return "compiler"
    if module.startswith(RUNTIME):
        return "runtime"
    if module.startswith("tgolc.benchmarks"):
        return "benchmarks"
    return "application"  # tgolc.compiler.api, cli, commands, pipeline, schedules, ...


ALLOWED = {
    "core": {"core"},
    "compiler": {"core", "compiler"},
    "runtime": {"core", "runtime"},
    "application": {"core", "compiler", "runtime", "application", "benchmarks"},
    "benchmarks": {"core", "compiler", "runtime", "application", "benchmarks"},
}


@cache
def _modules() -> dict[str, Path]:
    found = {}
    for name, folder in FOLDERS.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join((name, *parts))] = path
    return found


def _module_of(name: str) -> str:
    modules = _modules()
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name


def test_no_upward_import():
    bad = []
    for module, path in _modules().items():
        for name in _imports(path):
            if name.startswith("tgolc.") and _layer(_module_of(name)) not in ALLOWED[_layer(module)]:
                bad.append(f"{module} ({_layer(module)}) imports {name} ({_layer(_module_of(name))})")
    assert not bad, "\n".join(bad)


def test_no_import_circle():
    """Loading a module never loads itself again: the graph of import-time imports has no cycle.
    (Lazy imports inside functions load a heavy or presentational part when it is used, such as
    matplotlib for a schedule's Gantt chart in a notebook; they are held to the layering above.)"""
    modules = _modules()
    graph = {}
    for module, path in modules.items():
        deps = set()
        for name in _imports(path, at_import_time=True):
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module and not module.startswith(name + ".") and not name.startswith(module + "."):
                deps.add(name)
        graph[module] = deps
    cycles, state = [], {}

    def visit(m: str, stack: list[str]) -> None:
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == "open":
                cycles.append(" -> ".join(stack[stack.index(d):] + [d]))
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "\n".join(cycles)


def test_every_error_class_lives_in_the_one_error_module():
    """One exception root (TgolcError), a subclass per phase, all in compiler/errors.py: no module
    defines an error a user sees elsewhere (private control-flow signals, such as the search's
    TimeUp, are not errors a user sees)."""
    from tgolc.compiler import errors

    reported = {name for name, value in vars(errors).items()
                if isinstance(value, type) and issubclass(value, errors.TgolcError)}
    stray = []
    for module, path in _modules().items():
        if module == "tgolc.compiler.errors":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef) and any(ast.unparse(b).split(".")[-1] in reported for b in node.bases):
                stray.append(f"{module}.{node.name}")
    assert not stray, stray
