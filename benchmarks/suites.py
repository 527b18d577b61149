"""The benchmark suites: each turns the run's options into a list of tasks (benchmarks/tasks.py).

paper           the shipped examples coffee.gol and singing.gol: interpreter (first answer, all answers), compiler
coffee-scaling  benchmarks/generators/coffee.py instances, via benchmarks/coffee_scaling.measure
tsptw           the TSPTW sets shipped in benchmarks/data/tsptw (or --data DIR), compiled from
                benchmarks/tsptw/tsptw_domain.gol
reference       the same instances, solved by the hand-written MILP (benchmarks/tsptw/reference_milp.py)

A task names what it measures without a path of this machine: an example by its name, a TSPTW
instance by its path relative to the data root (`dumas/n20w20.001.txt`), with the file's text in
`_instance` (fields starting with `_` are inputs, left out of the results). So a task runs as it
is on another machine with tgolc installed (a Dask worker), and results never record local paths.
"""
from __future__ import annotations

import csv
import fnmatch
from dataclasses import dataclass
from pathlib import Path

from tgolc.benchmarks.tsptw.convert import parse

DATA = Path(__file__).resolve().parent / "data" / "tsptw"  # the copy shipped with the package
SETS = ("dumas", "gendreau", "langevin", "solomon_pesant", "solomon_potvin_bengio", "afg")
# tgolc objective option per best_known.csv objective kind
TSPTW_OBJECTIVES = {"makespan": None, "travel_time": "minimize cost"}
# actions per execution for n customers, per program variant (benchmarks/tsptw/convert.py PROGRAMS)
LENGTHS = {"standard": lambda n: 2 * n + 2,  # travel(i, j, now); serve(j, t) ... travel; home
           "compact": lambda n: n + 1}  # visit(i, j, t) ...
PAPER = ("coffee.gol", "singing.gol")


def data_root(opts) -> Path:
    """The TSPTW data the run reads: --data DIR, else the copy shipped with tgolc."""
    root = Path(opts.data) if getattr(opts, "data", None) else DATA
    if not (root / "best_known.csv").is_file():
        from tgolc.compiler.errors import UsageError
        raise UsageError(f"no TSPTW data in {root}: best_known.csv is missing",
                         hint="--data DIR names a folder laid out as benchmarks/data/tsptw (best_known.csv, one folder per set)")
    return root


@dataclass(frozen=True)
class Known:
    value: str
    proven: bool


def best_known(data: Path = DATA) -> dict[tuple[str, str, str], Known]:
    """(set, instance, objective_kind) -> best-known value (as written) and whether it is proven."""
    with open(data / "best_known.csv", newline="") as fh:
        return {(r["set"], r["instance"], r["objective_kind"]): Known(r["best_known_value"], r["proven_optimal"] == "yes")
                for r in csv.DictReader(fh)}


def instances(opts, data: Path = DATA) -> list[tuple[str, Path, int]]:
    """(set, file, customers) of the selected instances, smallest first (file inside `data`)."""
    known = best_known(data)
    names = {(s, i): None for s, i, _ in known}
    out = []
    for s, name in names:
        if s not in opts.sets:
            continue
        if opts.instances and not any(fnmatch.fnmatch(name, pat) for pat in opts.instances):
            continue
        f = data / s / name
        n = parse(f).customers
        if opts.min_customers <= n <= opts.max_customers:
            out.append((s, f, n))
    return sorted(out, key=lambda t: (t[2], t[0], t[1].name))


def paper(opts) -> list[dict]:
    tasks = []
    for name in PAPER:
        prog = f"examples/{name}"
        base = {"suite": "paper", "program": prog, "example": name, "time_limit": opts.time_limit}
        tasks += [{**base, "id": f"{prog} interpret first", "kind": "interpret", "all": False, "tool": "interpreter (first)"},
                  {**base, "id": f"{prog} interpret all", "kind": "interpret", "all": True, "tool": "interpreter (all)"},
                  {**base, "id": f"{prog} compile", "kind": "compile", "tool": "compiler"}]
    return tasks


def coffee_scaling(opts) -> list[dict]:
    return [{"suite": "coffee-scaling", "kind": "coffee", "id": f"coffee N={n} seed={k} {v}", "n": n, "seed": k,
             "variant": v, "time_limit": opts.time_limit}
            for n in opts.sizes for k in range(1, opts.seeds + 1) for v in opts.variants
            if not (v == "clash" and n < 2)]


def _tsptw_base(opts, suite: str) -> list[dict]:
    data = data_root(opts)
    known = best_known(data)
    out = []
    for s, f, n in instances(opts, data):
        text = f.read_text()
        for kind in opts.objectives:
            k = known.get((s, f.name, kind))
            out.append({"suite": suite, "id": f"{s}/{f.name} {kind}", "set": s, "instance": f.name,
                        "file": f.relative_to(data).as_posix(), "customers": n, "objective_kind": kind,
                        "time_limit": opts.time_limit, "best_known": None if k is None else k.value,
                        "proven": None if k is None else k.proven, "_instance": text})
    return out


def tsptw(opts) -> list[dict]:
    # every execution has exactly LENGTHS[program](n) actions: give the compiler that horizon rather
    # than letting it deepen 2, 4, 8, ... past it
    return [{**t, "kind": "compile", "program": opts.program, "objective_option": TSPTW_OBJECTIVES[t["objective_kind"]],
             "horizon": LENGTHS[opts.program](t["customers"])} for t in _tsptw_base(opts, "tsptw")]


def reference(opts) -> list[dict]:
    return [{**t, "kind": "reference", "objective_option": t["objective_kind"]} for t in _tsptw_base(opts, "reference")]


SUITES = {"paper": paper, "coffee-scaling": coffee_scaling, "tsptw": tsptw, "reference": reference}
