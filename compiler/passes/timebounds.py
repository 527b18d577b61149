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

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from tgolc.compiler.backends.milp.rows import Rows
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.passes.chains import Local
from tgolc.compiler.quiet import quiet_stdout
from tgolc.compiler.semantics.automaton import (
    NOW,
    TIME,
    ActEdge,
    Automaton,
    FluentSymbol,
    RAnd,
    RLin,
    is_register,
    substitute_values,
)
from tgolc.compiler.semantics.linear import Lin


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

    found = _per_edge(edges, start, bound, lambda blocks: _bounds(blocks, acts, deadline), deadline)
    times = {edges[i].eid: found[i][0] if found[i] else None for i in acts}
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


def _bounds(blocks: _Blocks, acts: list[int], deadline: Deadline = NO_DEADLINE, read_tied: bool = True) -> list | None:
    """Per block: its EdgeTimes (action edges; None for the others) and its registers -> (least,
    greatest) value; None if the LP is infeasible. A register that the block's equations make an affine
    function a time + c of its action's time (the chain's copy t' of `serve(c, t)` and the register t
    it leaves: `time = t'`, `t = t'`) ranges over the image of [lo, hi] of that time: read off the
    times, not optimised (two LPs fewer per such register), unless not `read_tied`.

    The objectives that minimise come first, then those that maximise: each starts from the previous
    one's optimal basis, and an objective close to the last needs few pivots (TSPTW n40: lo cold 2,741
    pivots, then wait 658, the register w's least 0, its greatest 4,393, hi 535; 14,700 in all when
    minimising and maximising alternated)."""
    time = [blocks.col(i, TIME) for i in acts]
    now = [blocks.col(i, NOW) for i in acts]
    regs: list[list] = [[] for _ in blocks.edges]  # each block's registers to optimise, in column order
    tied: list[dict] = [{} for _ in blocks.edges]
    is_act = set(acts)
    for (b, s) in blocks.cols:
        if is_register(s):
            affine = blocks.affine[b].get(s) if read_tied and b in is_act else None
            if affine is None:
                regs[b].append(s)
            else:
                tied[b][s] = affine
    columns = [{b: blocks.col(b, rs[j]) for b, rs in enumerate(regs) if j < len(rs)}
               for j in range(max(map(len, regs), default=0))]
    lo = blocks.optimise({c: 1.0 for c in time})
    if lo is None:
        return None
    wait = blocks.optimise({**{c: 1.0 for c in time}, **{c: -1.0 for c in now}})
    lows = [_checked(deadline, blocks, {c: 1.0 for c in cols.values()}) for cols in columns]
    highs = [_checked(deadline, blocks, {c: -1.0 for c in cols.values()}) for cols in columns]
    hi = blocks.optimise({c: -1.0 for c in time})
    if wait is None or hi is None or any(x is None for x in (*lows, *highs)):
        raise _LPFailed("a bounding LP of feasible blocks has no optimal answer")  # feasible, in the box: HiGHS' trouble
    times = {i: EdgeTimes(float(lo[t]), float(hi[t]), float(wait[t] - wait[n])) for i, t, n in zip(acts, time, now)}
    out: list[dict] = [{} for _ in blocks.edges]
    for b, found in enumerate(tied):
        for s, (a, c) in found.items():
            fa, fc, t = _float(a), _float(c), times[b]
            ends = (fa * t.lo + fc, fa * t.hi + fc)
            out[b][s] = (min(ends), max(ends))
    for j, (cols, low, high) in enumerate(zip(columns, lows, highs)):
        for b, c in cols.items():
            out[b][regs[b][j]] = (float(low[c]), float(high[c]))
    return [(times.get(i), r) for i, r in enumerate(out)]


def _checked(deadline: Deadline, blocks: _Blocks, objective: dict[int, float]) -> np.ndarray | None:
    deadline.check("bounding times")
    return blocks.optimise(objective)


def _per_edge(edges: list, start: float, bound: float, solve, deadline: Deadline = NO_DEADLINE) -> list:
    """solve(blocks) for all edges at once; edge by edge (None for infeasible ones) if some guard is
    infeasible on its own."""
    if not edges:
        return []
    deadline.check("bounding times")
    blocks = _Blocks(edges, start, bound, deadline)
    proven = blocks.plainly_infeasible()  # dropped before the first LP: then usually no elastic LP is needed
    bad = set(proven)
    try:
        if bad:
            blocks.drop(bad)
        found = solve(blocks)
        if found is None:
            bad |= blocks.infeasible()
            blocks.drop(bad)
            found = solve(blocks)
    except _LPFailed:  # HiGHS gave no answer (numerical trouble): nothing is known but what propagation proved
        return [None if i in proven else _unbounded(e, start, bound) for i, e in enumerate(edges)]
    if found is None:  # the feasible blocks did not solve together: no bounds for them, but none dropped
        return [None if i in bad else _unbounded(e, start, bound) for i, e in enumerate(edges)]
    return [None if i in bad else found[i] for i in range(len(edges))]


def _unbounded(e, start: float, bound: float) -> tuple[EdgeTimes | None, dict]:
    """What an edge's bounds are when no LP gave them: its time anywhere in [start, bound], no wait
    known, its registers in the whole box (the encoders' default for a register without a range)."""
    return (EdgeTimes(start, bound, 0.0) if isinstance(e, ActEdge) else None), {}


class _LPFailed(Exception):
    """A bounding LP ended neither optimal nor infeasible (HiGHS' numerical trouble, a limit): an
    edge must not be taken for infeasible on such an answer."""


