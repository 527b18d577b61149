"""Per-phase seconds of `tgolc compile` and the interpreter's first answer on generated coffee instances.

    python -m tgolc.benchmarks.phases --compile 16 32 --interpret 8 10 12 14 16 --repeat 3
    python -m tgolc.benchmarks.phases --compile --interpret --against-highs 32 64

Each measurement runs in its own subprocess (a fresh interpreter, a hard --timeout) on an instance
from benchmarks/generators/coffee.py (variant `feasible`, the generator's random fact order). For
`compile` it prints the median over --repeat runs of every phase that compile_file reports
(ground, encode, solve, retime, check, total) and the share of retime + check in the total; for
`interpret`, the median wall time to the first execution; for `against-highs`, the whole
`tgolc compile --emit-model FILE.mps` as a process against HiGHS alone on that file (a process that
imports highspy, reads the file and solves it; also the seconds of its `run()` alone), run one after
the other, and their ratio. Processes run with Python's bytecode caches allowed, as on a user's
machine (peers/common.py, user_env). The machine's load (`os.getloadavg`) is
printed with the figures: on a shared machine read shares and ratios, not absolute seconds.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tgolc.benchmarks.generators.coffee import write
from tgolc.benchmarks.peers.common import user_env, warm_bytecode

PHASES = ("ground", "encode", "solve", "retime", "check", "total")


def _work_compile(path: str) -> dict:
    from tgolc.compiler.api import compile_file
    r = compile_file(path)
    return {"status": r.status, "objective": str(r.objective), "valid": bool(r.check and r.check.valid),
            **{p: r.seconds.get(p, 0.0) for p in PHASES}}


def _work_interpret(path: str) -> dict:
    from tgolc.compiler.api import load_model
    from tgolc.runtime.interpreter import interpret
    model = load_model(path)
    t = time.monotonic()
    r = interpret(model)
    ex = r.executions[0] if r.executions else None
    return {"status": r.status, "seconds": time.monotonic() - t,
            "makespan": None if ex is None else str(ex.schedule.objective[1])}


def _run(kind: str, path: Path, timeout: float) -> dict:
    cmd = [sys.executable, "-m", "tgolc.benchmarks.phases", "--worker", kind, str(path)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=user_env())
    except subprocess.TimeoutExpired:
        return {"status": "timeout"}
    if p.returncode != 0 or not p.stdout.strip():
        return {"status": "error", "error": (p.stderr or p.stdout).strip().splitlines()[-1:]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def _median(runs: list[dict], key: str) -> float | None:
    vals = [r[key] for r in runs if key in r]
    return statistics.median(vals) if vals else None


def compile_table(sizes: list[int], seed: int, repeat: int, timeout: float, directory: Path) -> list[str]:
    lines = ["| N | status | makespan | " + " | ".join(f"{p} s" for p in PHASES) + " | retime+check share |",
             "|---|---|---|" + "---|" * (len(PHASES) + 1)]
    for n in sizes:
        path = write(n, seed, "feasible", directory)
        runs = [_run("compile", path, timeout) for _ in range(repeat)]
        ok = [r for r in runs if "total" in r]
        if not ok:
            lines.append(f"| {n} | {runs[0]['status']} |" + " |" * (len(PHASES) + 2))
            continue
        med = {p: _median(ok, p) for p in PHASES}
        share = (med["retime"] + med["check"]) / med["total"] if med["total"] else 0.0
        lines.append(f"| {n} | {ok[0]['status']} | {ok[0]['objective']} | "
                     + " | ".join(f"{med[p]:.2f}" for p in PHASES) + f" | {share:.0%} |")
    return lines


def interpret_table(sizes: list[int], seed: int, repeat: int, timeout: float, directory: Path) -> list[str]:
    lines = ["| N | status | makespan | first answer s (median) |", "|---|---|---|---|"]
    for n in sizes:
        path = write(n, seed, "feasible", directory)
        runs = [_run("interpret", path, timeout) for _ in range(repeat)]
        ok = [r for r in runs if "seconds" in r]
        if not ok:
            lines.append(f"| {n} | {runs[0]['status']} (> {timeout:g} s) | | |")
            continue
        lines.append(f"| {n} | {ok[0]['status']} | {ok[0]['makespan']} | {_median(ok, 'seconds'):.2f} |")
    return lines


_HIGHS_ALONE = """
import json, sys, time
t = time.perf_counter()
import highspy
h = highspy.Highs()
h.setOptionValue("output_flag", False)
h.readModel(sys.argv[1])
r = time.perf_counter()
h.run()
done = time.perf_counter()
value = h.getInfo().objective_function_value
print(json.dumps({"status": str(h.getModelStatus()).rsplit(".", 1)[-1], "objective": value,
                  "run": done - r, "in_process": done - t}))
