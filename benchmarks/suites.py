"""The benchmark suites: each turns the run's options into a list of tasks (benchmarks/tasks.py).

paper           examples/coffee.gol and singing.gol: interpreter (first answer, all answers), compiler
coffee-scaling  benchmarks/generators/coffee.py instances, via benchmarks/coffee_scaling.measure
tsptw           the TSPTW sets in /work/shared/data/tsptw, compiled from benchmarks/tsptw/tsptw_domain.gol
reference       the same instances, solved by the hand-written MILP (benchmarks/tsptw/reference_milp.py)
"""
from __future__ import annotations

import csv
import fnmatch
from dataclasses import dataclass
from pathlib import Path

from tgolc.benchmarks.tsptw.convert import DOMAIN, parse, to_gol

ROOT = Path(__file__).resolve().parent.parent
DATA = Path("/work/shared/data/tsptw")
SETS = ("dumas", "gendreau", "langevin", "solomon_pesant", "solomon_potvin_bengio", "afg")
# tgolc objective option per best_known.csv objective kind
TSPTW_OBJECTIVES = {"makespan": None, "travel_time": "minimize cost"}
# program variant -> (domain file, actions per execution for n customers)
PROGRAMS = {"standard": (DOMAIN, lambda n: 2 * n + 2),  # travel(i, j, now); serve(j, t) ... travel; home
            "compact": (DOMAIN.parent / "tsptw_compact_domain.gol", lambda n: n + 1)}  # visit(i, j, t) ...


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
    """(set, file, customers) of the selected instances, smallest first."""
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


def paper(opts, workdir: Path) -> list[dict]:
    tasks = []
    for prog in ("examples/coffee.gol", "examples/singing.gol"):
        path = str(ROOT / prog)
        base = {"suite": "paper", "program": prog, "time_limit": opts.time_limit, "path": path}
        tasks += [{**base, "id": f"{prog} interpret first", "kind": "interpret", "all": False, "tool": "interpreter (first)"},
                  {**base, "id": f"{prog} interpret all", "kind": "interpret", "all": True, "tool": "interpreter (all)"},
                  {**base, "id": f"{prog} compile", "kind": "compile", "tool": "compiler"}]
    return tasks


def coffee_scaling(opts, workdir: Path) -> list[dict]:
    return [{"suite": "coffee-scaling", "kind": "coffee", "id": f"coffee N={n} seed={k} {v}", "n": n, "seed": k,
             "variant": v, "time_limit": opts.time_limit}
            for n in opts.sizes for k in range(1, opts.seeds + 1) for v in opts.variants
            if not (v == "clash" and n < 2)]


def _tsptw_base(opts, suite: str) -> list[dict]:
    known = best_known()
    out = []
    for s, f, n in instances(opts):
        for kind in opts.objectives:
            k = known.get((s, f.name, kind))
            out.append({"suite": suite, "id": f"{s}/{f.name} {kind}", "set": s, "instance": f.name, "file": str(f),
                        "customers": n, "objective_kind": kind, "time_limit": opts.time_limit,
                        "best_known": None if k is None else k.value, "proven": None if k is None else k.proven})
    return out


def tsptw(opts, workdir: Path) -> list[dict]:
    domain, length = PROGRAMS[opts.program]
    tasks = []
    for t in _tsptw_base(opts, "tsptw"):
        gol = workdir / opts.program / t["set"]
        gol.mkdir(parents=True, exist_ok=True)
        path = gol / (Path(t["file"]).name.replace(".", "_") + ".gol")
        if not path.exists():
            path.write_text(to_gol(parse(t["file"]), domain))
        # every execution has exactly length(n) actions: give the compiler that horizon rather
        # than letting it deepen 2, 4, 8, ... past it
        tasks.append({**t, "kind": "compile", "path": str(path), "program": opts.program,
                      "objective_option": TSPTW_OBJECTIVES[t["objective_kind"]], "horizon": length(t["customers"])})
    return tasks


def reference(opts, workdir: Path) -> list[dict]:
    return [{**t, "kind": "reference", "objective_option": t["objective_kind"]} for t in _tsptw_base(opts, "reference")]


SUITES = {"paper": paper, "coffee-scaling": coffee_scaling, "tsptw": tsptw, "reference": reference}