class _Blocks:
    """The constraints of each edge over its own copy of the symbols, as one LP."""

    def __init__(self, edges: list, start: float, bound: float, deadline: Deadline = NO_DEADLINE):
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
        self.affine: list[dict] = []  # per block: its symbols tied to its time (_tied_to_time)
        for i, e in enumerate(edges):
            if i % 64 == 0:
                deadline.check("bounding times")
            here = {NOW: self._new_col(i, NOW)}  # this block's symbol -> column, in the order _block_rows meets them
            guard, defs = _block_parts(e)
            self.affine.append(_tied_to_time(e, guard))
            for c in guard:  # `_block_rows` in floats: -float(x) is float(-x) exactly, so no Fraction is negated
                row = {}
                for s, v in c.lin.coeffs.items():
                    col = here.get(s)
                    if col is None:
                        col = here[s] = self._new_col(i, s)
                    row[col] = v.numerator / v.denominator
                const = c.lin.const
                rhs = -(const.numerator / const.denominator) if const else 0.0
                if c.op == "=":
                    eq_rows.append(row)
                    eq_rhs.append(rhs)
                    self.eq_block.append(i)
                else:
                    ub_rows.append(row)
                    ub_rhs.append(rhs)
                    self.ub_block.append(i)
            for target, value in defs:  # target - value = value's constant
                row = {}
                for s, v in value.coeffs.items():
                    col = here.get(s)
                    if col is None:
                        col = here[s] = self._new_col(i, s)
                    row[col] = -(v.numerator / v.denominator)
                col = here.get(target)
                if col is None:
                    col = here[target] = self._new_col(i, target)
                own = value.coeffs.get(target)
                row[col] = 1.0 if own is None else _float(1 - own)
                eq_rows.append(row)
                eq_rhs.append(_float(value.const))
                self.eq_block.append(i)
        n = len(self.lower)
        self.A_ub, self.b_ub = (_matrix(ub_rows, n), np.array(ub_rhs)) if ub_rows else (None, None)
        self.A_eq, self.b_eq = (_matrix(eq_rows, n), np.array(eq_rhs)) if eq_rows else (None, None)

    def col(self, i: int, sym) -> int:
        c = self.cols.get((i, sym))
        return self._new_col(i, sym) if c is None else c

    def _new_col(self, i: int, sym) -> int:
        """A column for block i's symbol `sym`, which has none yet."""
        c = self.cols[(i, sym)] = len(self.lower)
        self.lower.append(self.start if sym is NOW or sym is TIME else -self.bound)  # one object each
        self.upper.append(self.bound)
        return c

    def plainly_infeasible(self) -> set[int]:
        """Blocks that bound propagation shows infeasible inside the box (TSPTW's trips that cannot reach
        a window before it closes): found over all rows at once in floats, each then proven by the same
        propagation in exact numbers (`_propagate_box`); a block not proven is left to the LPs."""
        parts = [(A, b, blk) for A, b, blk in ((self.A_ub, self.b_ub, self.ub_block), (self.A_eq, self.b_eq, self.eq_block),
                                               (None if self.A_eq is None else self.A_eq.scaled(-1.0),
                                                None if self.b_eq is None else -self.b_eq, self.eq_block)) if A is not None]
        if not parts:
            return set()
        A = Rows.stack([a for a, _, _ in parts], len(self.lower))
        b = np.concatenate([b for _, b, _ in parts])
        block = np.concatenate([np.asarray(blk, dtype=np.int64) for _, _, blk in parts])
        row = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
        col, c = np.asarray(A.indices), A.data
        lower, upper = np.array(self.lower), np.array(self.upper)
        positive = c > 0
        for _ in range(PROPAGATION_ROUNDS):  # Jacobi rounds: never tighter than _propagate_box's, row after row
            least = np.where(positive, c * lower[col], c * upper[col])
            rest = b[row] - (np.bincount(row, least, A.shape[0])[row] - least)  # c x_j <= rest
            with np.errstate(divide="ignore", invalid="ignore"):
                limit = np.where(c != 0, rest / np.where(c != 0, c, 1.0), np.nan)
            np.minimum.at(upper, col[positive], limit[positive])
            negative = c < 0
            np.maximum.at(lower, col[negative], limit[negative])
        least = np.where(positive, c * lower[col], c * upper[col])
        scale = 1.0 + np.abs(b) + np.bincount(row, np.abs(least), A.shape[0])
        violated = np.bincount(row, least, A.shape[0]) - b > _SURELY * scale
        crossed = lower - upper > _SURELY * (1.0 + np.abs(lower) + np.abs(upper))
        owner = np.full(len(self.lower), -1, dtype=np.int64)
        owner[[c for (_, _), c in self.cols.items()]] = [i for (i, _) in self.cols]
        candidates = set(block[violated].tolist()) | set(owner[crossed].tolist())
        exact_box = (Fraction(self.start), Fraction(self.bound))
        return {i for i in sorted(candidates) if self._proven_infeasible(i, exact_box)}

    def _proven_infeasible(self, i: int, box: tuple[Fraction, Fraction]) -> bool:
        """`_propagate_box` over block i's exact rows, in its own columns."""
        start, bound = box
        rows = _block_rows(self.edges[i])
        syms = list(dict.fromkeys([NOW, *(s for coeffs, _, _ in rows for s in coeffs)]))
        at = {s: j for j, s in enumerate(syms)}
        lower = [start if s in (NOW, TIME) else -bound for s in syms]
        return _propagate_box([({at[s]: v for s, v in coeffs.items()}, rhs, eq) for coeffs, rhs, eq in rows],
                              lower, [bound] * len(syms))

    def infeasible(self) -> set[int]:
        """The blocks whose constraints cannot hold: one LP with an elastic slack per block."""
        n, nb = len(self.lower), len(self.edges)
        parts, rhs = [], []
        for A, b, rows, sign in ((self.A_ub, self.b_ub, self.ub_block, 1.0), (self.A_eq, self.b_eq, self.eq_block, 1.0),
                                 (self.A_eq, self.b_eq, self.eq_block, -1.0)):
            if A is None:
                continue
            parts.append(A.scaled(sign).with_entry_per_row(n + np.asarray(rows), -1.0, n + nb))  # row - slack(block)
            rhs.append(sign * b)
        c = np.concatenate([np.zeros(n), np.ones(nb)])
        x = _lp(c, Rows.stack(parts, n + nb), np.concatenate(rhs), None, None,
                np.concatenate([self.lower, np.zeros(nb)]), np.concatenate([self.upper, np.full(nb, np.inf)]))
        if x is None:  # the elastic LP is always feasible and bounded below: no answer is HiGHS' trouble
            raise _LPFailed("the elastic block LP has no optimal answer")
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