"""


def _process(argv: list[str], timeout: float) -> tuple[float, float, str] | None:
    """Wall and CPU seconds (the child's user + system) of one process, and its stdout; None on a
    timeout or a failure."""
    import resource
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, env=user_env())
    except subprocess.TimeoutExpired:
        return None
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        return None
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), p.stdout


def highs_table(sizes: list[int], seed: int, repeat: int, timeout: float, directory: Path) -> list[str]:
    """The whole compile against HiGHS alone on the model the compile emits (medians of `repeat`)."""
    lines = ["| N | tgolc status | makespan | HiGHS status | HiGHS objective | compile wall s | compile CPU s | "
             "HiGHS process wall s | HiGHS CPU s | HiGHS run() s | ratio compile / HiGHS process (wall) | "
             "ratio compile / HiGHS process (CPU) | ratio compile / HiGHS run() |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for n in sizes:
        path = write(n, seed, "feasible", directory)
        mps = directory / f"coffee_n{n}.mps"
        runs = []
        for i in range(repeat):
            compile_argv = [sys.executable, "-m", "tgolc", "compile", str(path), "--emit-model", str(mps), "--force",
                            "--json"]
            if i % 2 == 1 and mps.exists():  # alternate which goes first
                alone = _process([sys.executable, "-c", _HIGHS_ALONE, str(mps)], timeout)
                compiled = _process(compile_argv, timeout)
            else:
                compiled = _process(compile_argv, timeout)
                alone = _process([sys.executable, "-c", _HIGHS_ALONE, str(mps)], timeout)
            if compiled is None or alone is None:
                continue
            doc = json.loads(compiled[2].strip().splitlines()[-1])
            highs = json.loads(alone[2].strip().splitlines()[-1])
            runs.append({"status": doc["status"], "makespan": doc.get("objective", {}).get("value"),
                         "h_status": highs["status"], "h_obj": highs["objective"], "cw": compiled[0], "cc": compiled[1],
                         "hw": alone[0], "hc": alone[1], "hr": highs["run"]})
        if not runs:
            lines.append(f"| {n} | failed or timed out (> {timeout:g} s) |" + " |" * 11)
            continue
        m = {k: _median(runs, k) for k in ("cw", "cc", "hw", "hc", "hr")}
        r = runs[0]
        lines.append(f"| {n} | {r['status']} | {r['makespan']} | {r['h_status']} | {r['h_obj']:g} | {m['cw']:.2f} | "
                     f"{m['cc']:.2f} | {m['hw']:.2f} | {m['hc']:.2f} | {m['hr']:.2f} | {m['cw'] / m['hw']:.2f}x | "
                     f"{m['cc'] / m['hc']:.2f}x | {m['cw'] / m['hr']:.2f}x |")
    return lines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--compile", type=int, nargs="*", default=[16, 32], metavar="N")
    ap.add_argument("--interpret", type=int, nargs="*", default=[8, 10, 12, 14, 16], metavar="N")
    ap.add_argument("--against-highs", type=int, nargs="*", default=[], metavar="N",
                    help="the whole compile against HiGHS alone on the model it emits, for these N")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--worker", nargs=2, metavar=("KIND", "PATH"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        kind, path = args.worker
        print(json.dumps(_work_compile(path) if kind == "compile" else _work_interpret(path)))
        return
    warm_bytecode()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{os.cpu_count()} cores, load average {load} at the start; seed {args.seed}, medians of {args.repeat}\n")
    with tempfile.TemporaryDirectory() as d:
        if args.compile:
            print("\n".join(compile_table(args.compile, args.seed, args.repeat, args.timeout, Path(d))) + "\n")
        if args.interpret:
            print("\n".join(interpret_table(args.interpret, args.seed, args.repeat, args.timeout, Path(d))) + "\n")
        if args.against_highs:
            print("\n".join(highs_table(args.against_highs, args.seed, args.repeat, args.timeout, Path(d))))
    print(f"\nload average {' '.join(f'{x:.2f}' for x in os.getloadavg())} at the end")


if __name__ == "__main__":
    main()
