"""Scaling of tgolc on random coffee-delivery instances (benchmarks/generators/coffee.py).

    python -m tgolc.benchmarks.coffee_scaling --sizes 4 8 12 16 --seeds 3 --interpreter-limit 20

For each N, seed and variant (feasible, unreachable, clash) it writes the instance to a temp dir,
runs compile_file (default options) and the reference interpreter's first answer, each in its own
subprocess with a hard timeout (--timeout), prints a Markdown table and medians per N, and writes
coffee_scaling.csv in the current directory (--csv FILE; an existing file is kept unless --force).
`tgolc bench coffee-scaling` runs the same measurements as a suite of the batch runner.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tgolc.benchmarks.generators.coffee import VARIANTS, write
from tgolc.benchmarks.report import write_file

ROOT = Path(__file__).resolve().parent.parent
CSV = "coffee_scaling.csv"  # under the current directory, never inside the installed package
EXPECTED = {"feasible": ("optimal", "feasible"), "unreachable": ("infeasible",), "clash": ("infeasible",)}


# ---- workers (run in a subprocess; print one JSON line)
def _work_compile(path: str) -> dict:
    from tgolc.compiler.api import compile_file
    t = time.monotonic()
    r = compile_file(path)
    wall = time.monotonic() - t
    s = r.seconds
    return {"status": r.status, "makespan": None if r.objective is None else str(r.objective),
            "horizon": r.horizon, "variables": r.stats.get("variables"), "binaries": r.stats.get("binaries"),
            "rows": r.stats.get("rows"), "ground_encode": s.get("ground", 0) + s.get("encode", 0),
            "solve": s.get("solve", 0), "check": s.get("retime", 0) + s.get("check", 0),
            "total": s.get("total", wall), "valid": None if r.check is None else bool(r.check.valid),
            "message": r.message}


def _work_interpret(path: str, limit: float) -> dict:
    from tgolc.compiler.api import load_model
    from tgolc.runtime.interpreter import interpret
    t = time.monotonic()
    r = interpret(load_model(path), time_limit=limit)
    ex = r.executions[0] if r.executions else None
    return {"status": r.status, "seconds": time.monotonic() - t, "timed_out": r.timed_out,
            "makespan": None if ex is None else str(ex.schedule.objective[1])}


def _run_worker(args: list[str], timeout: float) -> dict:
    cmd = [sys.executable, "-m", "tgolc.benchmarks.coffee_scaling", "--worker", *args]
    t = time.monotonic()
    try:
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "wall": time.monotonic() - t}
    wall = time.monotonic() - t
    if p.returncode != 0 or not p.stdout.strip():
        return {"status": "error", "wall": wall, "error": (p.stderr or p.stdout).strip().splitlines()[-1:]}
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["wall"] = wall
    return out


# ---- driver
COLUMNS = ["N", "seed", "variant", "status", "makespan", "horizon", "variables", "binaries", "rows",
           "ground+encode s", "solve s", "check s", "total s", "interp first s", "interp makespan",
           "ratio interp/compiler", "ok"]


def _f(x, nd=2):
    return "" if x is None else f"{x:.{nd}f}"


def measure(n: int, seed: int, variant: str, directory: Path, limit: float, timeout: float) -> dict:
    path = write(n, seed, variant, directory)
    c = _run_worker(["compile", str(path)], timeout)
    i = _run_worker(["interpret", str(path), str(limit)], limit + 60)
    row = {"N": n, "seed": seed, "variant": variant, "status": c["status"], "makespan": c.get("makespan"),
           "horizon": c.get("horizon"), "variables": c.get("variables"), "binaries": c.get("binaries"),
           "rows": c.get("rows"), "ground+encode s": c.get("ground_encode"), "solve s": c.get("solve"),
           "check s": c.get("check"), "total s": c.get("total", c.get("wall") if c["status"] == "timeout" else None),
           "compile wall s": c.get("wall"), "message": c.get("message", c.get("error", "")),
           "valid": c.get("valid"), "interp status": i["status"], "interp makespan": i.get("makespan")}
    if i["status"] == "execution":
        row["interp first s"] = i["seconds"]
    elif i["status"] in ("unknown", "timeout") or i.get("timed_out"):
        row["interp first s"] = None
        row["interp first"] = f">{limit:g}"
    else:  # no-execution: the search space was exhausted
        row["interp first s"] = i.get("seconds")
        row["interp first"] = f"none ({i.get('seconds', 0):.2f})"
    total = row["total s"]
    if row.get("interp first s") is not None and i["status"] == "execution" and total:
        row["ratio"] = f"{row['interp first s'] / total:.2f}"
    elif total and c["status"] != "timeout":
        row["ratio"] = f">{limit / total:.2f}" if i["status"] != "no-execution" else f"{i['seconds'] / total:.2f}"
    else:
        row["ratio"] = ""
    ok = c["status"] in EXPECTED[variant]
    if variant == "feasible":
        ok = ok and row["valid"] is True
    row["ok"] = "yes" if ok else "NO"
    return row


def md_row(r: dict) -> str:
    interp = r.get("interp first") or _f(r.get("interp first s"))
    cells = [r["N"], r["seed"], r["variant"], r["status"], r["makespan"] or "", r["horizon"] or "",
             r["variables"] or "", r["binaries"] or "", r["rows"] or "", _f(r["ground+encode s"]), _f(r["solve s"]),
             _f(r["check s"]), _f(r["total s"]), interp, r["interp makespan"] or "", r["ratio"], r["ok"]]
    return "| " + " | ".join(map(str, cells)) + " |"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2, 4, 6, 8])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    ap.add_argument("--interpreter-limit", type=float, default=20.0)
    ap.add_argument("--timeout", type=float, default=300.0, help="hard per-instance compile timeout (s)")
    ap.add_argument("--stop-after", type=float, default=60.0,
                    help="stop growing N once a feasible compile takes longer than this (s)")
    ap.add_argument("--csv", default=CSV, help=f"the rows as CSV (default ./{CSV})")
    ap.add_argument("--force", action="store_true", help="let --csv replace an existing file")
    ap.add_argument("--worker", nargs="+", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if not a.worker and Path(a.csv).exists() and not a.force:
        ap.error(f"{a.csv} exists; refusing to overwrite it (choose another --csv or pass --force)")
    if a.worker:
        kind, *rest = a.worker
        out = _work_compile(rest[0]) if kind == "compile" else _work_interpret(rest[0], float(rest[1]))
        print(json.dumps(out))
        return 0

    rows: list[dict] = []
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS), flush=True)
    with tempfile.TemporaryDirectory(prefix="coffee_scaling_") as d:
        for n in a.sizes:
            slow = False
            for seed in range(1, a.seeds + 1):
                for v in a.variants:
                    if v == "clash" and n < 2:
                        continue
                    r = measure(n, seed, v, Path(d), a.interpreter_limit, a.timeout)
                    rows.append(r)
                    print(md_row(r), flush=True)
                    if v == "feasible" and (r["status"] == "timeout" or (r["total s"] or 0) > a.stop_after):
                        slow = True
            if slow:
                print(f"\nstopping: a feasible compile at N={n} took over {a.stop_after:g} s", flush=True)
                break

    Path(a.csv).parent.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0].keys()) if rows else []
    for r in rows:
        keys += [k for k in r if k not in keys]
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=keys)
    w.writeheader()
    w.writerows(rows)
    write_file(Path(a.csv), text.getvalue())

    print("\nMedians per N (compile total s; interpreter first-answer s, timeouts counted as the limit):\n")
    print("| N | variant | compile total s | interp first s | variables | rows |")
    print("|---|---|---|---|---|---|")
    for n in sorted({r["N"] for r in rows}):
        for v in a.variants:
            rs = [r for r in rows if r["N"] == n and r["variant"] == v]
            if not rs:
                continue
            tot = [r["total s"] for r in rs if r["total s"] is not None]
            it = [r["interp first s"] if r.get("interp first s") is not None else a.interpreter_limit for r in rs]
            var = [r["variables"] for r in rs if r["variables"]]
            rws = [r["rows"] for r in rs if r["rows"]]
            med = lambda xs, nd=2: _f(statistics.median(xs), nd) if xs else ""
            print(f"| {n} | {v} | {med(tot)} | {med(it)} | {med(var, 0)} | {med(rws, 0)} |")
    bad = [r for r in rows if r["ok"] != "yes"]
    print(f"\n{len(rows) - len(bad)}/{len(rows)} instances as expected; wrote {a.csv}")
    for r in bad:
        print(f"  unexpected: N={r['N']} seed={r['seed']} {r['variant']}: {r['status']} {r['message']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
