"""The batch runner: `tgolc bench SUITE...` (or `python -m tgolc.benchmarks SUITE...`).

    tgolc bench paper tsptw reference --time-limit 60 --workers 1
    tgolc bench tsptw reference --sets dumas --max-customers 20 --out results/dumas_n20
    tgolc bench coffee-scaling --sizes 2 4 8 16 32 40 --seeds 3
    tgolc bench tsptw --sets dumas --scheduler tcp://HOST:8786     # on a Dask distributed cluster

Each task runs in its own subprocess with a hard timeout (benchmarks/tasks.py). `--workers K` runs
K of them at once from a local process pool (default 1: parallel runs on a small machine disturb
each other's times); `--scheduler ADDRESS` submits them to a running Dask cluster instead, whose
workers each start the same subprocess. Progress: one tqdm bar per suite on stderr (rate, ETA),
none when stderr is not a terminal or with --quiet. Results go into --out (default
./tgolc-bench/SUITES, e.g. ./tgolc-bench/paper), never over earlier results without --force:
<suite>.csv and .json, summary.md and PNG plots (benchmarks/report.py). Exit status 1 when the run
found a bug or a task failed (the summary and stderr say which), 2 on bad options.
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
from collections.abc import Callable
from pathlib import Path

from tgolc.benchmarks import report
from tgolc.benchmarks.suites import SETS, SUITES
from tgolc.benchmarks.tasks import ROOT, measure, recorded

OUT = "tgolc-bench"  # the default results go to ./tgolc-bench/<suites>, under the current directory
VARIANTS = ("feasible", "unreachable", "clash")


def _label(row: dict) -> str:
    value = row.get("objective") if row["kind"] in ("compile", "reference") else row.get("makespan")
    return f"{row['id']}: {row.get('status')}" + (f" {value}" if value else "")


def _size(stream) -> tuple[int, int]:
    """The terminal's columns and lines; 100 x 50 where it reports none (tqdm would draw nothing in
    a pseudo-terminal of size 0 x 0, as under `script` or some CI runners)."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):
        return 100, 50
    return size.columns or 100, size.lines or 50


def progress_enabled(wanted: bool, stream) -> bool:
    """Progress bars only when asked for (no --quiet) and drawn on a terminal."""
    return wanted and hasattr(stream, "isatty") and stream.isatty()


class Bars:
    """One tqdm bar per suite (tasks done, rate, ETA, the last result); none when `enabled` is false."""

    def __init__(self, tasks: list[dict], enabled: bool):
        from tqdm.auto import tqdm

        counts: dict[str, int] = {}
        for t in tasks:
            counts[t["suite"]] = counts.get(t["suite"], 0) + 1
        cols, lines = _size(sys.stderr)
        self.bars = {s: tqdm(total=n, desc=s, unit="task", position=i, file=sys.stderr, disable=not enabled,
                             ncols=cols, nrows=lines) for i, (s, n) in enumerate(counts.items())}

    def step(self, row: dict) -> None:
        bar = self.bars[row["suite"]]
        bar.set_postfix_str(_label(row)[:60], refresh=False)
        bar.update(1)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


def _die_on_sigterm() -> None:
    """In a pool worker: on SIGTERM kill the measurement in flight, then exit (the pool would swallow
    a SystemExit raised inside a task and go on with the next one)."""
    import signal

    from tgolc.benchmarks.tasks import kill_current

    def stop(signum, frame):
        kill_current()
        os._exit(128 + signum)
    signal.signal(signal.SIGTERM, stop)


Done = Callable[[int, dict], None]


def _failed(task: dict, e: BaseException) -> dict:
    return {**recorded(task), "status": "error", "message": f"{type(e).__name__}: {e}"}


def _run_local(tasks: list[dict], workers: int, done: Done) -> None:
    with cf.ProcessPoolExecutor(max_workers=max(1, workers), initializer=_die_on_sigterm) as pool:
        futures = {pool.submit(measure, t): i for i, t in enumerate(tasks)}
        for fut in cf.as_completed(futures):
            i = futures[fut]
            try:
                row = fut.result()
            except cf.process.BrokenProcessPool:  # a worker was stopped (kill): the run ends early
                row = {**recorded(tasks[i]), "status": "not run", "message": "the run was stopped before this task"}
            except Exception as e:  # the pool itself failed on this task
                row = _failed(tasks[i], e)
            done(i, row)


