"""The batch runner: `python -m tgolc.benchmarks SUITE...` (or `tgolc bench SUITE...`).

    python -m tgolc.benchmarks paper tsptw reference --time-limit 60 --workers 1
    python -m tgolc.benchmarks tsptw reference --sets dumas --max-customers 20
    python -m tgolc.benchmarks coffee-scaling --sizes 2 4 8 16 32 40 --seeds 3

Each task runs in its own subprocess with a hard timeout (benchmarks/tasks.py); `--workers K`
runs K of them at once from a concurrent.futures process pool (default 1: the machine has two
cores, and parallel runs disturb each other's times). A plain-text progress bar goes to stderr.
Results: benchmarks/results/<suite>.csv and .json, summary.md, and PNG plots (benchmarks/report.py).
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import datetime
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tgolc.benchmarks import report
from tgolc.benchmarks.suites import ROOT, SETS, SUITES
from tgolc.benchmarks.tasks import measure
from tgolc.compiler.output import write_text

RESULTS = Path(__file__).resolve().parent / "results"
VARIANTS = ("feasible", "unreachable", "clash")


class Progress:
    """`[#####.....] 12/40 (30%) 0:01:23 last-task` on stderr; one line per task when not a terminal."""

    def __init__(self, total: int, stream=sys.stderr, width: int = 30):
        self.total, self.stream, self.width = total, stream, width
        self.done, self.start = 0, time.monotonic()
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def step(self, label: str) -> None:
        self.done += 1
        filled = int(self.width * self.done / max(self.total, 1))
        secs = int(time.monotonic() - self.start)
        line = (f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} "
                f"({100 * self.done // max(self.total, 1)}%) {secs // 3600}:{secs // 60 % 60:02d}:{secs % 60:02d} {label}")
        if self.tty:
            self.stream.write("\r" + line[:150].ljust(150) + ("\n" if self.done == self.total else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def _label(row: dict) -> str:
    value = row.get("objective") if row["kind"] in ("compile", "reference") else row.get("makespan")
    return f"{row['id']}: {row.get('status')}" + (f" {value}" if value else "")


def _die_on_sigterm() -> None:
    """In a pool worker: on SIGTERM kill the measurement in flight, then exit (the pool would swallow
    a SystemExit raised inside a task and go on with the next one)."""
    import signal

    from tgolc.benchmarks.tasks import kill_current

    def stop(signum, frame):
        kill_current()
        os._exit(128 + signum)
    signal.signal(signal.SIGTERM, stop)


def run_tasks(tasks: list[dict], workers: int = 1, progress: bool = True, log: Path | None = None) -> list[dict]:
    """Measure every task (in order of submission), `workers` at a time; each result is appended to
    `log` (JSON lines) as soon as it is in, so a run that is stopped keeps what it measured."""
    bar = Progress(len(tasks)) if progress else None
    results: list[dict | None] = [None] * len(tasks)
    with cf.ProcessPoolExecutor(max_workers=max(1, workers), initializer=_die_on_sigterm) as pool:
        futures = {pool.submit(measure, t): i for i, t in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except cf.process.BrokenProcessPool:  # a worker was stopped (kill): the run ends early
                results[i] = {**tasks[i], "status": "not run", "message": "the run was stopped before this task"}
            except Exception as e:  # the pool itself failed on this task
                results[i] = {**tasks[i], "status": "error", "message": f"{type(e).__name__}: {e}"}
            if log is not None:
                with open(log, "a") as fh:
                    fh.write(json.dumps(results[i], default=str) + "\n")
            if bar:
                bar.step(_label(results[i]))
    return results


def _interleave(tasks: list[dict]) -> list[dict]:
    """Put each TSPTW instance's compiled and hand-written runs next to each other, so that their
    ratio is measured a few seconds apart and a run cut short still has complete pairs."""
    pair = [t for t in tasks if t["suite"] in ("tsptw", "reference")]
    if not pair:
        return tasks
    pair.sort(key=lambda t: (t["customers"], t["set"], t["instance"], t["objective_kind"], t["suite"] != "reference"))
    return [t for t in tasks if t["suite"] not in ("tsptw", "reference")] + pair


def machine() -> dict:
    def git(*args):
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10).stdout
        except Exception:
            return ""
    diff = git("diff", "HEAD", "--", "compiler", "runtime")
    versions = {}
    for mod in ("cvxpy", "highspy", "numpy", "z3"):
        try:
            versions[mod] = getattr(__import__(mod), "__version__", None) or ""
        except Exception:
            versions[mod] = "not installed"
    try:
        from importlib.metadata import version
        versions["highspy"] = version("highspy")
        versions["z3"] = version("z3-solver")
    except Exception:
        pass
    return {"date": datetime.datetime.now().isoformat(timespec="seconds"), "host": platform.node(),
            "platform": platform.platform(), "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(), "python": platform.python_version(), "versions": versions,
            "git_commit": git("rev-parse", "--short", "HEAD").strip(),
            "compiler_runtime_uncommitted_diff": hashlib.sha1(diff.encode()).hexdigest()[:10] if diff.strip() else None}


def parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    p = p or argparse.ArgumentParser(prog="python -m tgolc.benchmarks", description=__doc__.splitlines()[0])
    p.add_argument("suites", nargs="+", choices=[*SUITES, "all"], help="suites to run (all: every suite)")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds per instance (default 60)")
    p.add_argument("--workers", type=int, default=1, help="instances measured at once (default 1)")
    p.add_argument("--out", default=str(RESULTS), help="results directory (default benchmarks/results)")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    g = p.add_argument_group("tsptw and reference")
    g.add_argument("--sets", nargs="+", default=["dumas"], choices=SETS)
    g.add_argument("--max-customers", type=int, default=40)
    g.add_argument("--min-customers", type=int, default=0)
    g.add_argument("--instances", nargs="+", help="instance-name patterns, e.g. 'n20w*' 'n40w20.00[12]*'")
    g.add_argument("--program", default="standard", choices=["standard", "compact"],
                   help="tsptw_domain.gol (travel + serve, 2n+2 actions) or tsptw_compact_domain.gol (visit, n+1)")
    g.add_argument("--objectives", nargs="+", default=["makespan", "travel_time"], choices=["makespan", "travel_time"])
    g = p.add_argument_group("coffee-scaling")
    g.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 8, 12, 16, 20, 24, 28, 32, 36, 40])
    g.add_argument("--seeds", type=int, default=3)
    g.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    return p


def run(opts) -> int:
    suites = list(SUITES) if "all" in opts.suites else list(dict.fromkeys(opts.suites))
    out = Path(opts.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = machine() | {"options": {k: v for k, v in vars(opts).items() if k != "run"}}
    with tempfile.TemporaryDirectory(prefix="tgolc_bench_") as work:
        tasks = _interleave([t for s in suites for t in SUITES[s](opts, Path(work))])
        print(f"{len(tasks)} tasks in {', '.join(suites)}; time limit {opts.time_limit:g} s; "
              f"{opts.workers} worker(s)", file=sys.stderr)
        log = out / "partial.jsonl"
        log.unlink(missing_ok=True)
        rows = run_tasks(tasks, opts.workers, progress=not opts.quiet, log=log)
        log.unlink(missing_ok=True)
    by_suite = {s: [r for r in rows if r["suite"] == s] for s in suites}
    report.annotate(by_suite)
    for s, rs in by_suite.items():
        report.write_rows(out, s, rs, meta)
    plots = [] if opts.no_plots else report.plots(out, by_suite)
    summary = report.summary(by_suite, meta, plots, opts)
    write_text(out / "summary.md", summary, force=True)
    print(summary)
    print(f"wrote {out}/summary.md and {', '.join(f'{s}.csv/.json' for s in suites)}"
          + (f", {', '.join(p.name for p in plots)}" if plots else ""), file=sys.stderr)
    return 1 if report.bugs(by_suite) else 0


def main(argv=None) -> int:
    return run(parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
