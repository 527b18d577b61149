"""Hypothesis strategies for random temporal GOLOG domains and programs, and the settings every
property test uses (fixed seed, fixed example counts, TGOLC_LONG_TESTS to run longer).

`programs.cases()` draws a `Case`: a random domain and program as surface AST
(`compiler.frontend.ast`), printed to .gol text by `compiler.frontend.printer`. Nothing here
depends on the IR, so the generator tests the front end too. `oracle` holds the reference
semantics' answers the differential tests compare the compiler with.
"""
from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

LONG = max(1, int(os.environ.get("TGOLC_LONG_TESTS", "1") or 1))
HEALTH = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
          HealthCheck.function_scoped_fixture]


def examples(n: int) -> int:
    """A property's example count in CI, multiplied by TGOLC_LONG_TESTS (default 1)."""
    return n * LONG


def fixed(n: int):
    """Settings for a property over `n` (times TGOLC_LONG_TESTS) examples: derandomized, so that a
    run is reproducible and CI never flakes; no example database; no deadline (solver times vary).
    Function-scoped fixtures (tmp_path, capsys) are allowed: each example overwrites what it uses."""
    return settings(max_examples=examples(n), derandomize=True, database=None, deadline=None, print_blob=True,
                    suppress_health_check=HEALTH)