def _run_dask(tasks: list[dict], address: str, done: Done) -> None:
    """Submit every task to the Dask scheduler at `address`; each worker runs `measure`, which
    starts the task's own subprocess with its hard timeout, as the local pool does."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        from tgolc.compiler.errors import UsageError
        raise UsageError("--scheduler needs Dask distributed", hint='pip install "tgolc[distributed]"') from None
    with Client(address, timeout="30s") as client:
        futures = [client.submit(measure, t, pure=False) for t in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                i = index[fut.key]
                try:
                    row = fut.result()
                except Exception as e:  # the worker died or could not run the task
                    row = _failed(tasks[i], e)
                done(i, row)
        finally:
            client.cancel(futures)


def run_tasks(tasks: list[dict], workers: int = 1, progress: bool = True, log: Path | None = None,
              scheduler: str | None = None) -> list[dict]:
    """Measure every task, `workers` at a time locally or on the Dask cluster at `scheduler`; rows in
    the order of `tasks`. Each result is appended to `log` (JSON lines) as soon as it is in, so a run
    that is stopped keeps what it measured."""
    results: list[dict | None] = [None] * len(tasks)
    bars = Bars(tasks, progress_enabled(progress, sys.stderr))

    def done(i: int, row: dict) -> None:
        results[i] = row
        if log is not None:
            with open(log, "a") as fh:
                fh.write(json.dumps(row, default=str) + "\n")
        bars.step(row)

    try:
        if scheduler:
            _run_dask(tasks, scheduler, done)
        else:
            _run_local(tasks, workers, done)
    finally:
        bars.close()
    return [r if r is not None else {**recorded(t), "status": "not run", "message": "no result came back"}
            for r, t in zip(results, tasks)]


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
            top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=ROOT, capture_output=True, text=True,
                                 timeout=10).stdout.strip()
            if not top or Path(top).resolve() != ROOT.resolve():
                return ""  # an installed tgolc, not a checkout (a repository around site-packages is not ours)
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
            "tgolc": _tgolc_version(), "git_commit": git("rev-parse", "--short", "HEAD").strip(),
            "compiler_runtime_uncommitted_diff": hashlib.sha1(diff.encode()).hexdigest()[:10] if diff.strip() else None}


def _tgolc_version() -> str:
    from tgolc import __version__
    return __version__


def parser(p: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    p = p or argparse.ArgumentParser(prog="python -m tgolc.benchmarks", description=__doc__.splitlines()[0])
    p.add_argument("suites", nargs="+", choices=[*SUITES, "all"], help="suites to run (all: every suite)")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds per instance (default 60)")
    p.add_argument("--workers", type=int, help="instances measured at once on this machine (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the tasks on the Dask cluster of this scheduler (tcp://HOST:8786) instead of locally")
    p.add_argument("--out", help=f"results directory (default ./{OUT}/SUITES, e.g. ./{OUT}/paper or ./{OUT}/tsptw+reference)")
    p.add_argument("--force", action="store_true", help="let the run replace results already in --out")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    g = p.add_argument_group("tsptw and reference")
    g.add_argument("--data", metavar="DIR", help="the TSPTW data (best_known.csv, one folder per set; "
                                                 "default: the copy shipped with tgolc)")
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


def _check_options(opts, suites: list[str], out: Path) -> None:
    from tgolc.compiler.errors import UsageError

    if opts.scheduler and opts.workers is not None:
        raise UsageError("--workers and --scheduler: choose one",
                         hint="with --scheduler the cluster's workers decide how many tasks run at once")
    if opts.workers is not None and opts.workers < 1:
        raise UsageError(f"--workers {opts.workers}: must be at least 1")
    there = [p for p in report.result_files(out, suites) if p.exists()]
    if there and not opts.force:
        raise UsageError(f"{out} already holds results ({', '.join(p.name for p in there[:4])}"
                         + (", ..." if len(there) > 4 else "") + "); refusing to overwrite them",
                         hint="choose another --out or pass --force")


def out_dir(opts) -> Path:
    """--out, else ./tgolc-bench/<the suites as named>: runs of other suites keep their results apart."""
    return Path(opts.out) if opts.out else Path(OUT) / "+".join(dict.fromkeys(opts.suites))


def run(opts) -> int:
    suites = list(SUITES) if "all" in opts.suites else list(dict.fromkeys(opts.suites))
    out = out_dir(opts)
    _check_options(opts, suites, out)
    tasks = _interleave([t for s in suites for t in SUITES[s](opts)])
    meta = machine() | {"options": {k: v for k, v in vars(opts).items() if k != "run"}}
    where = f"Dask scheduler {opts.scheduler}" if opts.scheduler else f"{opts.workers or 1} worker(s)"
    print(f"{len(tasks)} tasks in {', '.join(suites)}; time limit {opts.time_limit:g} s; {where}", file=sys.stderr)
    out.mkdir(parents=True, exist_ok=True)
    log = out / "partial.jsonl"
    log.unlink(missing_ok=True)
    rows = run_tasks(tasks, opts.workers or 1, progress=not opts.quiet, log=log, scheduler=opts.scheduler)
    log.unlink(missing_ok=True)
    by_suite = {s: [r for r in rows if r["suite"] == s] for s in suites}
    report.annotate(by_suite)
    summary, written = report.write_results(out, by_suite, meta, opts, with_plots=not opts.no_plots)
    print(summary)
    print(f"wrote {', '.join(str(p) for p in written)}", file=sys.stderr)
    bugs, failed = report.bugs(by_suite), report.failures(by_suite)
    if failed:
        print(f"tgolc bench: {len(failed)} of {len(rows)} task(s) failed: "
              + "; ".join(f"{r['id']}: {r.get('message') or r.get('status')}" for r in failed[:3])
              + (" ..." if len(failed) > 3 else ""), file=sys.stderr)
    if bugs:
        print(f"tgolc bench: the run found {len(bugs)} bug(s); see {out / 'summary.md'}", file=sys.stderr)
    return 1 if bugs or failed else 0


def main(argv=None) -> int:
    return run(parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
