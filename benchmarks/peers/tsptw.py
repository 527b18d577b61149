"""tgolc against the CP-SAT TSPTW model (cpsat_tsptw.py), whole runs, on the same instances.

    python -m tgolc.benchmarks.peers.tsptw [--data DIR] [--instances dumas/n20w20.001.txt ... | --sample issue12]
        [--time-limit 60] [--ortools-python PYTHON] [--repeat K] [--out FILE.md]

Per instance, one after the other, each as processes of their own with a hard timeout of the time
limit + 30 s:
  tgolc   `python -m tgolc.benchmarks.tsptw.convert FILE -o DIR` then `python -m tgolc compile
          FILE.gol --horizon 2n+2 --time-limit L --json` (the compile checks its schedule with the
          trace checker, as it does by default); its seconds are the two processes' together;
  CP-SAT  `PYTHON benchmarks/peers/cpsat_tsptw.py FILE --time-limit L` (read, model, solve).
With --repeat K each tool runs K times per instance, alternating which goes first, and the run of
median seconds is reported. Both objectives (makespan) are compared with best_known.csv (benchmarks/report.py's verdicts).
PYTHON is a Python with OR-Tools: --ortools-python, else this Python if it has OR-Tools (the
`peers` extra); without one the script says so and exits 0.

The data: --data DIR (a directory with best_known.csv and one folder per set), else
benchmarks/data/tsptw inside the package when it is there.
"""
from __future__ import annotations

import argparse
import fnmatch
import importlib.util
import json
import math
import statistics
import sys
import tempfile
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

from tgolc.benchmarks.peers.common import machine_line, run_timed, seconds, table, warm_bytecode, write_output
from tgolc.benchmarks.report import verdict
from tgolc.benchmarks.suites import best_known
from tgolc.benchmarks.tsptw.convert import parse
from tgolc.compiler.errors import TgolcError, UsageError

HERE = Path(__file__).resolve().parent
PACKAGE_DATA = HERE.parent / "data" / "tsptw"
CPSAT = HERE / "cpsat_tsptw.py"
DEFAULT_INSTANCES = [f"dumas/n{n}w{w}.001.txt" for n in (20, 40, 60) for w in (20, 40, 60)]
# named samples (--sample NAME). issue12: issue 12's stretch goal, "prove every instance of the 10-instance
# sample that CP-SAT proves, at 30 s": Dumas n20-n60 across window widths (n60w40.003 is one the MILP
# struggles with), Solomon-Potvin-Bengio rc2 of 19-36 customers, Gendreau's wide windows at n20 and n40
SAMPLES = {
    "issue12": ["dumas/n20w40.001.txt", "dumas/n40w20.001.txt", "dumas/n40w60.001.txt", "dumas/n60w20.001.txt",
                "dumas/n60w40.003.txt", "solomon_potvin_bengio/rc_201.1.txt", "solomon_potvin_bengio/rc_205.2.txt",
                "solomon_potvin_bengio/rc_203.3.txt", "gendreau/n20w120.001.txt", "gendreau/n40w160.001.txt"],
}
GRACE = 30.0  # seconds past the time limit before a process is killed (as benchmarks/run.py does)


def data_dir(option: str | None) -> Path:
    """The TSPTW data: --data, else the package's benchmarks/data/tsptw if present."""
    path = Path(option) if option else PACKAGE_DATA
    if not (path / "best_known.csv").is_file():
        where = f"{option} has no best_known.csv" if option else "benchmarks/data/tsptw is not in this package"
        raise UsageError(f"no TSPTW data: {where}", hint="pass --data DIR (a directory with best_known.csv and the sets)")
    return path


def select(data: Path, patterns: list[str]) -> list[Path]:
    """The instance files named set/file (glob patterns allowed), in the order given."""
    names = sorted({f"{s}/{i}" for s, i, kind in best_known(data) if kind == "makespan"})
    out = []
    for pat in patterns:
        hits = fnmatch.filter(names, pat)
        if not hits:
            raise UsageError(f"{pat}: no instance with a makespan row in best_known.csv matches")
        out += [data / h for h in hits if data / h not in out]
    return out


def instances(opts) -> list[str]:
    """The instances asked for: --instances, else --sample's, else DEFAULT_INSTANCES."""
    return opts.instances or (SAMPLES[opts.sample] if opts.sample else DEFAULT_INSTANCES)


def ortools_python(option: str | None) -> str | None:
    if option:
        return option
    return sys.executable if importlib.util.find_spec("ortools") is not None else None