def _block_parts(e) -> tuple[list[RLin], list[tuple[object, Lin]]]:
    """What an edge's block constrains: the conjunctive linear parts of its guard, and the definitions
    target = value: `time = e.time`, the chain's outs and its register bindings."""
    defs = [*([(TIME, e.time), *e.outs] if isinstance(e, ActEdge) else []), *e.binds]
    return conjuncts(e.guard), defs


def _block_rows(e) -> list[tuple[dict, Fraction, bool]]:
    """An edge's block as exact rows (symbol -> coefficient, right-hand side, whether an equation):
    `coeffs . x <= rhs` or `= rhs`. The conjunctive linear parts of its guard, then `time = e.time`,
    the chain's outs and its register bindings (a coefficient that cancels stays, as 0). `_Blocks`
    writes the same rows in floats."""
    guard, defs = _block_parts(e)
    rows = [(dict(c.lin.coeffs), -c.lin.const, c.op == "=") for c in guard]
    for target, value in defs:
        coeffs = dict((-value).coeffs)  # Lin's negation: whole numbers from a table, not new Fractions
        coeffs[target] = coeffs.get(target, 0) + 1
        rows.append((coeffs, value.const, True))
    return rows


PROPAGATION_ROUNDS = 3  # of `_propagate_box`: TSPTW's windows need two (w >= 0, then now + w + c <= 0)
_SURELY = 1e-6  # a violation the float propagation must show before the exact one is asked


def _propagate_box(rows, lower: list, upper: list, rounds: int = PROPAGATION_ROUNDS) -> bool:
    """Whether the rows (column -> coefficient, rhs, equation) cannot hold inside the box lower <= x <=
    upper, shown by bound propagation in the numbers given (Fractions: a proof): each round tightens
    every column's bounds by every row (c x_j <= rhs - the least the row's other terms can be), then a
    row whose least value passes its rhs, or a column whose bounds cross, shows there is no solution."""
    lower, upper = list(lower), list(upper)
    sides = [(coeffs, rhs) for coeffs, rhs, eq in rows]
    sides += [({j: -c for j, c in coeffs.items()}, -rhs) for coeffs, rhs, eq in rows if eq]

    def least(coeffs) -> object:
        return sum(c * (lower[j] if c > 0 else upper[j]) for j, c in coeffs.items())

    for _ in range(rounds):
        for coeffs, rhs in sides:
            total = least(coeffs)
            for j, c in coeffs.items():
                if c > 0:
                    upper[j] = min(upper[j], (rhs - (total - c * lower[j])) / c)
                elif c < 0:
                    lower[j] = max(lower[j], (rhs - (total - c * upper[j])) / c)
            if any(lower[j] > upper[j] for j in coeffs):
                return True
    return any(least(coeffs) > rhs for coeffs, rhs in sides)


def _float(x) -> float:
    """float(x) of a Fraction or int: the same correctly rounded quotient, without numbers.Rational's
    generic __float__ (the block LPs convert tens of thousands)."""
    return x.numerator / x.denominator


def _tied_to_time(e, guard: list[RLin] | None = None) -> dict:
    """The symbols that the edge's equations of two unknowns make affine functions of its time:
    symbol -> (a, c) with symbol = a time + c in every solution of the block (exact numbers). `guard`:
    the guard's conjuncts, if the caller has them already."""
    if not isinstance(e, ActEdge):
        return {}
    pairs = []  # equations p x + q y = r of the block (the LP's rows): as _Blocks writes them
    for target, value in ((TIME, e.time), *e.outs, *e.binds):
        if len(value.coeffs) == 1:
            (y, q), = value.coeffs.items()
            if y != target:
                pairs.append((target, _ONE, y, -q, value.const))
    for c in conjuncts(e.guard) if guard is None else guard:
        if c.op == "=" and len(c.lin.coeffs) == 2:
            (x, p), (y, q) = c.lin.coeffs.items()
            pairs.append((x, p, y, q, -c.lin.const))
    tied: dict = {TIME: (_ONE, _ZERO)}
    while pairs:  # rounds over the equations not yet used, in order, until a round ties nothing new
        left = []
        for pair in pairs:
            x, p, y, q, r = pair
            if x in tied:  # p x + q y = r, x = a time + c
                if y not in tied:
                    tied[y] = _other_unknown(p, q, r, *tied[x])
            elif y in tied:
                tied[x] = _other_unknown(q, p, r, *tied[y])
            else:
                left.append(pair)
        if len(left) == len(pairs):
            break
        pairs = left
    del tied[TIME]
    return tied


_ONE = Fraction(1)
_ZERO = Fraction(0)


def _other_unknown(pu: Fraction, pv: Fraction, r: Fraction, a: Fraction, c: Fraction) -> tuple[Fraction, Fraction]:
    """v = a' time + c' from pu u + pv v = r and u = a time + c: (-pu a / pv, (r - pu c) / pv), with
    no division when the coefficients are +-1 (the chains' copies: `t' = now + w + d`, `t = t'`)."""
    if pu in (1, -1) and pv in (1, -1):
        same = (pu == pv)  # v = -u + r / pv, else v = u + r / pv (1 / pv = pv)
        shift = r if pv == 1 or not r else -r  # r / pv, without Fraction arithmetic for the common 0 and 1
        if not c:
            return (-a if same else a), shift
        return (-a if same else a), (shift - c if same else shift + c)
    return -pu * a / pv, (r - pu * c) / pv


def _matrix(rows, ncols) -> Rows:
    return Rows.of_dicts(rows, ncols)


