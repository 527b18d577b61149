"""What both peer scripts share: running a command with a hard timeout and timing it, naming the
machine and its load, Markdown tables, medians that know about timeouts, and writing --out."""
from __future__ import annotations

import math
import os
import platform
import resource
import signal
import statistics
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tgolc.compiler.errors import UsageError


@dataclass(frozen=True)
class Timed:
    """One finished (or killed) subprocess: its wall time in seconds and what it printed."""

    seconds: float
    returncode: int | None  # None: killed at the timeout
    stdout: str
    stderr: str
    cpu: float | None = None  # user + system seconds of the process and its waited-for children

    @property
    def timed_out(self) -> bool:
        return self.returncode is None


def run_timed(cmd: Sequence[str], timeout: float, cwd: str | Path | None = None) -> Timed:
    """Run cmd in its own process group, with bytecode caches allowed (user_env); kill the whole group
    at the timeout (swipl and Python children included) so that nothing keeps running into the next
    measurement. CPU seconds are measured for processes that end (call it from one thread at a time)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    proc = subprocess.Popen(list(cmd), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=user_env())
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return Timed(time.monotonic() - start, None, out, err)
    wall = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return Timed(wall, proc.returncode, out, err, cpu)


def user_env() -> dict:
    """This process's environment with Python's bytecode caches allowed (PYTHONDONTWRITEBYTECODE
    unset), as on a user's machine: otherwise every process of a tool run from source compiles its
    modules again (about 0.5 s for tgolc), which a peer installed by pip does not."""
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def machine_line() -> str:
    """The machine and its load, for the heading of a table: `uptime`'s load averages."""
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"{platform.node() or 'host'}: {os.cpu_count()} CPUs, {platform.platform()}, "
            f"Python {platform.python_version()}; load average (1, 5, 15 min) {load}")


def median_or_bound(values: Sequence[float]) -> tuple[float, bool]:
    """Median of values where math.inf marks a timeout; (median, True) when it is only a lower
    bound because a timeout sits at or below the middle."""
    if not values:
        raise ValueError("no values")
    med = statistics.median(values)
    return med, math.isinf(med)


def seconds(x: float | None, bound: float | None = None) -> str:
    """A time for a table: '1.23', or '> 60' for a timeout at bound."""
    if x is None:
        return ""
    if math.isinf(x):
        return f"> {bound:g}" if bound is not None else "timeout"
    return f"{x:.2f}"


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join("" if c is None else str(c) for c in row) + " |" for row in rows]
    return lines


def write_output(text: str, out: str | None, force: bool) -> None:
    """Print text, or write it to out atomically (never over an existing file without --force)."""
    if out is None:
        print(text)
        return
    target = Path(out)
    if target.exists() and not force:
        raise UsageError(f"{target} exists; refusing to overwrite it", hint="choose another name or pass --force")
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text + "\n")
    os.replace(tmp, target)


def warm_bytecode() -> None:
    """Write the bytecode caches of tgolc's modules once, untimed (what pip does at install time), so
    that the first measured process does not compile them."""
    import compileall
    import importlib

    for name in ("tgolc.compiler", "tgolc.runtime", "tgolc.benchmarks"):
        for folder in importlib.import_module(name).__path__:
            compileall.compile_dir(folder, quiet=1)
