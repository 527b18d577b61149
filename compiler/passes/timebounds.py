"""Bounds read off each edge's own constraints: the data the MILP's tight rows and big-Ms need.

In: an Automaton (after `chains.compress`), the start time and the model's time bound. Out:
  `edge_times`: for every action edge e (by id) an `EdgeTimes`, or None if its guard is
    infeasible on its own:
      lo    the earliest time its last action can have,
      hi    the latest time its last action can have,
      wait  the least time that passes from `now` (the boundary where it starts) to its last action;
  `register_ranges`: for every numeric register, an interval holding every value it can take in an
    execution (the hull, over the edges that mention it, of what each edge allows);
  `edge_bounds`: both, from one LP (what the encoders call).
Each bound is an LP over one edge's constraints: the conjunctive linear parts of its guard (strict
inequalities relaxed, disjunctions and `!=` dropped), `time = e.time`, the chain's register
bindings, and every symbol inside [-bound, bound] (`now` and `time` inside [start, bound]). A
relaxation of what the edge really requires, so the bounds are sound. All edges go into one
block-diagonal LP per objective (the blocks share no column, so one HiGHS solve optimises each
block), which keeps the pass fast for automata with thousands of edges.

The coffee robot's trip to person p has lo = p's window start, hi = its end, wait = the travel
time to p's office, and its `wait` register lies in [0, window end - travel]: the numbers that
let the MILP see windows and travel times in its LP relaxation (encode.py's step rows), prune
steps at which an edge can never be taken, and keep its big-M coefficients small.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.passes.ground import NOW, ActEdge, Automaton, RAnd, RLin
from tgolc.compiler.quiet import quiet_stdout

TIME = ("time",)


@dataclass(frozen=True)
class EdgeTimes:
    lo: float
    hi: float
    wait: float


def conjuncts(guard) -> list[RLin]:
    """The linear constraints every satisfying assignment of the guard meets."""
    if isinstance(guard, RLin):
        return [guard] if guard.op in ("<=", "<", "=") else []
    if isinstance(guard, RAnd):
        return [c for a in guard.args for c in conjuncts(a)]
    return []


def edge_bounds(aut: Automaton, start: float, bound: float, deadline: Deadline = NO_DEADLINE
                ) -> tuple[dict[int, EdgeTimes | None], dict[object, tuple[float, float]]]:
    """`edge_times` and `register_ranges` together, from one block LP over every edge (the encoders
    need both: one LP built and one infeasibility test instead of two)."""
    edges = [e for n in aut.nodes for e in (*n.eps, *n.acts)]
    acts = [i for i, e in enumerate(edges) if isinstance(e, ActEdge)]

    def both(blocks: _Blocks) -> list | None:
        times = _times(blocks, acts)
        ranges = _ranges(blocks, deadline) if times is not None else None
        return None if ranges is None else [(times.get(i), r) for i, r in enumerate(ranges)]

    found = _per_edge(edges, start, bound, both, deadline)
    times = {id(edges[i]): found[i][0] if found[i] else None for i in acts}
    hull: dict[object, tuple[float, float]] = {}
    for per_edge in found:
        for r, (lo, hi) in (per_edge[1] if per_edge else {}).items():
            old = hull.get(r, (lo, hi))
            hull[r] = (min(old[0], lo), max(old[1], hi))
    return times, hull


def edge_times(aut: Automaton, start: float, bound: float, deadline: Deadline = NO_DEADLINE) -> dict[int, EdgeTimes | None]:
    return edge_bounds(aut, start, bound, deadline)[0]


def register_ranges(aut: Automaton, start: float, bound: float,
                    deadline: Deadline = NO_DEADLINE) -> dict[object, tuple[float, float]]:
    return edge_bounds(aut, start, bound, deadline)[1]


def _times(blocks: _Blocks, acts: list[int]) -> dict[int, EdgeTimes] | None:
    """lo, hi and wait of the action edges (by block), or None if the LP is infeasible."""
    time = [blocks.col(i, TIME) for i in acts]
    now = [blocks.col(i, NOW) for i in acts]
    lo = blocks.optimise({c: 1.0 for c in time})
    if lo is None:
        return None
    hi = blocks.optimise({c: -1.0 for c in time})
    wait = blocks.optimise({**{c: 1.0 for c in time}, **{c: -1.0 for c in now}})
    return {i: EdgeTimes(float(lo[t]), float(hi[t]), float(wait[t] - wait[n])) for i, t, n in zip(acts, time, now)}


def _ranges(blocks: _Blocks, deadline: Deadline = NO_DEADLINE) -> list[dict] | None:
    """Each block's registers -> (least, greatest) value, or None if the LP is infeasible."""
    regs: list[list] = [[] for _ in blocks.edges]  # each block's registers, in column order (one pass)
    for (b, s) in blocks.cols:
        if not isinstance(s, tuple):
            regs[b].append(s)
    out: list[dict] = [{} for _ in blocks.edges]
    for j in range(max(map(len, regs), default=0)):
        deadline.check("bounding times")
        cols = {b: blocks.col(b, rs[j]) for b, rs in enumerate(regs) if j < len(rs)}
        low = blocks.optimise({c: 1.0 for c in cols.values()})
        if low is None:
            return None
        high = blocks.optimise({c: -1.0 for c in cols.values()})
        for b, c in cols.items():
            out[b][regs[b][j]] = (float(low[c]), float(high[c]))
    return out