def _lp(c, A_ub, b_ub, A_eq, b_eq, lower, upper) -> np.ndarray | None:
    """min c x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lower <= x <= upper, with HiGHS; None unless optimal."""
    return _run(_highs(c, A_ub, b_ub, A_eq, b_eq, lower, upper))


def _highs(c, A_ub, b_ub, A_eq, b_eq, lower, upper, rows_free=None):
    """A HiGHS object holding the LP min c x  s.t.  A_ub x <= b_ub, A_eq x = b_eq, lower <= x <= upper
    (the rows marked in `rows_free`, if given, left free)."""
    import highspy
    blocks = [(A, np.full(A.shape[0], -np.inf), b) for A, b in ((A_ub, b_ub),) if A is not None]
    blocks += [(A, b, b) for A, b in ((A_eq, b_eq),) if A is not None]
    A = Rows.stack([a for a, _, _ in blocks], len(c))
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = len(c), A.shape[0]
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = c, lower, upper
    lp.row_lower_ = np.concatenate([lo for _, lo, _ in blocks]) if blocks else np.zeros(0)
    lp.row_upper_ = np.concatenate([hi for _, _, hi in blocks]) if blocks else np.zeros(0)
    if rows_free is not None and blocks:
        lp.row_lower_ = np.where(rows_free, -np.inf, lp.row_lower_)
        lp.row_upper_ = np.where(rows_free, np.inf, lp.row_upper_)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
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


# ---------------------------------------------------------------------------------------------
# The model's time bound T, and whether it is a proof
#
# Big-M rows need every time, register and numeric fluent inside [-T, T]. `optimal` and
# `infeasible` are proofs only if the box loses nothing: every set of executions that share one
# path (control edges, disjuncts) and is nonempty must have a point inside it, and an optimal one
# when its objective is bounded. Two arguments give such a T (`time_bound`):
#
# * Difference form. If every linear constraint of the automaton (guards, time equations,
#   register bindings, numeric effects) relates at most two unknowns as x - y <= c (after scaling;
#   one unknown: x <= c), then the executions of one path form a difference polyhedron over
#   N = (steps + 1)(1 + registers + numeric fluents) unknowns, anchored at the start time. If it
#   is nonempty, the shortest-path solution lies within N C of 0 (C the largest |c|, |start|
#   included); so does a point of every face, in particular of the optimal one; and its recession
#   cone is spanned by 0/+-1 vectors. A slack register (one that occurs on one edge only, with
#   coefficient +-1 in its time) is eliminated first: TSPTW's `visit(..., now + dist + w)`.
# * Determined times. If every action time is a * now + c, the times are bounded by propagating
#   [start, hi] over the steps (2 * now + 1 doubles per step: 1, 3, 7, ..., 127); with `now` and
#   `time` inside that interval, the other constraints must be in difference form, as above.
#
# * Subdeterminants. Otherwise (rows over three unknowns: `fuel' = fuel - d` with d a numeric
#   argument bound by a pi, `time = now + q`), substitute the unknowns the start fixes (its time,
#   the initial values: F of them) and scale every row to integers. A nonempty polyhedron
#   {x : A x <= b} has a point in each minimal face (so in the optimal face, when the objective is
#   bounded) whose coordinates are ratios det(A'_i) / det(A') of square submatrices of A with at most
#   N - F rows, A'_i with column i replaced by b; det(A') is a nonzero integer. Expanding det(A'_i)
#   along its b column and bounding each minor by Hadamard's inequality, |det(A'_i)| <= n B R^(n-1),
#   n = N - F, B the largest |b| (the fixed values moved into it) and R the largest Euclidean norm of
#   a row of A. So reach = n B R^(n-1), proven while it stays below MAX_PROVEN_BOUND. The recession
#   cone's extreme rays have integer components of size at most R^(n-1) (`TimeBound.ray`): an
#   unbounded objective needs a box that many times wider (`box`). No margin is proven for strict
#   rows (the closure model decides, as for any margin not proven).
#
# Otherwise T is the old rule of thumb |start| + 2 (steps + 2) max|c|, *assumed*: the compiler
# then never calls an answer optimal or infeasible (compiler/pipeline.py, _assumed_bound).
MAX_PROVEN_BOUND = 1e12  # beyond this the solvers' floating point cannot tell the rows apart


@dataclass(frozen=True)
class TimeBound:
    reach: float  # some execution of every path (an optimal one, if any) lies within [-reach, reach]
    proven: bool  # False: `reach` is the rule of thumb, not a proof
    why: str = ""  # when not proven: what defeats both arguments
    # strict inequalities may be encoded with any margin up to this one and lose no execution: in
    # difference form with constants of common denominator D, a strict system is feasible iff every
    # cycle through a strict row has weight >= 1/D, so a margin of 1/(D (N + 1)) keeps it feasible
    margin: float = 0.0
    ray: float = 1.0  # the largest component of an extreme ray of a path's recession cone, its others integers

    def box(self, objective_weight: float = 0.0) -> float:
        """T for an objective with sum |c| * denominator `objective_weight` (0: one bounded below by
        the start, like the makespan): large enough that, if the objective is unbounded, the MILP's
        optimum lies on an unbounded path (its value beats reach |c| + |c0|, which no bounded path
        exceeds, by at least the ray's gain 1/D for each step of at most `ray` along every axis)."""
        return self.reach * (2.0 + 2.0 * objective_weight * self.ray)


