"""What both peer scripts share: running a command with a hard timeout and timing it, naming the
machine and its load, Markdown tables, medians that know about timeouts, and writing --out."""
from __future__ import annotations

import math
import os
import platform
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

    @property
    def timed_out(self) -> bool:
        return self.returncode is None


def run_timed(cmd: Sequence[str], timeout: float, cwd: str | Path | None = None) -> Timed:
    """Run cmd in its own process group; kill the whole group at the timeout (swipl and Python
    children included) so that nothing keeps running into the next measurement."""
    start = time.monotonic()
    proc = subprocess.Popen(list(cmd), cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return Timed(time.monotonic() - start, None, out, err)
    return Timed(time.monotonic() - start, proc.returncode, out, err)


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