def _per_edge(edges: list, start: float, bound: float, solve, deadline: Deadline = NO_DEADLINE) -> list:
    """solve(blocks) for all edges at once; edge by edge (None for infeasible ones) if some guard is
    infeasible on its own."""
    if not edges:
        return []
    deadline.check("bounding times")
    blocks = _Blocks(edges, start, bound)
    together = solve(blocks)
    if together is not None:
        return together
    bad = blocks.infeasible()
    blocks.drop(bad)
    found = solve(blocks) or [None] * len(edges)
    return [None if i in bad else found[i] for i in range(len(edges))]


class _Blocks:
    """The constraints of each edge over its own copy of the symbols, as one LP."""

    def __init__(self, edges: list, start: float, bound: float):
        self.edges = edges
        self.cols: dict[tuple[int, object], int] = {}
        self.start, self.bound = start, bound
        self.lower: list[float] = []
        self.upper: list[float] = []
        ub_rows, ub_rhs, eq_rows, eq_rhs = [], [], [], []
        self.ub_block: list[int] = []
        self.eq_block: list[int] = []
        self._solver = None  # (columns, highspy.Highs) once an objective is asked for
        self._rows_free = None  # after `drop`: which rows (those of A_ub, then A_eq) no longer constrain
        for i, e in enumerate(edges):
            self.col(i, NOW)
            for c in conjuncts(e.guard):
                row = {self.col(i, s): float(v) for s, v in c.lin.coeffs.items()}
                (eq_rows if c.op == "=" else ub_rows).append(row)
                (eq_rhs if c.op == "=" else ub_rhs).append(-float(c.lin.const))
                (self.eq_block if c.op == "=" else self.ub_block).append(i)
            defs = [*([(TIME, e.time), *e.outs] if isinstance(e, ActEdge) else []), *e.binds]  # time = e.time; register := value
            for target, value in defs:
                row = {self.col(i, s): -float(v) for s, v in value.coeffs.items()}
                row[self.col(i, target)] = row.get(self.col(i, target), 0.0) + 1.0
                eq_rows.append(row)
                eq_rhs.append(float(value.const))
                self.eq_block.append(i)
        n = len(self.lower)
        self.A_ub, self.b_ub = (_matrix(ub_rows, n), np.array(ub_rhs)) if ub_rows else (None, None)
        self.A_eq, self.b_eq = (_matrix(eq_rows, n), np.array(eq_rhs)) if eq_rows else (None, None)

    def col(self, i: int, sym) -> int:
        key = (i, sym)
        if key not in self.cols:
            self.cols[key] = len(self.lower)
            self.lower.append(self.start if sym in (NOW, TIME) else -self.bound)
            self.upper.append(self.bound)
        return self.cols[key]

    def infeasible(self) -> set[int]:
        """The blocks whose constraints cannot hold: one LP with an elastic slack per block."""
        n, nb = len(self.lower), len(self.edges)
        parts, rhs = [], []
        for A, b, rows, sign in ((self.A_ub, self.b_ub, self.ub_block, 1.0), (self.A_eq, self.b_eq, self.eq_block, 1.0),
                                 (self.A_eq, self.b_eq, self.eq_block, -1.0)):
            if A is None:
                continue
            slack = sp.csr_matrix((-np.ones(len(rows)), (np.arange(len(rows)), rows)), shape=(len(rows), nb))
            parts.append(sp.hstack([sign * A, slack]))
            rhs.append(sign * b)
        c = np.concatenate([np.zeros(n), np.ones(nb)])
        x = _lp(c, sp.vstack(parts).tocsr(), np.concatenate(rhs), None, None,
                np.concatenate([self.lower, np.zeros(nb)]), np.concatenate([self.upper, np.full(nb, np.inf)]))
        return {i for i in range(nb) if x[n + i] > 1e-7}


    def drop(self, bad: set[int]) -> None:
        """Free the rows of the blocks in `bad`: what is then optimised over them means nothing (their
        columns keep their bounds, so every objective stays bounded), the other blocks are unchanged."""
        self._rows_free = np.isin(np.concatenate([self.ub_block, self.eq_block]), sorted(bad))
        self._solver = None

    def optimise(self, objective: dict[int, float]) -> np.ndarray | None:
        """min objective x over the blocks' constraints: x, or None unless optimal. One HiGHS object
        holds the constraints for every objective asked of these blocks; a new objective changes only
        the costs, so HiGHS starts from the previous optimal basis."""
        c = np.zeros(len(self.lower))
        for col, v in objective.items():
            c[col] += v
        if self._solver is None or self._solver[0] != len(c):
            self._solver = (len(c), _highs(c, self.A_ub, self.b_ub, self.A_eq, self.b_eq,
                                           np.array(self.lower), np.array(self.upper), self._rows_free))
        else:
            self._solver[1].changeColsCost(len(c), np.arange(len(c), dtype=np.int32), c)
        return _run(self._solver[1])


