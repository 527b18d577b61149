"""Seconds of each pass of one `tgolc compile`, for any program: where the compiler's own time goes.

    python -m tgolc.benchmarks.passes FILE.gol [FILE.gol ...] [--repeat 3]

Each run is a fresh interpreter (a subprocess) that imports tgolc, wraps the named functions of
PASSES (where other modules imported them by name too) with a timer, and compiles the file through
the API (compiler/api.py, as `tgolc compile` does). Printed per file, medians over --repeat runs: the
import of tgolc, the whole compile (wall and CPU) and each pass's inclusive wall and CPU seconds and
calls. Inclusive: a pass's figure contains the passes it calls (`ArcEncoder.__init__` contains the
time bounds, `backend.solve` contains `_solve_highs`, HiGHS's own run). The machine's load is printed
with the figures: on a shared machine read the shares, not the absolute seconds. A name that the code
no longer has is left out of the table (the table shows what was measured).
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import subprocess
import sys
import time

# (module, function or Class.method), in pipeline order
PASSES = (
    ("tgolc.compiler.pipeline", "load"),
    ("tgolc.compiler.passes.ground", "ground"),
    ("tgolc.compiler.passes.chains", "compress"),
    ("tgolc.compiler.pipeline", "analyse"),
    ("tgolc.compiler.pipeline", "choose_encoding"),
    ("tgolc.compiler.pipeline", "_Run.exact_search"),  # the exact search over the arc model (labels.py)
    ("tgolc.compiler.pipeline", "_Run.proven_answer"),  # its path re-timed exactly, when it proves
    ("tgolc.compiler.passes.timebounds", "time_bound"),
    ("tgolc.compiler.passes.timebounds", "edge_bounds"),
    ("tgolc.compiler.backends.milp.arcs", "ArcEncoder.__init__"),
    ("tgolc.compiler.backends.milp.arcs", "ArcEncoder.build"),
    ("tgolc.compiler.backends.milp.arcs", "ArcEncoder.start_values"),
    ("tgolc.compiler.backends.milp.encode", "Encoder.build"),
    ("tgolc.compiler.backends.milp.backend", "solve"),
    ("tgolc.compiler.backends.milp.backend", "_solve_highs"),
    ("tgolc.compiler.pipeline", "retime"),
    ("tgolc.compiler.pipeline", "check"),
)


def _timed(passes, spent: dict) -> None:
    """Wrap each pass with a timer that adds to spent[name] = [wall, cpu, calls]."""
    for module_name, qualified in passes:
        module = importlib.import_module(module_name)
        owner, name = module, qualified
        if "." in qualified:
            owner, name = getattr(module, qualified.split(".")[0], None), qualified.split(".")[1]
        f = getattr(owner, name, None) if owner is not None else None
        if f is None:
            continue
        key = f"{module_name.rsplit('.', 1)[1]}.{qualified}"
        spent[key] = [0.0, 0.0, 0]

        def timer(*args, _f=f, _key=key, **kwargs):
            wall, cpu = time.perf_counter(), time.process_time()
            try:
                return _f(*args, **kwargs)
            finally:
                s = spent[_key]
                s[0] += time.perf_counter() - wall
                s[1] += time.process_time() - cpu
                s[2] += 1
        setattr(owner, name, timer)
        if owner is module:  # also where another module imported it by name
            for m in list(sys.modules.values()):
                if getattr(m, "__name__", "").startswith("tgolc.") and getattr(m, name, None) is f:
                    setattr(m, name, timer)


def _worker(path: str) -> dict:
    wall, cpu = time.perf_counter(), time.process_time()
    from tgolc.compiler import api
    imported = time.perf_counter() - wall
    spent: dict = {}
    _timed(PASSES, spent)
    r = api.compile_file(path)
    return {"status": str(r.status), "objective": str(r.objective), "import": imported,
            "wall": time.perf_counter() - wall, "cpu": time.process_time() - cpu,
            "passes": {k: v for k, v in spent.items() if v[2]}}


def table(path: str, repeat: int) -> list[str]:
    runs = []
    for _ in range(repeat):
        p = subprocess.run([sys.executable, "-m", "tgolc.benchmarks.passes", "--worker", path],
                           capture_output=True, text=True, check=False)
        if p.returncode != 0:
            return [f"## {path}: the run failed", "", "```", p.stderr[-2000:], "```"]
        runs.append(json.loads(p.stdout.strip().splitlines()[-1]))

    def median(get) -> float:
        return statistics.median(get(r) for r in runs)
    first = runs[0]
    lines = [f"## {os.path.basename(path)}: {first['status']} {first['objective']}",
             "", f"whole compile in-process: wall {median(lambda r: r['wall']):.2f} s, CPU {median(lambda r: r['cpu']):.2f} s "
             f"(of it importing tgolc {median(lambda r: r['import']):.2f} s); medians of {repeat}", "",
             "| pass (inclusive) | wall s | CPU s | calls |", "|---|---:|---:|---:|"]
    for key, (_, _, calls) in first["passes"].items():
        wall = statistics.median(r["passes"].get(key, [0, 0])[0] for r in runs)
        cpu = statistics.median(r["passes"].get(key, [0, 0])[1] for r in runs)
        lines.append(f"| `{key}` | {wall:.3f} | {cpu:.3f} | {calls} |")
    return lines


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        print(json.dumps(_worker(argv[1])))
        return
    ap = argparse.ArgumentParser(prog="python -m tgolc.benchmarks.passes", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args(argv)
    print(f"load before {'/'.join(f'{x:.2f}' for x in os.getloadavg())}\n")
    for path in a.files:
        print("\n".join(table(path, a.repeat)) + "\n")
    print(f"load after {'/'.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
