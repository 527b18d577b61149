"""tgolc: a compiler from temporal GOLOG programs to mixed-integer linear programs.

The one installed package. Its parts keep the project's top-level folders (pyproject.toml maps
them): `tgolc.compiler` (compiler/: front end, semantics, passes, backends, pipeline, CLI),
`tgolc.runtime` (runtime/: the reference semantics, interpreter, checker, schedules) and
`tgolc.benchmarks` (benchmarks/: the batch runner and its suites).
"""
from __future__ import annotations

__version__ = "0.2.0"
