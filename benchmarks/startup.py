"""Start-up and front-end costs: `python -m tgolc.benchmarks.startup [--repeat 5] [--instance FILE]`.

Two tables, each figure the median of `--repeat` runs, with the machine's load (`os.getloadavg`)
before and after, since the machine may be shared:

* commands, each a fresh process: `tgolc --help`, `tgolc check examples/coffee.gol` (a schedule
  compiled first), `tgolc compile examples/coffee.gol`. Wall seconds and CPU seconds (user + system of
  the child; less disturbed by other load than wall time). One untimed run of each comes first, with
  Python's bytecode caches allowed (PYTHONDONTWRITEBYTECODE unset), as on a user's machine.
* the phases of one TSPTW compile (default Dumas n40w20.001 from the shared data, horizon 2n + 2),
  in this process: parse, resolve and chains timed here, then ground, encode (the arc encoding, its
  time-bound LPs included), solve, retime and check as `compile_model` reports them.

Run it from another checkout's package (PYTHONPATH=that/package/root python path/to/startup.py) to
measure that version under the same load: the script uses only the compiler's public stages.
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tgolc.benchmarks.peers.common import user_env

ROOT = Path(__file__).resolve().parent.parent
COFFEE = ROOT / "examples" / "coffee.gol"


def _load() -> str:
    return "/".join(f"{x:.2f}" for x in os.getloadavg())


def _run(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, env=user_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def commands(repeat: int, workdir: Path) -> list[tuple[str, float, float]]:
    tgolc = [sys.executable, "-m", "tgolc"]
    schedule = workdir / "coffee.json"
    subprocess.run([*tgolc, "compile", str(COFFEE), "-o", str(schedule)], env=user_env(), check=True,
                   stdout=subprocess.DEVNULL)
    rows = []
    for label, argv in (("tgolc --help", [*tgolc, "--help"]),
                        ("tgolc check examples/coffee.gol", [*tgolc, "check", str(COFFEE), str(schedule)]),
                        ("tgolc compile examples/coffee.gol", [*tgolc, "compile", str(COFFEE)])):
        _run(argv)  # warm: bytecode caches written
        runs = [_run(argv) for _ in range(repeat)]
        rows.append((label, statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)))
    return rows


def phases(instance: Path, workdir: Path) -> tuple[float, dict[str, float], dict[str, float], dict[str, float]]:
    """The optimum, wall and CPU seconds per phase, and their totals, of one makespan compile of a
    TSPTW instance (horizon 2n + 2, as the tsptw suite runs it): parse, resolve and chains timed here;
    ground (chains included), encode (time bounds included), solve, retime and check as `compile_model`
    reports them (wall seconds; their CPU is the compile's CPU split in the same proportions)."""
    from tgolc.benchmarks.tsptw.convert import write
    from tgolc.compiler.api import compile_model
    from tgolc.compiler.frontend.parser import parse_file
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.semantics.resolve import resolve

    program = str(write(instance, workdir))
    out: dict[str, float] = {}  # wall seconds per phase
    cpu: dict[str, float] = {}  # CPU seconds of this process (every thread) per phase

    def timed(name, f, *args, **kwargs):
        t, c = time.perf_counter(), time.process_time()
        value = f(*args, **kwargs)
        out[name] = time.perf_counter() - t
        cpu[name] = time.process_time() - c
        return value

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 20_000))
    model = timed("resolve", resolve, timed("parse", parse_file, program), program)
    grounded = ground(model)
    timed("chains", compress, grounded)
    horizon = 2 * (len(model.domain("Node")) - 1) + 2  # every execution: 2n + 2 actions
    result = timed("compile", compile_model, model, horizon=horizon, path=program)
    parts = {p: result.seconds.get(p, 0.0) for p in ("ground", "encode", "solve", "retime", "check")}
    share = cpu.pop("compile") / max(out.pop("compile"), 1e-9)
    for p, seconds in parts.items():
        out[p], cpu[p] = seconds, seconds * share
    out["ground"] -= out["chains"]  # compile_model's "ground" includes the chains
    cpu["ground"] -= cpu["chains"]
    total = {"wall": sum(out.values()), "CPU": sum(cpu.values())}
    return float(result.objective), out, cpu, total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--instance", type=Path, help="a TSPTW instance file (default: Dumas n40w20.001 of the shared data)")
    ap.add_argument("--no-tsptw", action="store_true", help="only the commands")
    a = ap.parse_args(argv)
    import tgolc

    print(f"tgolc from {Path(tgolc.__file__).parent.parent.name}/, load before {_load()}")
    with tempfile.TemporaryDirectory() as tmp:
        print("\n| command | wall s (median) | CPU s (median) |\n|---|---:|---:|")
        for label, wall, cpu in commands(a.repeat, Path(tmp)):
            print(f"| `{label}` | {wall:.2f} | {cpu:.2f} |")
        if not a.no_tsptw:
            from tgolc.benchmarks.suites import DATA
            instance = a.instance or DATA / "dumas" / "n40w20.001.txt"
            optimum, wall, cpu, total = phases(instance, Path(tmp))
            print(f"\nTSPTW {instance.name} (makespan {optimum:g}), seconds per phase:\n")
            print("| | " + " | ".join(wall) + " | total |\n|---|" + "---:|" * (len(wall) + 1))
            for label, found in (("wall", wall), ("CPU", cpu)):
                print(f"| {label} | " + " | ".join(f"{v:.2f}" for v in found.values()) + f" | {total[label]:.2f} |")
    print(f"\nload after {_load()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
