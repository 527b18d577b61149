"""Helpers shared by the test modules: cached interpreter runs over the corpus, and the CLI in-process."""
from __future__ import annotations

import contextlib
import io
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path

from tgolc.compiler.deadline import Deadline
from tgolc.runtime.interpreter import InterpretResult, interpret
from tgolc.runtime.semantics import Limits

from tests.cases import Case, from_schedule, load

ROOT = Path(__file__).resolve().parents[1]
TGOLC = Path(sys.executable).with_name("tgolc")

_RUNS: dict[str, InterpretResult] = {}


def interpreted(case: Case) -> InterpretResult:
    """Every answer of the case's program within its horizon (computed once per test session)."""
    if case.id not in _RUNS:
        _RUNS[case.id] = interpret(load(case.program), all=True, limits=Limits(max_steps=case.horizon))
    return _RUNS[case.id]


def answers(case: Case) -> list[list]:
    return [from_schedule(e.schedule) for e in interpreted(case).executions]


@dataclass
class CliRun:
    status: int
    out: str
    err: str


def run_cli(*argv: str) -> CliRun:
    """compiler.cli.main in-process, with stdout and stderr captured (argparse exits included)."""
    from tgolc.compiler.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main([str(a) for a in argv])
        except SystemExit as e:  # argparse
            status = e.code if isinstance(e.code, int) else 2
    return CliRun(status, out.getvalue(), err.getvalue())


def copy_examples(dest: Path) -> Path:
    """A private copy of examples/ (so that tests that write files never touch the real ones)."""
    target = dest / "examples"
    shutil.copytree(ROOT / "examples", target)
    return target


@dataclass(frozen=True)
class ExpiresAfter(Deadline):
    """A deadline that runs out after `checks` readings by check(): where a pass asks it, not how fast."""

    left_checks: list = field(default_factory=lambda: [0])

    @classmethod
    def checks(cls, n: int) -> ExpiresAfter:
        return cls(seconds=1.0, left_checks=[n])

    def check(self, phase: str) -> None:
        self.left_checks[0] -= 1
        if self.left_checks[0] < 0:
            raise self.reached(phase)