def time_bound(aut: Automaton, steps: int, deadline: Deadline = NO_DEADLINE) -> TimeBound:
    """T for executions of at most `steps` steps (one per action edge taken). `deadline`: checked per
    control state while the rows are gathered (about 1 s on a 60-customer tour)."""
    start = aut.model.start
    scale = max([Fraction(1)] + list(aut.constants))
    rule_of_thumb = float(abs(start) + (steps + 2) * scale * 2)
    found = list(_linear_rows(aut, deadline=deadline))
    registers = {s for lin, _ in found for s in lin.coeffs if is_register(s)}
    rows = [(lin, op) for lin, op in found if op != "value"]
    bad = _first_non_difference(rows, {})
    pairs: dict = {}
    if bad is not None:  # registers w of pairs become their sums w + t (one for one)
        pairs, found = _register_sums(aut, found)
        rows = [(lin, op) for lin, op in found if op != "value"]
        bad = _first_non_difference(rows, {})
    values = [lin for lin, op in found if op == "value"]
    fluents = {(f, k) for n in aut.nodes for e in n.acts for f, k, _ in (e.effects or aut.effects[e.action]).numeric}
    unknowns = (steps + 1) * (1 + len(registers) + len(fluents))
    base = max(Fraction(1), abs(start), scale)
    # a substituted register is a combination of the others: within spread * reach + its constant; a
    # paired register is its sum minus its partner, so within twice the reach, and so are the values
    spread = max([1] + [sum(map(abs, v.coeffs.values())) for v in values]) * (2 if pairs else 1)
    offset = max([Fraction(0)] + [abs(v.const) for v in values])
    if bad is None:
        found = _bounded(unknowns * _largest(rows, {}, base) * spread + offset, rule_of_thumb)
        return TimeBound(found.reach, found.proven, found.why, _margin(rows, start, unknowns))
    if all(set(e.time.coeffs) <= {NOW} for n in aut.nodes for e in n.acts):
        hi = _propagate(aut, steps, float(start))
        if hi is None:
            return TimeBound(rule_of_thumb, False, f"action times grow past {MAX_PROVEN_BOUND:g} within {steps} steps")
        size = max(abs(Fraction(hi)), abs(start))
        fixed = {NOW: size, TIME: size}
        if _first_non_difference(rows, fixed) is None:
            found = _bounded(max(size, unknowns * _largest(rows, fixed, base) * spread + offset), rule_of_thumb)
            # whole times (start, a and c whole) leave a difference system with the rows' denominators
            whole = start.denominator == 1 and all(x.denominator == 1 for n in aut.nodes for e in n.acts
                                                   for x in (e.time.const, *e.time.coeffs.values()))
            return TimeBound(found.reach, found.proven, found.why, _margin(rows, start, unknowns) if whole else 0.0)
    general = _subdeterminant_bound(rows, aut, unknowns, spread, offset)
    if general is not None:
        return general
    lin, where = bad
    return TimeBound(rule_of_thumb, False, f"the constraint `{_shown_lin(lin, aut)} {where}` relates its unknowns "
                                           "with coefficients other than +-1 (the model's time bound is then assumed)")


def _subdeterminant_bound(rows, aut: Automaton, unknowns: int, spread, offset) -> TimeBound | None:
    """The bound of the subdeterminant argument (see above), or None when it passes MAX_PROVEN_BOUND."""
    fluents = {(f, k) for n in aut.nodes for e in n.acts for f, k, _ in (e.effects or aut.effects[e.action]).numeric}
    fixed = [Fraction(aut.model.start)]  # the start time and the initial values: constants, substituted
    for f, k in fluents:
        fl = aut.model.fluents[f]
        fixed.append(Fraction(fl.initial.get(k, fl.default)))
    scale_fixed = math.lcm(*[c.denominator for c in fixed])
    largest_fixed = max(abs(c) for c in fixed)
    free = max(1, unknowns - len(fixed))
    squares, largest = [Fraction(2)], Fraction(largest_fixed * scale_fixed)  # x - y <= 0 (times in order, ...)
    for lin, _ in rows:
        scale = math.lcm(lin.const.denominator, *[c.denominator for c in lin.coeffs.values()]) * scale_fixed
        squares.append(sum((c * scale) ** 2 for c in lin.coeffs.values()))
        largest = max(largest, abs(lin.const * scale) + sum(abs(c * scale) for c in lin.coeffs.values()) * largest_fixed)
    norm = max(1.0, math.sqrt(float(max(squares))))
    log_ray = (free - 1) * math.log10(norm)
    log_reach = log_ray + math.log10(free) + math.log10(max(1.0, float(largest)))
    if log_reach > math.log10(MAX_PROVEN_BOUND):
        return None
    reach = max(10 ** log_reach, float(largest_fixed)) * float(spread) + float(offset)
    if reach > MAX_PROVEN_BOUND:
        return None
    return TimeBound(reach, True, margin=0.0, ray=10 ** log_ray)


def _margin(rows, start: Fraction, unknowns: int) -> float:
    """1 / (D (N + 1)), D the common denominator of the rows' numbers (TimeBound.margin)."""
    denominators = {lin.const.denominator for lin, _ in rows}
    denominators.update(c.denominator for lin, _ in rows for c in lin.coeffs.values())
    denominator = math.lcm(start.denominator, *denominators)
    return 1.0 / (denominator * (unknowns + 1))


def _bounded(reach, rule_of_thumb: float) -> TimeBound:
    reach = float(reach)
    if reach > MAX_PROVEN_BOUND:
        return TimeBound(rule_of_thumb, False, f"the proven bound {reach:.3g} is past what the solvers can represent")
    return TimeBound(reach, True)


def _linear_rows(aut: Automaton, pairs: dict | None = None, deadline: Deadline = NO_DEADLINE):
    """Every linear constraint of the automaton as (lin, 'op 0'): a chain's own register copies and the
    slack registers substituted by their values (exact: each is a function of the others), `now` replaced
    by the start where no action can have happened yet, and the registers of `pairs` (`_register_sums`)
    written through their sums where their partner is in scope. Also the substituted values (their sizes
    widen the bound)."""
    facts = _EdgeFacts()
    slack = _slack_registers(aut, facts)
    first = _before_any_action(aut)
    start = {NOW: Lin.num(aut.model.start)}
    values: list[Lin] = []
    for n in aut.nodes:
        deadline.check("bounding times")
        for e in (*n.eps, *n.acts):
            if isinstance(e, ActEdge):
                found = _eliminated(aut, e, slack[e.eid], values, facts)
            else:
                found = _slack_variants(aut, _edge_rows(aut, e, facts=facts), e, slack, values, facts)
            if pairs:
                summed = _sums_at(aut, e, pairs)
                found = [(substitute_values(lin, summed), op) for lin, op in found]
            if n.index in first:
                found = [(substitute_values(lin, start), op) for lin, op in found]
            yield from found
    yield from ((v, "value") for v in values)


