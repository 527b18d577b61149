"""What each command imports (in a fresh interpreter, read from sys.modules): nothing it does not use.
The costs themselves are measured by benchmarks/startup.py, never asserted here."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
COFFEE = ROOT / "examples" / "coffee.gol"
HEAVY = {"cvxpy", "scipy", "numpy", "highspy", "pyscipopt", "matplotlib"}

_PROBE = """
import json, sys
from tgolc.compiler.cli import main
try:
    status = main(json.loads(sys.argv[1]))
except SystemExit as e:
    status = e.code
print(json.dumps({"status": status, "modules": sorted({m.split('.')[0] for m in sys.modules})}))
"""


def _imported(*argv: str) -> tuple[int, set[str]]:
    """The exit status of `tgolc ARGV` run in a fresh interpreter, and the top-level modules it imported."""
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps([str(a) for a in argv])],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    found = json.loads(out.stdout.strip().splitlines()[-1])
    return found["status"], set(found["modules"])


@pytest.fixture(scope="module")
def schedule(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("startup") / "coffee.json"
    subprocess.run([sys.executable, "-m", "tgolc", "compile", str(COFFEE), "-o", str(path)], check=True,
                   capture_output=True)
    return path


def test_importing_the_cli_imports_no_library():
    code = "import json, sys, tgolc.compiler.cli; print(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    roots = {m.split(".")[0] for m in json.loads(out.stdout)}
    assert not roots & (HEAVY | {"lark", "z3"})


def test_help_imports_no_library():
    status, roots = _imported("--help")
    assert status == 0
    assert not roots & (HEAVY | {"lark", "z3"})


def test_check_imports_no_solver_and_no_numeric_library(schedule):
    status, roots = _imported("check", COFFEE, schedule)
    assert status == 0
    assert not roots & HEAVY


def test_interpret_imports_no_solver_and_no_numeric_library():
    status, roots = _imported("interpret", COFFEE)
    assert status == 0
    assert not roots & HEAVY


def test_compile_with_the_default_solver_does_not_import_cvxpy():
    status, roots = _imported("compile", COFFEE)
    assert status == 0
    assert "highspy" in roots and "cvxpy" not in roots
    assert "scipy" not in roots  # the rows go to HiGHS as CSR arrays (backends/milp/rows.py): no scipy.sparse
    assert "z3" not in roots  # the exact re-timing of coffee.gol is decided by the store's graph: z3 is a fallback


def test_compile_with_scip_goes_through_cvxpy():
    status, roots = _imported("compile", COFFEE, "--solver", "SCIP")
    assert status == 0
    assert "cvxpy" in roots


def test_a_compile_with_a_schedule_does_not_load_the_explainer():
    code = ("import io, contextlib, sys\nfrom tgolc.compiler.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    status = main(['compile', sys.argv[1]])\n"
            "print(status, 'tgolc.compiler.explain' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(COFFEE)], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.split() == ["0", "False"]