@dataclass(frozen=True)
class Outcome:
    status: str  # optimal | feasible | infeasible | unknown | timeout | error: ...
    objective: str | None
    seconds: float  # math.inf: killed
    convert: float | None = None  # tgolc: the converter's share of seconds
    cpu: float | None = None  # user + system seconds of the processes (CP-SAT runs on several cores)


@dataclass(frozen=True)
class Row:
    set: str
    instance: str
    customers: int
    known: str | None
    proven: bool | None
    tgolc: Outcome
    cpsat: Outcome

    @property
    def ratio(self) -> float | None:
        """tgolc's whole run / CP-SAT's, when both proved the optimum (the time to the same answer)."""
        if self.tgolc.status != "optimal" or self.cpsat.status != "optimal":
            return None
        return self.tgolc.seconds / self.cpsat.seconds

    @property
    def cpu_ratio(self) -> float | None:
        """The same in CPU seconds (CP-SAT's workers share the cores, tgolc's solve mostly uses one)."""
        if self.ratio is None or not self.tgolc.cpu or not self.cpsat.cpu:
            return None
        return self.tgolc.cpu / self.cpsat.cpu


def _killed() -> Outcome:
    return Outcome("timeout", None, math.inf)


def run_tgolc(file: Path, customers: int, limit: float, workdir: Path) -> Outcome:
    conv = run_timed([sys.executable, "-m", "tgolc.benchmarks.tsptw.convert", str(file), "-o", str(workdir)],
                     limit + GRACE)
    if conv.timed_out:
        return _killed()
    if conv.returncode != 0:
        return Outcome(f"error: convert exited {conv.returncode}", None, conv.seconds)
    gol = workdir / (file.name.replace(".", "_") + ".gol")
    comp = run_timed([sys.executable, "-m", "tgolc", "compile", str(gol), "--horizon", str(2 * customers + 2),
                      "--time-limit", f"{limit:g}", "--json"], limit + GRACE)
    total = conv.seconds + comp.seconds
    if comp.timed_out:
        return _killed()
    try:
        doc = json.loads(comp.stdout)
    except json.JSONDecodeError:
        return Outcome(f"error: compile exited {comp.returncode}: {comp.stderr.strip()[-200:]}", None, total)
    value = (doc.get("objective") or {}).get("value")
    cpu = None if conv.cpu is None or comp.cpu is None else conv.cpu + comp.cpu
    return Outcome(doc.get("status", "unknown"), value, total, conv.seconds, cpu)