# ---------------------------------------------------------------------------------------------
# Register sums: a unimodular change of unknowns that puts rows like `t + w <= c` in difference form
#
# A concurrent program keeps the registers of one branch across the other branch's steps, so a chain
# no longer ends at the action that makes a register a slack (coffee's `t + wait`, bound to `now` and
# picked by a pi, then tested against a window one step and taken as pickupCoffee's time a step or
# more later). Such rows `t + w <= c` relate two unknowns with the same sign. With `u = t + w` at every
# boundary where both are in scope (and `u = w` where only w is), `w` becomes `u - t`: the map is
# linear with integer inverse, one-to-one on each path's executions, so it maps their polyhedron,
# its faces and its optimal face onto those of the rows written in `u`. If those are in difference
# form, the argument above gives a point within N C of 0 in the new unknowns, hence within 2 N C in
# the old (|w| <= |u| + |t|). The map must also keep the carried values in difference form: where w is
# carried (its column persists from one boundary to the next, or one boundary reads it on several
# edges), `u` is carried too, which needs t carried with it, or out of scope at both ends
# (`_pairable`). Where w gets a fresh value, u does: nothing links them.
@dataclass(frozen=True)
class RegisterSum:
    """The unknown `w + t` that stands for register w (in the time bound's proof only)."""

    w: object
    t: object

    def __repr__(self) -> str:
        return f"({self.w!r} + {self.t!r})"


MAX_SUM_TRIALS = 16  # pairs `_register_sums` tries (each re-reads the automaton's rows)


def _register_sums(aut: Automaton, found: list) -> tuple[dict, list]:
    """Pairs w -> RegisterSum(w, t) that turn rows `t + w <= c` into difference form, chosen one at a
    time while each removes rows outside it (at most MAX_SUM_TRIALS tried; {} if none is needed or
    helps), and `found` (the `_linear_rows`) written with them."""
    facts = _EdgeFacts()
    pairs: dict = {}
    bad = _non_difference([(lin, op) for lin, op in found if op != "value"])
    trials = 0
    while bad:
        used = set(pairs) | {p.t for p in pairs.values()}
        best = None
        for w, t in _sum_candidates(bad):
            if w in used or t in used or trials >= MAX_SUM_TRIALS or not _pairable(aut, w, t, facts):
                continue
            trials += 1
            trial = {**pairs, w: RegisterSum(w, t)}
            rows = list(_linear_rows(aut, trial))
            left = _non_difference([(lin, op) for lin, op in rows if op != "value"])
            if len(left) < len(bad) and (best is None or len(left) < len(best[1])):
                best = (trial, left, rows)
        if best is None:
            break
        pairs, bad, found = best
    return pairs, found


def _non_difference(rows) -> list:
    return [(lin, op) for lin, op in rows if _first_non_difference([(lin, op)], {}) is not None]


def _sum_candidates(bad) -> list[tuple]:
    """(w, t) for rows whose two registers have one coefficient (`a t + a w + ...`), both ways round."""
    out = []
    for lin, _ in bad:
        regs = [(s, c) for s, c in lin.coeffs.items() if is_register(s) and not isinstance(s, RegisterSum)]
        for (a, ca), (b, cb) in ((x, y) for i, x in enumerate(regs) for y in regs[i + 1:]):
            if ca == cb:
                for pair in ((a, b), (b, a)):
                    if pair not in out:
                        out.append(pair)
    return sorted(out, key=repr)


def _pairable(aut: Automaton, w, t, facts: _EdgeFacts) -> bool:
    """Whether u = w + t (w where t is out of scope) is carried wherever w is: along an action-free edge
    (one boundary, one column) that has w in scope at both ends, t is in scope at both or at neither; an
    action edge into a state with w in scope either gives w a fresh value (a pi at the chain's end) or
    carries it from a state with w in scope, t then carried alike (in scope at both ends, not given a
    value by the chain) or out of scope at both."""
    for n in aut.nodes:
        src = set(n.registers)
        for e in n.eps:
            dst = set(aut.nodes[e.dst].registers)
            if w in src and w in dst and (t in src) != (t in dst):
                return False
        for e in n.acts:
            dst = set(aut.nodes[e.dst].registers)
            if w not in dst:
                continue
            outs = dict(e.outs)
            if w in outs:
                if w not in facts.fresh_outs(e):
                    return False
                continue
            if w not in src or (t in src) != (t in dst) or (t in dst and t in outs):
                return False
    return True


def _sums_at(aut: Automaton, e, pairs: dict) -> dict:
    """The substitution w -> u - t (or w -> u) for the rows of edge e: an action edge's rows read the
    state where it starts; an action-free edge's the end that has w in scope (both agree: `_pairable`)."""
    src, dst = set(aut.nodes[e.src].registers), set(aut.nodes[e.dst].registers)
    out = {}
    for w, u in pairs.items():
        scope = src if isinstance(e, ActEdge) or w in src else dst
        out[w] = Lin.var(u) - Lin.var(u.t) if u.t in scope else Lin.var(u)
    return out


def _slack_variants(aut: Automaton, rows, e, slack: dict, values: list, facts: _EdgeFacts):
    """An action-free edge's rows; one that reads a slack register once for every action that can end the
    step with it as its slack, with its value there (and as it is, if some way on does not define it)."""
    following, can_end = _next_actions(aut, e.dst)
    rebound = _rebound_after(aut, e.dst)
    for lin, op in rows:
        mentioned = set(lin.coeffs) - rebound
        uses = [(a, _slack_values(a, slack[a.eid] & mentioned, facts)) for a in following]
        if not any(known for _, known in uses):
            yield lin, op
            continue
        for _, known in uses:
            if known:
                values.extend(known.values())
                yield substitute_values(lin, known), op
        if can_end or any(not known for _, known in uses):
            yield lin, op


