"""Hypothesis strategies for random temporal GOLOG domains and programs, and the settings every
property test uses (fixed seed, fixed example counts, TGOLC_LONG_TESTS for the long runs).

`programs.cases()` draws a `Case`: a random domain and program as surface AST
(`compiler.frontend.ast`), printed to .gol text by `compiler.frontend.printer`. Nothing here
depends on the IR, so the generator tests the front end too. `oracle` holds the reference
semantics' answers the differential tests compare the compiler with.
"""
from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# TGOLC_LONG_TESTS=N (N >= 1): the long runs, every property at N times its full example count, and the
# tests marked `long` (tests/conftest.py). Unset or 0: the default run (`python -m pytest`, .ci/run), every
# property at 1/QUICK of its full count, so that the suite stays short on a loaded 2-core machine.
LONG = max(0, int(os.environ.get("TGOLC_LONG_TESTS", "0") or 0))
QUICK = 4
HEALTH = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
          HealthCheck.function_scoped_fixture]


def examples(n: int) -> int:
    """A property's example count: `n` (its full count) times TGOLC_LONG_TESTS, or n / QUICK by default."""
    return n * LONG if LONG else max(1, n // QUICK)


def fixed(n: int, scaled: bool = True):
    """Settings for a property over `examples(n)` examples (exactly n when not `scaled`: a tally of
    what the generator draws, which needs no solver and must see more than the first, simplest
    examples): derandomized, so that a run is reproducible and CI never flakes; no example database;
    no deadline (solver times vary). Function-scoped fixtures (tmp_path, capsys) are allowed: each
    example overwrites what it uses."""
    return settings(max_examples=examples(n) if scaled else n, derandomize=True, database=None, deadline=None, print_blob=True,
                    suppress_health_check=HEALTH)
