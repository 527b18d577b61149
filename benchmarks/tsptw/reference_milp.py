"""A hand-written arc-and-time MILP for the TSPTW: what a user would write instead of a program.

    python -m tgolc.benchmarks.tsptw.reference_milp FILE [--objective travel_time|makespan] [--time-limit S]

Nodes 0..n, 0 the depot; d[i][j] is the travel time plus the service time at i (the files'
convention), [a_i, b_i] the windows. Variables and rows:

    x[i,j] in {0,1}  for every arc i != j that survives the window test a_i + d_ij <= b_j
                     (an arc that cannot be used on time by any schedule is left out)
    t[i] in [a_i, b_i]   service start at customer i;  t[0] = a_0 (leave the depot at its opening)
    r in [a_0, b_0]      return time to the depot

    sum_j x[i,j] = 1, sum_j x[j,i] = 1                       every node left and entered once
    t[j] >= t[i] + d_ij - M_ij (1 - x[i,j])   (j != 0)       time propagation, waiting allowed
    r    >= t[i] + d_i0 - M_i0 (1 - x[i,0])                  return
    with the tight M_ij = max(0, b_i + d_ij - a_j) (b_0 = a_0 for the depot as origin, since
    t[0] = a_0; a_j for the return is a_0): the row is redundant at x = 0 given the bounds.

Subtour elimination without the triangle inequality: summing the time rows around a cycle C of
customers with every x = 1 gives 0 >= sum_{C} d_ij, so every cycle with a positive-cost arc is cut
by the time rows alone (d >= 0 in every file). Only cycles made entirely of zero-cost arcs survive
(Dumas/Gendreau have customer pairs at distance 0 with no service time). For those, each
zero-cost arc between customers gets an MTZ order row
    u[j] >= u[i] + 1 - n (1 - x[i,j]),    u in [1, n],
which cuts every cycle of zero arcs (summing gives 0 >= |C|). Together: no subtour survives, and
no reliance on the triangle inequality (no row such as "r >= t_i + d_i0 for every i").

Objectives: travel_time = sum d_ij x_ij (waiting not counted); makespan = r.

Solved with the compiler's own solve function (compiler/backends/milp/backend.solve: cvxpy with
HiGHS, the same options: relative gap, absolute gap 1e-9, time limit, threads) so both models see
exactly the same solver set-up.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import scipy.sparse as sp
from tgolc.benchmarks.tsptw.convert import Instance, parse

OBJECTIVES = ("travel_time", "makespan")


@dataclass
class ReferenceModel:
    """The MILP in the form compiler.backends.milp.backend.solve reads (names, bounds, rows)."""
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    A_ub: sp.csr_matrix
    b_ub: np.ndarray
    A_eq: sp.csr_matrix
    b_eq: np.ndarray
    c: np.ndarray
    sense: str
    arcs: list[tuple[int, int]]  # column k < len(arcs) is x[arcs[k]]
    stats: dict = field(default_factory=dict)


class _Rows:
    def __init__(self):
        self.rows, self.cols, self.vals, self.rhs = [], [], [], []

    def add(self, terms: dict[int, float], rhs: float) -> None:
        r = len(self.rhs)
        for col, v in terms.items():
            self.rows.append(r)
            self.cols.append(col)
            self.vals.append(v)
        self.rhs.append(rhs)

    def matrix(self, ncols: int):
        A = sp.csr_matrix((self.vals, (self.rows, self.cols)), shape=(len(self.rhs), ncols))
        return A, np.array(self.rhs, dtype=float)


def usable_arcs(inst: Instance) -> list[tuple[int, int]]:
    """Arcs i -> j (i != j) that some on-time schedule could use: a_i + d_ij <= b_j."""
    n = inst.nodes
    out = []
    for i in range(n):
        ai = inst.window(i)[0]
        for j in range(n):
            if i != j and ai + inst.d(i, j) <= inst.window(j)[1]:
                out.append((i, j))
    return out


def build(inst: Instance, objective: str = "travel_time") -> ReferenceModel:
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}")
    n = inst.nodes
    arcs = usable_arcs(inst)
    zero = [(i, j) for i, j in arcs if i and j and inst.d(i, j) <= 0]
    names = [f"x[{i},{j}]" for i, j in arcs] + [f"t[{i}]" for i in range(n)] + ["r"]
    tcol = {i: len(arcs) + i for i in range(n)}
    rcol = len(arcs) + n
    ucol = {}
    for i in sorted({v for arc in zero for v in arc}):
        ucol[i] = len(names)
        names.append(f"u[{i}]")
    a = [float(inst.window(i)[0]) for i in range(n)]
    b = [float(inst.window(i)[1]) for i in range(n)]
    lower = np.array([0.0] * len(arcs) + a[:1] + a[1:] + [a[0]] + [1.0] * len(ucol))
    upper = np.array([1.0] * len(arcs) + a[:1] + b[1:] + [b[0]] + [float(n - 1)] * len(ucol))
    integer = np.array([True] * len(arcs) + [False] * (n + 1 + len(ucol)))

    eq, ub = _Rows(), _Rows()
    for v in range(n):
        eq.add({k: 1.0 for k, (i, j) in enumerate(arcs) if i == v}, 1.0)
        eq.add({k: 1.0 for k, (i, j) in enumerate(arcs) if j == v}, 1.0)
    for k, (i, j) in enumerate(arcs):
        d = float(inst.d(i, j))
        bi = a[0] if i == 0 else b[i]
        M = max(0.0, bi + d - a[j])
        # t_i + d - t_j <= M (1 - x)  <=>  t_i - t_j + M x <= M - d   (t_j is r when j is the depot)
        ub.add({tcol[i]: 1.0, (rcol if j == 0 else tcol[j]): -1.0, k: M}, M - d)
    for k, (i, j) in enumerate(arcs):
        if (i, j) in zero:
            big = float(n - 1)
            # u_i + 1 - u_j <= big (1 - x)  <=>  u_i - u_j + big x <= big - 1
            ub.add({ucol[i]: 1.0, ucol[j]: -1.0, k: big}, big - 1.0)
    ncols = len(names)
    A_eq, b_eq = eq.matrix(ncols)
    A_ub, b_ub = ub.matrix(ncols)
    c = np.zeros(ncols)
    if objective == "travel_time":
        for k, (i, j) in enumerate(arcs):
            c[k] = float(inst.d(i, j))
    else:
        c[rcol] = 1.0
    stats = {"variables": ncols, "binaries": len(arcs), "rows": A_eq.shape[0] + A_ub.shape[0],
             "nonzeros": int(A_eq.nnz + A_ub.nnz), "arcs": len(arcs), "zero_arcs": len(zero)}
    return ReferenceModel(names, lower, upper, integer, A_ub, b_ub, A_eq, b_eq, c, "min", arcs, stats)


@dataclass
class ReferenceResult:
    status: str
    objective: Fraction | None  # exact value of the tour found, recomputed from the file's numbers
    tour: list[int] | None
    gap: float | None
    stats: dict
    seconds: dict


def tour_of(model: ReferenceModel, values: np.ndarray) -> list[int]:
    succ = {i: j for k, (i, j) in enumerate(model.arcs) if values[k] > 0.5}
    tour, v = [0], succ[0]
    while v != 0 and len(tour) <= len(succ):
        tour.append(v)
        v = succ[v]
    return tour


def evaluate(inst: Instance, tour: list[int]) -> tuple[Fraction, Fraction, bool]:
    """(travel_time, makespan, feasible) of the tour 0 -> tour[1:] -> 0, exactly."""
    t = inst.window(0)[0]
    travel = Fraction(0)
    ok = sorted(tour) == list(range(inst.nodes))
    for i, j in zip(tour, tour[1:] + [0]):
        travel += inst.d(i, j)
        aj, bj = inst.window(j)
        t = t + inst.d(i, j)
        if j:
            t = max(t, aj)
        ok = ok and t <= bj
    return travel, t, ok


def solve(inst: Instance, objective: str = "travel_time", time_limit: float | None = None,
          gap: float = 0.0, threads: int | None = None) -> ReferenceResult:
    from tgolc.compiler.backends.milp import backend

    t0 = time.monotonic()
    model = build(inst, objective)
    seconds = {"build": time.monotonic() - t0}
    res = backend.solve(model, "HIGHS", time_limit, gap, threads)
    seconds["solve"] = res.seconds
    value = tour = None
    if res.values is not None:
        tour = tour_of(model, res.values)
        travel, makespan, ok = evaluate(inst, tour)
        if not ok:
            raise RuntimeError(f"{inst.name}: the reference MILP's tour {tour} is not a feasible TSPTW tour")
        value = travel if objective == "travel_time" else makespan
    seconds["total"] = time.monotonic() - t0
    return ReferenceResult(res.status, value, tour, res.gap, model.stats, seconds)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="solve a TSPTW instance with the hand-written MILP")
    ap.add_argument("file")
    ap.add_argument("--objective", default="travel_time", choices=OBJECTIVES)
    ap.add_argument("--time-limit", type=float)
    ap.add_argument("--gap", type=float, default=0.0)
    a = ap.parse_args(argv)
    r = solve(parse(a.file), a.objective, a.time_limit, a.gap)
    shown = "" if r.objective is None else f" ({float(r.objective):.6g})"
    print(f"{r.status}: {a.objective} = {r.objective}{shown} tour {r.tour}")
    print(f"model: {r.stats}; solve {r.seconds['solve']:.2f}s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