def _rebound_after(aut: Automaton, node: int) -> set:
    """Registers given a value on an action-free edge reachable from `node` without an action."""
    seen, stack, out = {node}, [node], set()
    while stack:
        for e in aut.nodes[stack.pop()].eps:
            out |= set(e.fresh) | {r for r, _ in e.binds}
            if e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return out


def _edge_rows(aut: Automaton, e, outs: bool = True, facts: _EdgeFacts | None = None, own: dict | None = None,
               definition: bool = True) -> list:
    """The edge's linear rows, an action edge's over the symbols where its chain starts: its copies
    replaced by `own` (unless given, the chain's values: _chain_values), and its time's definition
    `time = e.time` unless not `definition`."""
    later = aut.nodes[e.dst].registers
    rows = [(c.lin, f"{c.op} 0") for c in _guard_lins(e.guard)]
    if not isinstance(e, ActEdge):
        return rows + [(Lin.var(r) - v, "= 0") for r, v in e.binds]
    if definition:
        rows += [(Lin.var(TIME) - e.time, "= 0")]
    rows += [(Lin.var(FluentSymbol(f, k, after=True)) - val, "= 0") for f, k, val in (e.effects or aut.effects[e.action]).numeric]
    facts = facts or _EdgeFacts()
    own = facts.chain_values(e) if own is None else own
    rows = [(substitute_values(lin, own), op) for lin, op in rows]
    if outs:  # what the chain leaves in the registers of its end (a fresh value: no constraint)
        fresh = facts.fresh_outs(e)
        rows += [(Lin.var(r) - substitute_values(v, own), "= 0") for r, v in e.outs if r in later and r not in fresh]
    return rows


def _fresh_outs(e) -> set:
    """Registers a chain leaves with a new value that none of its rows constrains (a `pi` at its end)."""
    bound = {r for r, _ in e.binds}
    unbound = [(r, sym) for r, v in e.outs if len(v.coeffs) == 1 and (sym := next(iter(v.coeffs))) not in bound]
    if not unbound:  # every out a copy the chain binds (TSPTW's t = t'): no need to gather what its rows use
        return set()
    used = {s for c in _guard_lins(e.guard) for s in c.lin.coeffs} | set(e.time.coeffs)
    used |= {s for _, v in e.binds for s in v.coeffs}
    used |= {s for eff in [e.effects] if eff for _, _, v in eff.numeric for s in v.coeffs}
    return {r for r, sym in unbound if sym not in used}


class _EdgeFacts:
    """_chain_values, _fresh_outs and the time over the chain's start of each edge, computed once per edge
    (the time bound asks for them several times per edge; the fixed point of _fresh_at once per round)."""

    def __init__(self):
        self._found: dict[tuple[str, int], tuple] = {}  # (what, id(edge)) -> (the edge, its value)

    def _get(self, what: str, e, compute):
        hit = self._found.get((what, id(e)))
        if hit is None or hit[0] is not e:
            hit = self._found[(what, id(e))] = (e, compute(e))
        return hit[1]

    def chain_values(self, e) -> dict:
        return self._get("chain", e, _chain_values)

    def fresh_outs(self, e) -> set:
        return self._get("fresh", e, _fresh_outs)

    def time(self, e) -> Lin:
        return self._get("time", e, lambda e: substitute_values(e.time, self.chain_values(e)))


def _chain_values(e) -> dict:
    """A chain's own register copies as the values it binds them to (over the symbols where it starts)."""
    values: dict = {}
    for r, v in e.binds:
        values[r] = substitute_values(v, values)
    return values


def _slack_registers(aut: Automaton, facts: _EdgeFacts) -> dict[int, set]:
    """Per action edge, its slack registers: in its time with coefficient +-1, given a fresh value on every
    way into its source since the last action (`_fresh_at`), and not carried on by it (out of scope after
    it, or given a fresh value by it). Within its step such a register is `time` minus the rest of the
    time (TSPTW's waiting time w in `visit(..., now + dist + w)`, coffee's `wait`)."""
    fresh = _fresh_at(aut, facts)
    out: dict[int, set] = {}
    for n in aut.nodes:
        for e in n.acts:
            time = facts.time(e)
            kept = set(aut.nodes[e.dst].registers) - facts.fresh_outs(e)
            own = {r for r in time.coeffs if isinstance(r, Local)}  # a chain's own copy left unbound: a pi inside it
            out[e.eid] = {r for r, c in time.coeffs.items()
                          if is_register(r) and c.denominator == 1 and c.numerator in (1, -1)  # |c| = 1
                          and (r in fresh[n.index] or r in own) and r not in kept}
    return out


def _fresh_at(aut: Automaton, facts: _EdgeFacts) -> dict[int, set]:
    """State -> the registers that got a fresh (unconstrained) value on every way into it since the last
    action; none at the root. A greatest fixed point: start from every register, intersect over the ways in."""
    everything = set(aut.registers) | {r for n in aut.nodes for r in n.registers}
    everything |= {r for n in aut.nodes for e in n.eps for r in e.fresh}
    fresh = {n.index: (set() if n.index == aut.root else set(everything)) for n in aut.nodes}
    into: dict[int, list] = {}
    for n in aut.nodes:
        for e in (*n.eps, *n.acts):
            into.setdefault(e.dst, []).append(e)
    changed = True
    while changed:
        changed = False
        for n in aut.nodes:
            if n.index == aut.root:
                continue
            ways = [(facts.fresh_outs(e) if isinstance(e, ActEdge) else
                     (fresh[e.src] | set(e.fresh)) - {r for r, _ in e.binds}) for e in into.get(n.index, [])]
            new = set.intersection(*ways) if ways else set()
            if new != fresh[n.index]:
                fresh[n.index] = new
                changed = True
    return fresh


