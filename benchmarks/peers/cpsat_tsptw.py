"""A straightforward OR-Tools CP-SAT model of the TSPTW (makespan), the peer of `tgolc compile`.

    python benchmarks/peers/cpsat_tsptw.py INSTANCE [--time-limit 60] [--workers 2]

Run it with a Python that has OR-Tools (a separate environment, or `pip install tgolc[peers]`):
this file imports only the standard library and ortools, and nothing in tgolc imports it
(tests/test_peers.py checks). benchmarks/peers/tsptw.py runs it as a subprocess.

Model, on the instance file's numbers (López-Ibáñez & Blum layout, see benchmarks/tsptw/convert.py),
scaled by 10^k to integers when the file has k decimals (exact: the file's numbers are decimals):
  * one literal per arc i -> j usable on time (a_i + d_ij <= b_j; into the depot: <= b_0), and
    AddCircuit over them (one tour through every node);
  * service start t_i in [a_i, b_i], t_0 = a_0 (the tour leaves the depot at its opening time);
    waiting before a window opens is allowed;
  * arc i -> j (j a customer): t_j >= t_i + d_ij; arc i -> depot: r >= t_i + d_i0, r in [a_0, b_0];
  * minimize r, the return time: tgolc's makespan for benchmarks/tsptw/tsptw_domain.gol.
The tour found is re-evaluated exactly (Fractions, earliest service times) before it is reported.

Prints one JSON object: status (optimal | feasible | infeasible | unknown), objective (exact, as
a fraction string), bound, tour, and seconds spent reading, modelling and solving.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from fractions import Fraction
from pathlib import Path


def read_instance(path: Path) -> tuple[list[list[Fraction]], list[tuple[Fraction, Fraction]]]:
    """(d, windows) of an instance file; d[i][j] includes the service time at i, node 0 is the depot."""
    toks = [t for line in path.read_text().splitlines() for t in line.split("#", 1)[0].split()]
    n = int(toks[0])
    if len(toks) != 1 + n * n + 2 * n:
        raise ValueError(f"{path}: {n} nodes need {1 + n * n + 2 * n} numbers, the file has {len(toks)}")
    vals = [Fraction(t) for t in toks[1:]]
    d = [vals[i * n:(i + 1) * n] for i in range(n)]
    rest = vals[n * n:]
    return d, [(rest[2 * i], rest[2 * i + 1]) for i in range(n)]


def scale_of(d, windows) -> int:
    """The least power of ten that makes every number an integer."""
    scale = 1
    for x in [v for row in d for v in row] + [v for w in windows for v in w]:
        while (x * scale).denominator != 1:
            scale *= 10
    return scale


def evaluate(tour: list[int], d, windows) -> Fraction | None:
    """The exact return time of a tour (depot first) with earliest service times; None if a window is missed."""
    t = windows[0][0]
    for i, j in zip(tour, tour[1:] + [0]):
        t = t + d[i][j]
        a, b = windows[j]
        if j != 0:
            t = max(t, a)
        if t > b:
            return None
    return t


def solve(path: Path, time_limit: float, workers: int) -> dict:
    from ortools.sat.python import cp_model

    t0 = time.monotonic()
    d, windows = read_instance(path)
    t1 = time.monotonic()
    n, k = len(windows), scale_of(d, windows)
    D = [[int(x * k) for x in row] for row in d]
    A, B = [int(a * k) for a, _ in windows], [int(b * k) for _, b in windows]
    m = cp_model.CpModel()
    t = [m.NewIntVar(A[i], B[i], f"t{i}") for i in range(n)]
    m.Add(t[0] == A[0])
    r = m.NewIntVar(A[0], B[0], "r")
    arcs, lits = [], {}
    for i in range(n):
        for j in range(n):
            if i == j or A[i] + D[i][j] > B[j]:
                continue
            x = m.NewBoolVar(f"x{i}_{j}")
            lits[i, j] = x
            arcs.append((i, j, x))
            m.Add((t[j] if j else r) >= t[i] + D[i][j]).OnlyEnforceIf(x)
    m.AddCircuit(arcs)
    m.Minimize(r)
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(0.1, time_limit - (time.monotonic() - t0))
    solver.parameters.num_workers = workers
    t2 = time.monotonic()
    code = solver.Solve(m)
    t3 = time.monotonic()
    status = {cp_model.OPTIMAL: "optimal", cp_model.FEASIBLE: "feasible",
              cp_model.INFEASIBLE: "infeasible"}.get(code, "unknown")
    out = {"instance": path.name, "status": status, "objective": None, "bound": None, "tour": None,
           "read_s": t1 - t0, "model_s": t2 - t1, "solve_s": t3 - t2, "arcs": len(arcs), "workers": workers}
    if status in ("optimal", "feasible"):
        succ = {i: j for (i, j), x in lits.items() if solver.Value(x)}
        tour = [0]
        while succ[tour[-1]] != 0:
            tour.append(succ[tour[-1]])
        exact = evaluate(tour, d, windows)
        if exact is None or exact > Fraction(solver.ObjectiveValue()) / k:
            raise RuntimeError(f"CP-SAT's tour does not re-evaluate to its objective: {tour}")
        out.update(objective=str(exact), bound=str(Fraction(int(solver.BestObjectiveBound()), k)), tour=tour)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="solve one TSPTW instance (makespan) with OR-Tools CP-SAT")
    p.add_argument("instance", type=Path)
    p.add_argument("--time-limit", type=float, default=60.0, help="seconds for the whole run (read, model, solve)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="CP-SAT search workers (default: the CPUs)")
    args = p.parse_args(argv)
    print(json.dumps(solve(args.instance, args.time_limit, args.workers)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
