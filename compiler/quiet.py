"""Keep solver banners off our standard output.

HiGHS prints a banner on file descriptor 1 the first time a `Highs` object is created, below
Python's `sys.stdout`, so redirecting `sys.stdout` does not catch it; it would corrupt `--json`
output. Every place that creates a solver runs inside `quiet_stdout()`.
"""
from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def quiet_stdout():
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)
