"""Run a command on a stack deep enough for a program nested MAX_NESTING levels
(compiler/semantics/limits.py): the command line's runner (compiler/cli.py)."""
from __future__ import annotations

import sys
import threading

from tgolc.compiler.semantics.limits import FRAMES_PER_LEVEL, MAX_NESTING, STACK_BYTES


def on_deep_stack(run, *args):
    """run(*args) on a thread whose stack and recursion limit fit a program nested MAX_NESTING deep:
    its result, or its exception re-raised here. Where no such thread can start (a low `ulimit -v`),
    run(*args) here, with Python's defaults.

    The recursion limit is the process's, not the thread's: it is put back only once the worker has
    finished (lowering it under a thread that is still deep in recursion makes CPython abort the
    process with a fatal stack overflow). If the wait here is interrupted (Ctrl-C, a signal handler
    that raises), the worker, a daemon, may still be running: the higher limit then stays, and the
    worker ends with the process."""
    outcome: dict = {}

    def work():
        try:
            outcome["value"] = run(*args)
        except BaseException as e:  # handed to the caller, which reports it
            outcome["error"] = e

    worker = threading.Thread(target=work, name="tgolc", daemon=True)
    previous_limit, previous_size = sys.getrecursionlimit(), threading.stack_size()
    try:
        threading.stack_size(STACK_BYTES)
        sys.setrecursionlimit(max(previous_limit, FRAMES_PER_LEVEL * MAX_NESTING))
        worker.start()
    except (RuntimeError, ValueError):
        sys.setrecursionlimit(previous_limit)
        work()
    finally:
        threading.stack_size(previous_size)
    while worker.is_alive():  # in slices: a signal the worker thread received wakes no untimed wait here
        worker.join(0.2)
    sys.setrecursionlimit(previous_limit)  # reached only when no worker runs (an exception above skips it)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