def _median_run(runs: list[Outcome]) -> Outcome:
    """The run of median seconds (the lower one of an even count; a killed run counts as infinite)."""
    return sorted(runs, key=lambda o: o.seconds)[(len(runs) - 1) // 2]


def run_cpsat(python: str, file: Path, limit: float, workers: int | None) -> Outcome:
    cmd = [python, str(CPSAT), str(file), "--time-limit", f"{limit:g}"]
    if workers:
        cmd += ["--workers", str(workers)]
    run = run_timed(cmd, limit + GRACE)
    if run.timed_out:
        return _killed()
    if run.returncode != 0:
        return Outcome(f"error: exited {run.returncode}: {run.stderr.strip()[-200:]}", None, run.seconds)
    doc = json.loads(run.stdout)
    return Outcome(doc["status"], doc["objective"], run.seconds, cpu=run.cpu)


def _value(o: Outcome) -> str:
    """The objective as the data files write numbers: a decimal when it has one, else N/D."""
    if o.objective is None:
        return ""
    f = Fraction(o.objective)
    places = next((k for k in range(7) if (f * 10 ** k).denominator == 1), None)
    if places is None:
        return o.objective
    return str(Decimal(f.numerator * 10 ** places // f.denominator).scaleb(-places))


def _cpu(o: Outcome) -> str:
    return "" if o.cpu is None or math.isinf(o.seconds) else f"{o.cpu:.2f}"


def report(rows: list[Row], limit: float, header: str) -> str:
    lines = [header, "", f"Time limit {limit:g} s per tool (killed at {limit + GRACE:g} s); seconds are whole "
             "runs (processes, start-up included); makespan objective; verdicts against best_known.csv.", ""]
    body = []
    for r in rows:
        vt = verdict(r.tgolc.status, r.tgolc.objective, r.known, r.proven)
        vc = verdict(r.cpsat.status, r.cpsat.objective, r.known, r.proven)
        body.append([f"{r.set}/{r.instance}", r.customers, r.known or "", r.tgolc.status, _value(r.tgolc),
                     seconds(r.tgolc.seconds, limit + GRACE), seconds(r.tgolc.convert), _cpu(r.tgolc), vt, r.cpsat.status,
                     _value(r.cpsat), seconds(r.cpsat.seconds, limit + GRACE), _cpu(r.cpsat), vc,
                     "" if r.ratio is None else f"{r.ratio:.1f}x", "" if r.cpu_ratio is None else f"{r.cpu_ratio:.1f}x"])
    lines += table(["instance", "customers", "best known", "tgolc status", "tgolc value", "tgolc s", "of it convert s",
                    "tgolc CPU s", "tgolc verdict", "CP-SAT status", "CP-SAT value", "CP-SAT s", "CP-SAT CPU s",
                    "CP-SAT verdict", "ratio tgolc / CP-SAT", "ratio in CPU s"], body)
    ratios = [r.ratio for r in rows if r.ratio is not None]
    proved = {who: sum(getattr(r, who).status == "optimal" for r in rows) for who in ("tgolc", "cpsat")}
    lines += ["", f"Proven optimal: tgolc {proved['tgolc']}/{len(rows)}, CP-SAT {proved['cpsat']}/{len(rows)}. "
              + (f"Median ratio of whole runs (both optimal, {len(ratios)} instances): {statistics.median(ratios):.1f}x."
                 if ratios else "No instance where both proved the optimum.")]
    return "\n".join(lines)


def bugs(rows: list[Row]) -> bool:
    return any(verdict(o.status, o.objective, r.known, r.proven).startswith("BUG") or o.status.startswith("error")
               for r in rows for o in (r.tgolc, r.cpsat))


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", help="TSPTW data directory (best_known.csv, one folder per set)")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--instances", nargs="+", help="set/file, glob patterns allowed (default: Dumas n20-n60 "
                       "x w20-w60, .001)")
    which.add_argument("--sample", choices=sorted(SAMPLES), help="a named list of instances (SAMPLES)")
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds per tool and instance")
    p.add_argument("--ortools-python", help="a Python with OR-Tools for the CP-SAT peer")
    p.add_argument("--repeat", type=int, default=1, help="runs of each tool per instance (the median run is shown)")
    p.add_argument("--cpsat-workers", type=int, help="CP-SAT search workers (default: the CPUs)")
    p.add_argument("--out", help="write the Markdown here instead of stdout")
    p.add_argument("--force", action="store_true", help="let --out overwrite an existing file")
    return p


def run(opts) -> int:
    python = ortools_python(opts.ortools_python)
    if python is None:
        print("OR-Tools is not installed for this Python and --ortools-python is not given "
              "(pip install 'tgolc[peers]', or a separate venv with ortools): skipping the CP-SAT peer")
        return 0
    data = data_dir(opts.data)
    known = best_known(data)
    warm_bytecode()
    rows = []
    with tempfile.TemporaryDirectory(prefix="tgolc-peers-") as tmp:
        for file in select(data, instances(opts)):
            n = parse(file).customers
            k = known.get((file.parent.name, file.name, "makespan"))
            tgs, cps = [], []
            for i in range(opts.repeat):  # back to back, alternating which goes first
                if i % 2:
                    cps.append(run_cpsat(python, file, opts.time_limit, opts.cpsat_workers))
                tgs.append(run_tgolc(file, n, opts.time_limit, Path(tmp)))
                if not i % 2:
                    cps.append(run_cpsat(python, file, opts.time_limit, opts.cpsat_workers))
            tg, cp = _median_run(tgs), _median_run(cps)
            rows.append(Row(file.parent.name, file.name, n, k and k.value, k and k.proven, tg, cp))
            print(f"{file.parent.name}/{file.name}: tgolc {tg.status} {tg.objective} {seconds(tg.seconds)} s, "
                  f"CP-SAT {cp.status} {cp.objective} {seconds(cp.seconds)} s", file=sys.stderr)
    runs = f"; each tool's median run of {opts.repeat}" if opts.repeat > 1 else ""
    header = f"### TSPTW: tgolc and the CP-SAT model\n\nMachine: {machine_line()}{runs}"
    write_output(report(rows, opts.time_limit, header), opts.out, opts.force)
    return 1 if bugs(rows) else 0


def main(argv: list[str] | None = None) -> int:
    try:
        return run(parser().parse_args(argv))
    except TgolcError as e:
        print(e.render(), file=sys.stderr)
        return e.exit_status


if __name__ == "__main__":
    sys.exit(main())
