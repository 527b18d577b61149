"""One measurement each: compile a program, interpret it, or solve the hand-written TSPTW MILP.

A task is a plain dict (so it crosses process boundaries as JSON, and to a Dask worker on another
machine). `measure(task)` runs it in a fresh Python subprocess with a hard timeout, so a run-away
grounding or a solver that ignores its time limit is killed, and every measurement starts cold.
The subprocess prints one JSON line. The program comes from the task itself, never from a path
of the machine that made it: a shipped example by name, or a TSPTW instance's text, converted to
.gol in the subprocess's own temporary directory.

    {"kind": "compile",   "example": NAME | "_instance": TEXT, "instance": NAME, "program": standard|compact,
                          "objective_option": O|None, "horizon": H|None, "time_limit": S}
    {"kind": "interpret", "example": NAME, "all": bool, "time_limit": S}
    {"kind": "reference", "_instance": TEXT, "instance": NAME, "objective_option": "travel_time"|"makespan", "time_limit": S}
    {"kind": "coffee",    "n": N, "seed": K, "variant": V, "time_limit": S}   (coffee_scaling.measure)

Fields whose names start with `_` are inputs only: `measure` leaves them out of the result.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GRACE = 30.0  # seconds beyond the time limit before the subprocess is killed (start-up, check)


def _num(x) -> str | None:
    return None if x is None else str(x)


def code_hash() -> str:
    """A hash of the compiler's and runtime's sources as this measurement saw them (they change under
    a long run when someone works on them)."""
    import hashlib
    h = hashlib.sha1()
    for f in sorted([*ROOT.glob("compiler/**/*.py"), *ROOT.glob("compiler/**/*.lark"), *ROOT.glob("runtime/**/*.py")]):
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def program_file(task: dict, workdir: Path) -> Path:
    """The .gol file the task measures: a shipped example, or its TSPTW instance written into
    `workdir` with the domain beside it."""
    if "_instance" in task:
        from tgolc.benchmarks.tsptw.convert import parse_text, write_instance
        return write_instance(parse_text(task["_instance"], task["instance"]), workdir, task.get("program", "standard"))
    from tgolc.examples import path
    return path(task["example"])


def run_compile(task: dict) -> dict:
    from tgolc.compiler.api import compile_file
    code = code_hash()
    with tempfile.TemporaryDirectory(prefix="tgolc_task_") as d:
        r = compile_file(program_file(task, Path(d)), horizon=task.get("horizon"),
                         objective=task.get("objective_option"), time_limit=task.get("time_limit"))
    s = r.seconds
    return {"status": r.status, "objective": _num(r.objective), "objective_float": None if r.objective is None
            else float(r.objective), "code": code, "horizon": r.horizon, "gap": r.gap, "message": r.message,
            "valid": None if r.check is None else bool(r.check.valid), "bound_active": r.bound_active,
            "variables": r.stats.get("variables"), "binaries": r.stats.get("binaries"), "rows": r.stats.get("rows"),
            "nonzeros": r.stats.get("nonzeros"), "control_states": r.stats.get("control_states"),
            "labels": r.stats.get("labels"),  # the exact search's (no MILP when it proved the answer)
            "ground_s": s.get("ground"), "encode_s": s.get("encode"), "solve_s": s.get("solve"),
            "check_s": (s.get("retime") or 0) + (s.get("check") or 0), "total_s": s.get("total"),
            "actions": None if r.schedule is None else [f"{a.name}({', '.join(a.args)})" for a in r.schedule.actions]}


def run_interpret(task: dict) -> dict:
    from tgolc.compiler.api import load_model
    from tgolc.runtime.interpreter import interpret
    with tempfile.TemporaryDirectory(prefix="tgolc_task_") as d:
        model = load_model(program_file(task, Path(d)))
    r = interpret(model, all=task.get("all", False), time_limit=task.get("time_limit"))
    spans = [ex.schedule.objective[1] for ex in r.executions]
    return {"status": r.status, "executions": len(r.executions), "exhausted": r.exhausted, "cut": r.cut,
            "timed_out": r.timed_out, "total_s": r.seconds,
            "first_makespan": _num(spans[0]) if spans else None,
            "best_makespan": _num(min(spans)) if spans else None}


def run_reference(task: dict) -> dict:
    from tgolc.benchmarks.tsptw.convert import parse_text
    from tgolc.benchmarks.tsptw.reference_milp import solve
    r = solve(parse_text(task["_instance"], task["instance"]), task["objective_option"], task.get("time_limit"))
    return {"status": r.status, "objective": _num(r.objective),
            "objective_float": None if r.objective is None else float(r.objective), "gap": r.gap,
            "tour": r.tour, **{k: r.stats.get(k) for k in ("variables", "binaries", "rows", "nonzeros", "zero_arcs")},
            "solve_s": r.seconds.get("solve"), "total_s": r.seconds.get("total")}


def run_coffee(task: dict) -> dict:
    from tgolc.benchmarks.coffee_scaling import measure
    with tempfile.TemporaryDirectory(prefix="bench_coffee_") as d:
        limit = task["time_limit"]
        return measure(task["n"], task["seed"], task["variant"], Path(d), limit, limit + GRACE)


RUNNERS = {"compile": run_compile, "interpret": run_interpret, "reference": run_reference, "coffee": run_coffee}


_CURRENT: subprocess.Popen | None = None  # the measurement this process is waiting on


def kill_current() -> None:
    """Kill the measurement subprocess in flight (a pool worker being stopped must not orphan it)."""
    if _CURRENT is not None and _CURRENT.poll() is None:
        _CURRENT.kill()


def recorded(task: dict) -> dict:
    """The task's fields that go into the results (not its `_` inputs)."""
    return {k: v for k, v in task.items() if not k.startswith("_")}


def measure(task: dict) -> dict:
    """Run one task in a subprocess with a hard timeout; the task's recorded fields plus its measurements."""
    limit = task.get("time_limit") or 600.0
    hard = limit * (2 if task["kind"] == "coffee" else 1) + GRACE * (3 if task["kind"] == "coffee" else 1)
    cmd = [sys.executable, "-m", "tgolc.benchmarks.tasks"]
    t = time.monotonic()
    global _CURRENT
    with subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True) as proc:
        _CURRENT = proc
        try:
            stdout, stderr = proc.communicate(json.dumps(task), timeout=hard)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            return {**recorded(task), "status": "timeout", "wall_s": time.monotonic() - t,
                    "message": f"killed after {hard:g} s (time limit {limit:g} s + grace)"}
        finally:
            _CURRENT = None
    wall = time.monotonic() - t
    lines = stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        err = (stderr or stdout).strip().splitlines()
        return {**recorded(task), "status": "error", "wall_s": wall, "message": " | ".join(err[-3:])}
    return {**recorded(task), **json.loads(lines[-1]), "wall_s": wall}


def _main() -> int:
    task = json.loads(sys.stdin.read())
    try:
        out = RUNNERS[task["kind"]](task)
    except Exception as e:  # a compiler error is a result to report, not a crash of the batch
        render = getattr(e, "render", None)
        text = render() if callable(render) else f"{type(e).__name__}: {e}"
        out = {"status": "error", "message": text.replace("\n", " | ")}
    print(json.dumps(out, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(_main())