def _matrix(rows, ncols):
    data, ri, ci = [], [], []
    for r, row in enumerate(rows):
        for c, v in row.items():
            ri.append(r)
            ci.append(c)
            data.append(v)
    return sp.csr_matrix((data, (ri, ci)), shape=(len(rows), ncols))


def _lp(c, A_ub, b_ub, A_eq, b_eq, lower, upper) -> np.ndarray | None:
    """min c x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lower <= x <= upper, with HiGHS; None unless optimal."""
    return _run(_highs(c, A_ub, b_ub, A_eq, b_eq, lower, upper))


def _highs(c, A_ub, b_ub, A_eq, b_eq, lower, upper, rows_free=None):
    """A HiGHS object holding the LP min c x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lower <= x <= upper
    (the rows marked in `rows_free`, if given, left free)."""
    import highspy
    blocks = [(A, np.full(A.shape[0], -np.inf), b) for A, b in ((A_ub, b_ub),) if A is not None]
    blocks += [(A, b, b) for A, b in ((A_eq, b_eq),) if A is not None]
    A = sp.vstack([a for a, _, _ in blocks]).tocsc() if blocks else sp.csc_matrix((0, len(c)))
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = len(c), A.shape[0]
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = c, lower, upper
    lp.row_lower_ = np.concatenate([lo for _, lo, _ in blocks]) if blocks else np.zeros(0)
    lp.row_upper_ = np.concatenate([hi for _, _, hi in blocks]) if blocks else np.zeros(0)
    if rows_free is not None and blocks:
        lp.row_lower_ = np.where(rows_free, -np.inf, lp.row_lower_)
        lp.row_upper_ = np.where(rows_free, np.inf, lp.row_upper_)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    with quiet_stdout():
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.passModel(lp)
    return h


def _run(h) -> np.ndarray | None:
    """Solve: the optimal x, or None unless optimal."""
    import highspy
    with quiet_stdout():
        h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    return np.array(h.getSolution().col_value)