def _slack_values(e, slack: set, facts: _EdgeFacts) -> dict:
    """slack register -> its value (time - rest) / c on the action edge e (one register: the time's
    other registers stay unknowns)."""
    time = facts.time(e)
    found = slack & {r for r, c in time.coeffs.items() if abs(c) == 1}
    if not found:
        return {}
    r = next(iter(found)) if len(found) == 1 else sorted(found, key=str)[0]  # the name's order: the same in every run
    c = time.coeffs[r]
    rest = Lin.var(TIME) - (time - Lin({r: c}))
    return {r: rest if c == 1 else rest.scale(1 / c)}


def _eliminated(aut: Automaton, e, slack: set, values: list, facts: _EdgeFacts) -> list:
    """An action edge's rows with its slack register (if any) replaced by its value: one substitution per
    row, of the chain's copies and the slack together (each copy's value with the slack's put in it). The
    definition `time = e.time` would become 0 = 0 (the slack's value is `time` minus the rest, exactly):
    it is not built, and a row that becomes 0 = 0 is left out (neither bounds anything)."""
    known = _slack_values(e, slack, facts)
    if not known:
        return _edge_rows(aut, e, facts=facts)
    values.extend(known.values())
    own = {r: substitute_values(v, known) for r, v in facts.chain_values(e).items()}
    rows = _edge_rows(aut, e, facts=facts, own={**own, **known}, definition=False)
    return [(lin, op) for lin, op in rows if lin.coeffs or lin.const]


def _next_actions(aut: Automaton, node: int) -> tuple[list, bool]:
    """The action edges reachable from `node` over action-free edges, and whether a final state is."""
    seen, stack, out, final = {node}, [node], [], False
    while stack:
        n = aut.nodes[stack.pop()]
        out.extend(n.acts)
        final = final or n.final
        for e in n.eps:
            if e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return out, final


def _before_any_action(aut: Automaton) -> set[int]:
    """States that every run reaches before its first action (`now` is the start there)."""
    after, stack = set(), [e.dst for n in aut.nodes for e in n.acts]
    while stack:
        n = stack.pop()
        if n in after:
            continue
        after.add(n)
        stack.extend(e.dst for e in (*aut.nodes[n].eps, *aut.nodes[n].acts))
    return {n.index for n in aut.nodes} - after


def _guard_lins(guard) -> list[RLin]:
    if isinstance(guard, RLin):
        return [guard]
    if hasattr(guard, "args"):
        return [c for a in guard.args for c in _guard_lins(a)]
    return []


def _reduced(lin: Lin, fixed: dict) -> tuple[dict, Fraction]:
    """The unknowns of `lin` other than the fixed (bounded) ones, and a bound on |the rest|."""
    if not fixed:
        return lin.coeffs, abs(lin.const)
    coeffs = {s: c for s, c in lin.coeffs.items() if s not in fixed}
    rest = abs(lin.const) + sum(abs(c) * Fraction(fixed[s]) for s, c in lin.coeffs.items() if s in fixed)
    return coeffs, rest


def _first_non_difference(rows, fixed: dict) -> tuple | None:
    for lin, where in rows:
        coeffs = lin.coeffs if not fixed else _reduced(lin, fixed)[0]
        if len(coeffs) < 2:
            continue
        values = list(coeffs.values())
        if len(values) > 2 or (values[0].numerator != -values[1].numerator or values[0].denominator != values[1].denominator):
            return lin, where
    return None


def _largest(rows, fixed: dict, base: Fraction) -> Fraction:
    """C: the largest constant of a row in difference form (divided by its coefficient), EPS included.
    Compared in integers: rest / a > best exactly when rest.n a.d best.d > best.n rest.d a.n."""
    best = base - _EPS
    bn, bd = best.numerator, best.denominator
    for lin, _ in rows:
        if fixed:
            coeffs, rest = _reduced(lin, fixed)
            rn, rd = rest.numerator, rest.denominator
        else:
            coeffs = lin.coeffs
            rn, rd = abs(lin.const.numerator), lin.const.denominator
        an, ad = 1, 1
        if coeffs:
            an, ad = _least_magnitude(coeffs.values())
        if rn * ad * bd > bn * rd * an:  # rest / a > best, without a Fraction for every row
            best = Fraction(rn * ad, rd * an)
            bn, bd = best.numerator, best.denominator
    return best + _EPS


_EPS = Fraction(1, 1000)


def _least_magnitude(coeffs) -> tuple[int, int]:
    """(numerator, denominator) of the least |c|: whole coefficients (the common case) compared as
    integers, without a Fraction for each |c|."""
    whole = [c.numerator for c in coeffs if c.denominator == 1]
    if len(whole) == len(coeffs):
        return min(map(abs, whole)), 1
    a = min(abs(c) for c in coeffs)
    return a.numerator, a.denominator


def _propagate(aut: Automaton, steps: int, start: float) -> float | None:
    """An upper bound on the time after `steps` steps when every action time is a * now + c."""
    hi = start
    for _ in range(steps):
        new = hi
        for n in aut.nodes:
            for e in n.acts:
                a, c = float(e.time.coeffs.get(NOW, 0)), float(e.time.const)
                new = max(new, a * hi + c, a * start + c)
        if new == hi:
            return hi
        hi = new
        if hi > MAX_PROVEN_BOUND:
            return None
    return hi


def _shown_lin(lin: Lin, aut: Automaton) -> str:
    def name(s) -> str:
        if s is NOW:
            return "now"
        if s is TIME:
            return "time"
        if isinstance(s, FluentSymbol):
            return s.fluent
        return str(aut.registers.get(getattr(s, "register", s), s))
    terms = [f"{c}*{name(s)}" for s, c in lin.coeffs.items()]
    return " + ".join(terms + ([str(lin.const)] if lin.const else [])) or "0"
