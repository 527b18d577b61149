"""Unroll a control automaton over H steps into one MILP, row by row into sparse arrays.

In: an `Automaton` (compiler.passes.ground), a horizon H and an objective. Out: a `MilpModel`:
columns (bounds, integrality, readable names), rows (coefficients, sense, right-hand side), an
objective vector, and the map back from columns to steps and edges (`decode`).

Per boundary k = 0..H (after k actions) and per control state n reachable there with exactly k
actions and able to finish within the remaining H - k (the `active` sets):
  y[k,e]  binary, an action-free edge taken at boundary k
  x[k,e]  binary, the action edge taken as action k+1
  f[k,n]  binary, the program ends at boundary k in n
  tau[k]  time of action k (tau[0] = start), nondecreasing, equal across idle steps
  R[k,r]  value of numeric register r at boundary k
  s[k,g]  truth of relational fluent instance g (only instances some action changes)
  v[k,g]  value of numeric fluent instance g (likewise)
Flow conservation at every (k, n) makes the selected edges one path through the automaton;
guards, time equations and register bindings are big-M rows on their edge's selector, with M from
the bounds of the expression (never a blind constant); successor state axioms are 4 rows per
changed instance and step. See docs/encoding.md for the size formulas.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from tgolc.compiler.backends.milp.rows import Rows
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.errors import CompileError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import (
    NOW,
    TIME,
    ActEdge,
    Automaton,
    Decoded,
    FluentSymbol,
    RAnd,
    RLin,
    RLit,
    ROr,
    closed_over_eps,
    r_and,
    r_or,
)
from tgolc.compiler.semantics.linear import Lin

EPS = 1e-4  # strict inequalities over reals are encoded with this margin; exact times are recomputed afterwards


def fractional_fluents(aut: Automaton) -> frozenset:
    """The numeric-fluent instances that may hold a non-integer: those with a non-integer initial
    value, or an effect that is not an integer combination of the other instances plus an integer
    (`cnt + 1` keeps cnt an integer, `cost + now` does not). The least such set: by induction on the
    steps, every other instance is an integer in every execution."""
    effects = [*aut.effects.values(), *(e.effects for n in aut.nodes for e in n.acts if e.effects)]
    assigned = [((f, key), val) for eff in effects for f, key, val in eff.numeric]
    out: set = set()
    changed = True
    while changed:
        changed = False
        for g, val in assigned:
            if g not in out and not (_integer(aut.model, *g) and _integral(val, out, aut.model)):
                out.add(g)
                changed = True
    return frozenset(out)


def _integral(lin: Lin, fractional: set, model: ir.Model) -> bool:
    """lin is an integer in every state (given the instances that may be fractional)."""
    if lin.const.denominator != 1:
        return False
    for sym, c in lin.coeffs.items():
        if c.denominator != 1 or not isinstance(sym, FluentSymbol):
            return False
        if sym.instance in fractional or not _integer(model, sym.fluent, sym.key):
            return False
    return True


def _integer(model: ir.Model, fluent: str, key: tuple) -> bool:
    """The instance's initial value is an integer."""
    fl = model.fluents[fluent]
    value = fl.initial.get(key, fl.default)
    return value is not None and Fraction(value).denominator == 1


def strict_margin(lin: Lin, fractional: frozenset, model: ir.Model) -> float:
    """The margin m of `lin < 0` written as the row `lin + m <= 0`. When lin minus its constant is an
    integer in every state, it is the exact distance to the next integer below: `cnt < 3` is
    `cnt - 3 + 1 <= 0`, i.e. cnt <= 2, a row no solver tolerance can bend into cnt = 2.9999. Else EPS."""
    if not _integral(Lin(lin.coeffs), fractional, model):
        return EPS
    bound = -lin.const  # lin < 0  <=>  integer part < bound  <=>  integer part <= ceil(bound) - 1
    return float(bound - (math.ceil(bound) - 1))


@dataclass
class MilpModel:
    horizon: int
    bound: float  # |times|, |registers|, |numeric fluents| <= bound (a stated limit of the model)
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    integer: np.ndarray
    A_ub: Rows  # backends/milp/rows.py: CSR arrays, as HiGHS takes them
    b_ub: np.ndarray
    A_eq: Rows
    b_eq: np.ndarray
    c: np.ndarray
    sense: str  # "min" | "max"
    x_cols: list[tuple[int, int, object]]  # (column, step, ActEdge)
    tau_cols: list[int]
    bound_cols: list[int]  # columns whose reaching `bound` would make the bound active
    stats: dict = field(default_factory=dict)
    bound_proven: bool = True  # False: `bound` is assumed (passes/timebounds.py): no optimal/infeasible from it
    bound_why: str = ""  # why it is not proven
    margin_proven: bool = True  # the margin of strict inequalities loses no execution (TimeBound.margin)
    exact: ExactModel | None = None  # the same model with exact numbers (built by an encoder in exact mode)
    rebuild_exact: Callable[[], MilpModel] | None = None  # this model's encoder again, in exact mode

    def exact_form(self) -> ExactModel:
        """The model with exact rational numbers and strict rows (the exact backend's input), built on
        first use by the same encoder in exact mode, so that the floating-point path does no rational
        arithmetic."""
        if self.exact is None:
            if self.rebuild_exact is None:
                raise ValueError("this model has no exact form")
            again = self.rebuild_exact()
            if again.names != self.names:  # the encoders are deterministic: the same columns in the same order
                raise ValueError("the exact model's columns differ from the model's")
            self.exact = again.exact
        return self.exact

    def decode(self, values: np.ndarray):
        chosen = sorted(((k, col, e) for col, k, e in self.x_cols if values[col] > 0.5), key=lambda t: t[:2])
        return Decoded(e for _, _, e in chosen)  # the actions, with the pi bindings of their edges

    def selectors(self) -> list[int]:
        """The columns whose values `decode` reads: a no-good cut on them excludes one decoded answer."""
        return [col for col, _, _ in self.x_cols]

    def bound_active(self, values: np.ndarray) -> bool:
        return any(abs(values[c]) >= self.bound * (1 - 1e-9) - 1e-6 for c in self.bound_cols)


@dataclass(frozen=True)
class ExactRow:
    """One row of the exact model: coeffs.x op rhs, with `op` one of <=, <, =, holding when some column
    of `on` (binaries, at most one of them 1) is 1, if `on` is given, and every column of `off` is 0:
    an indicator row, with no big-M, so no bound the encoder derived in floating point enters it."""

    coeffs: dict[int, Fraction]
    op: str
    rhs: Fraction
    on: tuple[int, ...] = ()
    off: tuple[int, ...] = ()


@dataclass
class ExactModel:
    """The MILP with exact rational numbers: the rows the program's constructs give (guards with `<` kept
    strict, time equations, bindings, effects, the flow), as indicator rows instead of big-M rows, and
    column bounds that are exact: binaries and integers as built, other columns the model's box (the
    stated limit) unless the encoder gave exact bounds (the start time). The valid inequalities the
    encoder derives from floating-point bounds (`Builder.le(..., implied=True)`) are left out: without
    them the model has the same solutions, and no float-derived number is read as exact."""

    lower: list[Fraction]
    upper: list[Fraction]
    integer: list[bool]
    rows: list[ExactRow]
    objective: dict[int, Fraction]
    sense: str  # "min" | "max"


def exact_number(v) -> Fraction:
    """A coefficient as a rational: Fractions (from the program) as they are, floats (0, +-1, the counts
    the encoder writes) read exactly."""
    return v if isinstance(v, Fraction) else Fraction(v)


class Builder:
    """Columns and rows in floating point (the MILP's matrices), and, when `exact`, the same rows with
    exact coefficients as an `ExactModel`'s rows (recorded as they are added, so the float path does
    not change and does no rational arithmetic)."""

    def __init__(self, exact: bool = False):
        self.names: list[str] = []
        self.lower: list[float] = []
        self.upper: list[float] = []
        self.integer: list[bool] = []
        self.ub_rows: list[dict[int, float]] = []
        self.ub_rhs: list[float] = []
        self.eq_rows: list[dict[int, float]] = []
        self.eq_rhs: list[float] = []
        self.exact = exact
        self.exact_rows: list[ExactRow] = []
        self.exact_bounds: dict[int, tuple[Fraction, Fraction]] = {}
        self.box: tuple[Fraction, Fraction] | None = None  # the exact bounds of other columns (the encoder's box)

    def col(self, name: str, lo: float, hi: float, integer: bool = False,
            exact: tuple[Fraction, Fraction] | None = None) -> int:
        """A column; `exact`: its bounds in the exact model (default: as given for an integer column,
        else the model's box, as `lo` and `hi` may be derived in floating point)."""
        self.names.append(name)
        self.lower.append(lo)
        self.upper.append(hi)
        self.integer.append(integer)
        if self.exact and (exact is not None or integer):
            self.exact_bounds[len(self.names) - 1] = exact or (Fraction(lo), Fraction(hi))
        return len(self.names) - 1

    def binary(self, name: str) -> int:
        return self.col(name, 0.0, 1.0, True)

    def record(self, coeffs: dict, op: str, rhs, on=(), off=()) -> None:
        """In exact mode, the row as an ExactRow (see there for `on` and `off`)."""
        if self.exact:
            exact = {k: exact_number(v) for k, v in coeffs.items() if v != 0}
            self.exact_rows.append(ExactRow(exact, op, exact_number(rhs), tuple(on), tuple(off)))

    def le(self, coeffs: dict[int, float], rhs: float, implied: bool = False) -> None:
        """coeffs.x <= rhs. `implied`: a valid inequality whose numbers the encoder derived in floating
        point (it cuts no integer solution off), left out of the exact model."""
        if self.exact:
            if not implied:
                self.record(coeffs, "<=", rhs)
            coeffs, rhs = _floats(coeffs), float(rhs)
        if 0 in coeffs.values():  # (a copy either way: callers may reuse theirs)
            coeffs = {k: v for k, v in coeffs.items() if v != 0}
        else:
            coeffs = dict(coeffs)
        if coeffs:
            self.ub_rows.append(coeffs)
            self.ub_rhs.append(rhs)
        elif rhs < -1e-9:
            self.ub_rows.append({})
            self.ub_rhs.append(rhs)  # an infeasible constant row: keep it, the model is infeasible

    def eq(self, coeffs: dict[int, float], rhs: float) -> None:
        if self.exact:
            self.record(coeffs, "=", rhs)
            coeffs, rhs = _floats(coeffs), float(rhs)
        self.eq_rows.append({k: v for k, v in coeffs.items() if v != 0})
        self.eq_rhs.append(rhs)

    def interval(self, coeffs: dict[int, float], const: float) -> tuple[float, float]:
        lo = hi = const
        for col, c in coeffs.items():
            a, b = self.lower[col] * c, self.upper[col] * c
            lo += min(a, b)
            hi += max(a, b)
        return lo, hi

    def implies_le(self, sel: int, coeffs: dict[int, float], const: float, margin: float = 0.0,
                   strict: bool = False) -> None:
        """sel = 1  ->  coeffs.x + const + margin <= 0, a big-M row; in the exact model the indicator row
        sel = 1 -> coeffs.x + const <= 0, or < 0 when `strict` (the margin is the float model's way
        of writing a strict inequality)."""
        if self.exact:
            self.record(coeffs, "<" if strict else "<=", -const, on=(sel,))
            coeffs, const = _floats(coeffs), float(const)
        lower, upper, hi = self.lower, self.upper, const + margin  # the upper end of interval(), in its order
        for col, c in coeffs.items():
            a, b = lower[col] * c, upper[col] * c
            hi += b if b > a else a
        if hi <= 1e-12:
            return
        row = dict(coeffs)
        row[sel] = row.get(sel, 0) + hi
        self.le(row, hi - const - margin, implied=True)

    def unless_le(self, off: list[int], coeffs: dict[int, float], rhs: float, big: float) -> None:
        """Every column of `off` = 0  ->  coeffs.x <= rhs: the big-M row coeffs.x - big sum(off) <= rhs
        (big from bounds the encoder derived), in the exact model an indicator row."""
        self.record(coeffs, "<=", rhs, off=off)
        self.le(add_coeffs(coeffs, {c: -big for c in off}), rhs, implied=True)

    def if_any_le(self, on: list[int], coeffs: dict[int, float], rhs: float, big: float) -> None:
        """Some column of `on` (at most one is 1) = 1  ->  coeffs.x <= rhs: the big-M row
        coeffs.x + big sum(on) <= rhs + big, in the exact model an indicator row."""
        self.record(coeffs, "<=", rhs, on=on)
        self.le(add_coeffs(coeffs, {c: big for c in on}), rhs + big, implied=True)

    def exact_model(self, objective: dict, sense: str) -> ExactModel:
        if self.box is None:
            raise ValueError("the encoder set no box for the exact model's columns")
        lo, hi = self.box
        lower = [self.exact_bounds.get(i, (lo, hi))[0] for i in range(len(self.names))]
        upper = [self.exact_bounds.get(i, (lo, hi))[1] for i in range(len(self.names))]
        return ExactModel(lower, upper, list(self.integer), self.exact_rows,
                          {k: exact_number(v) for k, v in objective.items() if v != 0}, sense)

    @staticmethod
    def matrix(rows, ncols) -> Rows:
        """The rows (column -> coefficient dictionaries) as a CSR matrix, built from its arrays (no
        triplets), each row's entries sorted by column."""
        return Rows.of_dicts(rows, ncols)


def _value(v, exact: bool):
    return Fraction(v) if exact else float(v)


def _floats(coeffs: dict) -> dict[int, float]:
    return {k: float(v) for k, v in coeffs.items()}


def add_coeffs(a: dict, b: dict, scale: float = 1) -> dict:
    """a + scale * b, coefficient dictionaries (column -> coefficient), as a new dictionary."""
    out = dict(a)
    for k, v in b.items():
        out[k] = out.get(k, 0) + scale * v  # 0, not 0.0: Fractions stay exact
    return out


def supports(aut: Automaton, objective) -> str | None:
    """The step encoding serves every program and objective (the arc encoding's counterpart)."""
    return None


class Encoder:
    def __init__(self, aut: Automaton, horizon: int, objective: tuple[str, ir.Objective | None],
                 max_actions: int | None = None, prefix_of: int | None = None, margin: float = EPS,
                 deadline: Deadline = NO_DEADLINE, exact: bool = False, pruning: bool = True):
        self.args = (aut, horizon, objective, max_actions, prefix_of, margin, deadline)
        self.pruning = pruning  # False: the exact path's model, no edge dropped on a float bound (exact_times)
        self.aut = aut
        self.deadline = deadline
        self.H = horizon
        self.max_actions = max_actions
        # prefix_of = m: the *prefixes* of executions with at least m actions, ending anywhere, strict
        # inequalities relaxed to <=: a relaxation, whose least end time bounds every longer execution's
        self.prefix_of = prefix_of
        self.eps = margin if prefix_of is None else 0.0
        from tgolc.compiler.passes.horizon import once_groups
        self.once = once_groups(aut)
        self.objective = objective
        self.b = Builder(exact)
        model = aut.model
        from tgolc.compiler.passes.timebounds import time_bound
        self.time_bound, self.bound = proven_box(time_bound(aut, horizon, deadline), aut, objective)
        self.b.box = (-Fraction(self.bound), Fraction(self.bound))
        self.start = float(model.start)
        # the state between steps: only what a step (a chain's net effects) can change from its initial value
        effects = [e.effects or aut.effects[e.action] for n in aut.nodes for e in n.acts]
        initial = {}
        for g in {g for e in effects for g in (*e.adds, *e.dels)}:
            fl = model.fluents[g[0]]
            initial[g] = bool(fl.initial.get(g[1], fl.default))
        self.rel_inst = sorted({g for e in effects for g in e.adds if not initial[g]}
                               | {g for e in effects for g in e.dels if initial[g]}, key=str)
        self.num_inst = sorted({(f, k) for e in effects for f, k, _ in e.numeric}, key=str)
        self.fractional = fractional_fluents(aut)
        from tgolc.compiler.passes.timebounds import edge_bounds
        self.times, self.ranges = edge_bounds(aut, self.start, self.bound, deadline)
        if not pruning:
            self.times = exact_times(self.times, self.bound)
        self.s: dict[tuple[int, object], int] = {}
        self.v: dict[tuple[int, object], int] = {}
        self.R: dict[tuple[int, object], int] = {}
        self.tau: list[int] = []
        self.bound_cols: list[int] = []
        self._static: dict[int, tuple] = {}
        self._lits: dict[int, tuple] = {}  # id(RLit) -> (the RLit, its constant value or None, its columns by boundary)
        self._floats: dict[int, tuple] = {}  # id(Lin) -> (the Lin, its constant and coefficients as floats)

    def ends(self, node) -> bool:
        """Can the modelled run stop in this state? (Any state, for prefixes.)"""
        return node.final or self.prefix_of is not None

    # ----------------------------------------------------------------- reachability
    def active_sets(self) -> list[set[int]]:
        """The control states the flow can be in at each boundary, and (in self.allowed) the action
        edges it can take at each step: reachable with exactly k steps at a time the edges' own time
        bounds allow (self.earliest: the least `now` per state), and able to finish by step H."""
        nodes, times = self.aut.nodes, self.times
        INF = float("inf")

        def closure(seeds: dict[int, float]) -> dict[int, float]:
            best, stack = dict(seeds), list(seeds)
            while stack:
                n = stack.pop()
                for e in nodes[n].eps:
                    if best[n] < best.get(e.dst, INF):
                        best[e.dst] = best[n]
                        stack.append(e.dst)
            return best

        earliest = [closure({self.aut.root: self.start})]
        allowed: list[list] = []
        for _ in range(self.H):
            nxt: dict[int, float] = {}
            step = []
            for n, t in earliest[-1].items():
                for e in nodes[n].acts:
                    tb = times[e.eid]
                    if tb is None:
                        continue
                    arrive = max(t + tb.wait, tb.lo)
                    if too_late(arrive, tb.hi):
                        continue  # too late for this edge whatever the earlier steps did
                    step.append(e)
                    nxt[e.dst] = min(nxt.get(e.dst, INF), arrive)
            allowed.append(step)
            earliest.append(closure(nxt))
        rev_eps: dict[int, list[int]] = {}
        for n in nodes:
            for e in n.eps:
                rev_eps.setdefault(e.dst, []).append(n.index)

        def back_closure(seeds):
            seen, stack = set(seeds), list(seeds)
            while stack:
                for m in rev_eps.get(stack.pop(), ()):
                    if m not in seen:
                        seen.add(m)
                        stack.append(m)
            return seen

        finals = {n.index for n in nodes if self.ends(n)}
        backward: list[set[int]] = [set()] * (self.H + 1)
        backward[self.H] = back_closure(finals)
        for k in range(self.H - 1, -1, -1):
            backward[k] = back_closure(finals | {e.src for e in allowed[k] if e.dst in backward[k + 1]})
        active = [set(f) & b for f, b in zip(earliest, backward)]
        self.allowed = [{e.eid for e in step if e.src in active[k] and e.dst in active[k + 1]}
                        for k, step in enumerate(allowed)]
        self.earliest = earliest
        return active

    # ----------------------------------------------------------------- symbols to columns
    def reg(self, k: int, r) -> int:
        key = (k, r)
        col = self.R.get(key)
        if col is None:
            lo, hi = self.ranges.get(r, (-self.bound, self.bound))
            col = self.R[key] = self.b.col(f"R[{k},{self.aut.registers.get(r, r)}]", lo, hi)
        return col

    def constant(self, g) -> bool | None:
        """The value of a relational-fluent instance that no step changes; None for the others."""
        if g in self._rel_set:
            return None
        fl = self.aut.model.fluents[g[0]]
        return bool(fl.initial.get(g[1], fl.default))

    def rel(self, k: int, g) -> int | bool:
        if g not in self._rel_set:
            fl = self.aut.model.fluents[g[0]]
            return bool(fl.initial.get(g[1], fl.default))
        return self.s[(k, g)]

    def num(self, k: int, g):
        """The column of a numeric-fluent instance at boundary k, or its value if no step changes it."""
        if g not in self._num_set:
            fl = self.aut.model.fluents[g[0]]
            value = fl.initial.get(g[1], fl.default)
            return Fraction(value) if self.b.exact else float(value)
        return self.v[(k, g)]

    def lin(self, lin: Lin, k: int) -> tuple[dict[int, float], float]:
        """Columns and constant of a residual's linear expression evaluated at boundary k (Fractions in
        exact mode, else floats)."""
        exact = self.b.exact
        coeffs: dict[int, float] = {}
        if exact:
            const, terms = lin.const, lin.coeffs.items()
        else:  # the same Lin recurs at every step: its floats are computed once
            hit = self._floats.get(id(lin))
            if hit is None or hit[0] is not lin:
                hit = self._floats[id(lin)] = (lin, float(lin.const), [(sym, float(c)) for sym, c in lin.coeffs.items()])
            const, terms = hit[1], hit[2]
        for sym, c in terms:
            if sym is NOW:
                col = self.tau[k]
            elif sym is TIME:
                col = self.tau[k + 1]
            elif isinstance(sym, FluentSymbol):
                target = self.num(k, sym.instance)
                if not isinstance(target, int):  # a value, not a column
                    const += c * target
                    continue
                col = target
            else:
                col = self.reg(k, sym)
            coeffs[col] = coeffs.get(col, 0) + c
        return coeffs, const

    def static(self, r):
        """The residual with the literals of instances no step changes replaced by their values."""
        hit = self._static.get(id(r))
        if hit is None or hit[0] is not r:
            hit = self._static[id(r)] = (r, self._simplify(r))
        return hit[1]

    def _simplify(self, r):
        match r:
            case RLit(fluent=f, key=key, positive=pos):
                val = self.constant((f, key))
                if val is not None:
                    return RAnd(()) if val == pos else ROr(())
                return r
            case RAnd(args=args):
                return r_and([self._simplify(a) for a in args])
            case ROr(args=args):
                return r_or([self._simplify(a) for a in args])
        return r

    def guard(self, sel: int, r, k: int) -> None:
        self._guard(sel, self.static(r), k)

    def _guard(self, sel: int, r, k: int) -> None:
        if type(r) is RLit:  # per literal once: its value if no step changes it, else its column at every boundary
            hit = self._lits.get(id(r))
            if hit is None or hit[0] is not r:
                g = (r.fluent, r.key)
                val = self.rel(0, g) if g not in self._rel_set else None
                hit = self._lits[id(r)] = (r, val, None if val is not None else [self.s[(j, g)] for j in range(self.H + 1)])
            _, val, cols = hit
            if val is not None:
                if val != r.positive:
                    self.b.le({sel: 1.0}, 0.0)
            elif r.positive:
                self.b.le({sel: 1.0, cols[k]: -1.0}, 0.0)
            else:
                self.b.le({sel: 1.0, cols[k]: 1.0}, 1.0)
            return
        match r:
            case RLit(fluent=f, key=key, positive=pos):
                val = self.rel(k, (f, key))
                if isinstance(val, bool):
                    if val != pos:
                        self.b.le({sel: 1.0}, 0.0)
                elif pos:
                    self.b.le({sel: 1.0, val: -1.0}, 0.0)
                else:
                    self.b.le({sel: 1.0, val: 1.0}, 1.0)
            case RLin(lin=lin, op=op):
                coeffs, const = self.lin(lin, k)
                neg = {c: -v for c, v in coeffs.items()}
                if op in ("<=", "="):
                    self.b.implies_le(sel, coeffs, const)
                if op == "=":
                    self.b.implies_le(sel, neg, -const)
                strict = self.eps > 0  # else strict rows are relaxed to <=
                if op == "<":
                    self.b.implies_le(sel, coeffs, const, self.margin(lin), strict)
                if op == "!=":
                    z1, z2 = self.b.binary(f"neq[{k}]"), self.b.binary(f"neq[{k}]")
                    self.b.le({z1: -1.0, z2: -1.0, sel: 1.0}, 0.0)
                    self.b.implies_le(z1, coeffs, const, self.margin(lin), strict)
                    self.b.implies_le(z2, neg, -const, self.margin(-lin), strict)
            case RAnd(args=args):
                for a in args:
                    self._guard(sel, a, k)
            case ROr(args=args):
                if not args:
                    self.b.le({sel: 1.0}, 0.0)
                    return
                zs = [self.b.binary(f"or[{k}]") for _ in args]
                self.b.le({**{z: -1.0 for z in zs}, sel: 1.0}, 0.0)
                for z, a in zip(zs, args):
                    self._guard(z, a, k)

    def margin(self, lin: Lin) -> float:
        """The margin of the strict row `lin < 0`: the distance to the next integer where `lin` is an
        integer in every execution (exact, see strict_margin), else this model's margin `self.eps`
        (0 when strict rows are relaxed to <=)."""
        if self.eps == 0:
            return 0.0
        exact = strict_margin(lin, self.fractional, self.aut.model)
        return exact if exact != EPS else self.eps

    def equal_if(self, sel: int, left: dict[int, float], lconst: float, lin: Lin, k: int) -> None:
        """sel = 1 -> left + lconst = lin(k)."""
        coeffs, const = self.lin(lin, k)
        if self.b.exact:
            lconst = Fraction(lconst)
        diff = add_coeffs(left, coeffs, -1)
        self.b.implies_le(sel, diff, lconst - const)
        self.b.implies_le(sel, {c: -v for c, v in diff.items()}, const - lconst)

    # ----------------------------------------------------------------- the model
    def build(self) -> MilpModel:
        aut, b, H = self.aut, self.b, self.H
        self._rel_set, self._num_set = set(self.rel_inst), set(self.num_inst)
        active = self.active_sets()
        low, high = self.time_bounds(active)
        start = (Fraction(aut.model.start),) * 2  # the start time, exactly; the other bounds are derived
        self.tau = [b.col(f"tau[{k}]", low[k], high[k], exact=start if k == 0 else None) for k in range(H + 1)]
        self.bound_cols += self.tau[1:]  # times only: registers of steps not taken are free
        for k in range(H + 1):
            for g in self.rel_inst:
                self.s[(k, g)] = b.col(f"s[{k},{g[0]}{_args(g[1])}]", 0.0, 1.0,  # integral when the x are (SSA rows)
                                       exact=(Fraction(0), Fraction(1)))
            for g in self.num_inst:
                self.v[(k, g)] = b.col(f"v[{k},{g[0]}{_args(g[1])}]", -self.bound, self.bound)

        for g in self.rel_inst:
            fl = aut.model.fluents[g[0]]
            b.eq({self.s[(0, g)]: 1.0}, 1.0 if fl.initial.get(g[1], fl.default) else 0.0)
        for g in self.num_inst:
            fl = aut.model.fluents[g[0]]
            b.eq({self.v[(0, g)]: 1.0}, _value(fl.initial.get(g[1], fl.default), b.exact))

        lasting = self.lasting_tests()
        ending: dict[int, tuple[object, list[int]]] = {}
        x_cols, inflow = [], {(0, aut.root): {}}
        finals: dict[int, float] = {}
        acts_at: list[list[tuple[int, object]]] = []
        for k in range(H + 1):
            self.deadline.check("encoding")
            outflow: dict[int, dict[int, float]] = {n: {} for n in active[k]}
            into: dict[int, dict[int, float]] = {n: {} for n in active[k]}
            acts: list[tuple[int, object]] = []
            for n in sorted(active[k]):
                node = aut.nodes[n]
                if self.ends(node):
                    f = b.binary(f"f[{k},n{n}]")
                    finals[f] = 1.0
                    outflow[n][f] = 1.0
                for e in node.eps:
                    if e.dst not in active[k]:
                        continue
                    y = b.binary(f"y[{k},n{n}->n{e.dst}]")
                    outflow[n][y] = 1.0
                    into[e.dst][y] = 1.0
                    self.guard(y, e.guard, k)
                    for reg, val in e.binds:
                        self.equal_if(y, {self.reg(k, reg): 1.0}, 0.0, val, k)
                    if e.eid in lasting:
                        ending.setdefault(e.eid, (e, []))[1].append(y)
                if k == H:
                    continue
                for e in node.acts:
                    if e.eid not in self.allowed[k]:
                        continue
                    shown = ";".join(map(str, e.actions))
                    x = b.binary(f"x[{k + 1},{shown}@n{n}->n{e.dst}]")
                    x_cols.append((x, k, e))
                    if e.eid in lasting:
                        ending.setdefault(e.eid, (e, []))[1].append(x)
                    outflow[n][x] = 1.0
                    inflow.setdefault((k + 1, e.dst), {})[x] = 1.0
                    acts.append((x, e))
                    self.guard(x, e.guard, k)
                    self.equal_if(x, {self.tau[k + 1]: 1.0}, 0.0, e.time, k)
                    for reg, val in e.binds:
                        self.equal_if(x, {self.reg(k, reg): 1.0}, 0.0, val, k)
            for n in active[k]:
                start = 1.0 if (k == 0 and n == aut.root) else 0.0
                row = add_coeffs(add_coeffs(outflow[n], into[n], -1.0), inflow.get((k, n), {}), -1.0)
                b.eq(row, start)
            acts_at.append(acts)
        b.eq(finals, 1.0)
        self.final_literals(lasting, ending)

        by_edge: dict[int, list[int]] = {}
        for col, _, e in x_cols:
            by_edge.setdefault(e.eid, []).append(col)
        for group in self.once:  # valid inequalities: such an edge is taken at most once in all
            cols = [c for i in group for c in by_edge.get(i, ())]
            if len(cols) > 1:
                b.le({c: 1.0 for c in cols}, 1.0)
        if self.max_actions is not None:
            b.le({col: float(len(e.actions)) for col, _, e in x_cols}, float(self.max_actions))
        if self.prefix_of is not None:
            b.le({col: -float(len(e.actions)) for col, _, e in x_cols}, -float(self.prefix_of))
        self.visit_times(by_edge, x_cols, low, high)
        x_at: list[list] = [[] for _ in range(H + 1)]  # each step's selectors, in x_cols's order
        for item in x_cols:
            x_at[item[1]].append(item)
        for k in range(H):
            step = [c for c, _ in acts_at[k]]
            b.le({self.tau[k]: 1.0, self.tau[k + 1]: -1.0}, 0.0)
            span = high[k + 1] - low[k]  # no action at step k+1: tau[k+1] = tau[k]
            b.unless_le(step, {self.tau[k + 1]: 1.0, self.tau[k]: -1.0}, 0.0, span)
            self.step_times(k, acts_at[k], low, high)
            self.persist_registers(k, active, x_at[k])
            self.successor_state(k, acts_at[k])

        terms: dict[int, float] = {}
        sense = "min"
        kind, obj = self.objective
        if kind == "makespan":
            terms[self.tau[H]] = 1.0
        elif kind == "actions":
            terms = {col: 1.0 for col, _, _ in x_cols}
        elif kind == "expr":
            terms, _ = self.lin(objective_expression(aut, obj), H)
            sense = "min" if obj.sense == "minimize" else "max"
        c = np.zeros(len(b.names))
        for col, v in terms.items():
            c[col] += float(v)
        n = len(b.names)
        A_ub = Builder.matrix(b.ub_rows, n)
        A_eq = Builder.matrix(b.eq_rows, n)
        integer = np.array(b.integer, dtype=bool)
        stats = {"encoding": "steps", "steps": H, "variables": n, "binaries": int(integer.sum()), "rows": A_ub.shape[0] + A_eq.shape[0],
                 "nonzeros": int(A_ub.nnz + A_eq.nnz), "control_states": len(aut.nodes),
                 "active_states": sum(len(a) for a in active), "time_bound": self.bound}
        model = MilpModel(H, self.bound, b.names, np.array(b.lower), np.array(b.upper), integer, A_ub,
                          np.array(b.ub_rhs), A_eq, np.array(b.eq_rhs), c, sense, x_cols, self.tau,
                          self.bound_cols, stats, self.time_bound.proven, self.time_bound.why,
                          self.eps <= self.time_bound.margin or not has_strict(aut))
        if b.exact:
            model.exact = b.exact_model(terms, sense)
        args = self.args
        model.rebuild_exact = lambda: Encoder(*args, exact=True, pruning=self.pruning).build()
        return model

    def lasting_tests(self) -> dict[int, list[RLit]]:
        """Edges taken at most once (not on a cycle) whose guard requires fluent literals that neither the
        edge's own actions nor any action after it can undo: by edge id, those literals. They hold in
        the final situation."""
        nodes = self.aut.nodes
        out: dict[int, list[RLit]] = {}
        self._after: dict[int, set[int]] = {}
        for n in nodes:
            for e in (*n.eps, *n.acts):
                lits = [x for x in _literals(self.static(e.guard)) if self.constant((x.fluent, x.key)) is None]
                if not lits:
                    continue
                after = self._after.setdefault(e.dst, reachable(nodes, e.dst))
                if n.index in after:
                    continue
                undo = set()
                for a in [*(a for m in after for a in nodes[m].acts), *([e] if isinstance(e, ActEdge) else [])]:
                    eff = a.effects or self.aut.effects[a.action]
                    undo.update((g, True) for g in eff.dels)
                    undo.update((g, False) for g in eff.adds)
                lits = [x for x in lits if ((x.fluent, x.key), x.positive) not in undo]
                if lits:
                    out[e.eid] = lits
        return out

    def final_literals(self, lasting: dict, ending: dict) -> None:
        """A lasting test (see lasting_tests) also holds in the final situation: sum_k y[k,e] <= s[H,g]
        for each literal g it requires, summed over edges no execution takes two of (neither reaches the
        other). Valid, and it tells the LP relaxation that `?(all p ... hasCoffee(p))` needs every p
        served in full, not a fraction of an ending."""
        needs: dict[tuple, list] = {}
        for e, ys in ending.values():
            for lit in lasting[e.eid]:
                needs.setdefault((lit.fluent, lit.key, lit.positive), []).append((e, ys))
        for (fluent, key, positive), uses in needs.items():
            val = self.rel(self.H, (fluent, key))
            if isinstance(val, bool):
                continue
            for group in exclusive_groups(uses, self._after):
                ys = [y for _, cols in group for y in cols]
                if positive:
                    self.b.le({**{y: 1.0 for y in ys}, val: -1.0}, 0.0)
                else:
                    self.b.le({**{y: 1.0 for y in ys}, val: 1.0}, 1.0)

    def time_bounds(self, active) -> tuple[list[float], list[float]]:
        """Bounds of tau[k]: the least `now` of a state the flow can be in at k (or of a final state
        it can have stopped in before), and the latest time an edge of an earlier step allows."""
        INF = float("inf")
        low, high = [self.start], [self.start]
        stopped = INF
        for k in range(1, self.H + 1):
            prev = k - 1
            stopped = min([stopped] + [self.earliest[prev][n] for n in active[prev] if self.aut.nodes[n].final])
            here = min([stopped] + [self.earliest[k][n] for n in active[k]])
            low.append(max(low[-1], here if here < INF else self.start))
            hi = [self.times[i].hi for i in self.allowed[prev]]
            high.append(max(high[-1], min(max(hi, default=high[-1]), self.bound)))
        return low, [max(h, l) for h, l in zip(high, low)]

    def visit_times(self, by_edge: dict[int, list[int]], x_cols: list, low: list[float], high: list[float]) -> None:
        """Arc rows between once-groups (valid inequalities, the hand-written TSPTW model's time rows in
        the program's own terms). A group G of once-edges is taken at most once, so it has one time T_G
        (the time of its edge, if taken). When every action edge that can be the last before a state n
        lies in one group G, `now` at n is T_G; an edge e from n then gives, with X_e = sum_k x[k,e],
            T_G(e) >= T_G + wait_e - M (1 - X_e),     tau[H] >= T_G + wait_e - M (1 - X_e),
        with M = max(0, hi_G + wait_e - lo) from the edges' own bounds, never a blind constant."""
        nodes, times, b, H = self.aut.nodes, self.times, self.b, self.H
        group_of = {i: g for g, ids in enumerate(self.once) for i in ids}
        last: dict[int, set] = {n.index: set() for n in nodes}
        last[self.aut.root].add("start")
        for n in nodes:
            for e in n.acts:
                last[e.dst].add(group_of.get(e.eid, "other"))
        closed_over_eps(nodes, last)
        taken = [e for n in nodes for e in n.acts if by_edge.get(e.eid) and times[e.eid] is not None]
        span: dict[int, tuple[float, float]] = {}
        for e in taken:
            if e.eid in group_of:
                g, tb = group_of[e.eid], times[e.eid]
                lo, hi = span.get(g, (tb.lo, tb.hi))
                span[g] = (min(lo, tb.lo), max(hi, tb.hi))
        T: dict[object, int | float] = {"start": self.start}
        bounds: dict[object, tuple[float, float]] = {"start": (self.start, self.start)}
        cols_of: dict[tuple[int, int], list] = {}  # (step, group) -> its selectors, in x_cols's order
        for c, step, e in x_cols:
            if e.eid in group_of:
                cols_of.setdefault((step, group_of[e.eid]), []).append(c)
        for g, (lo, hi) in sorted(span.items()):
            T[g] = b.col(f"T[group{g}]", lo, hi)
            bounds[g] = (lo, hi)
            for k in range(H):
                cols = cols_of.get((k, g))
                if cols:  # T_G = tau[k+1] when the group's edge is step k+1
                    b.le({T[g]: 1.0, self.tau[k + 1]: -1.0, **{c: hi - low[k + 1] for c in cols}}, hi - low[k + 1], True)
                    b.le({T[g]: -1.0, self.tau[k + 1]: 1.0, **{c: high[k + 1] - lo for c in cols}}, high[k + 1] - lo, True)
        for e in taken:
            (src,) = last[e.src] if len(last[e.src]) == 1 else (None,)
            if src not in T:
                continue
            tb, X = times[e.eid], {c: 1.0 for c in by_edge[e.eid]}
            hi_src = bounds[src][1]
            for target, lo_target in ([(T[group_of[e.eid]], bounds[group_of[e.eid]][0])] if e.eid in group_of else []) + [
                    (self.tau[H], low[H])]:
                M = max(0.0, hi_src + tb.wait - lo_target)
                row = {target: -1.0, **{c: M for c in X}}
                if isinstance(T[src], int):
                    row[T[src]] = row.get(T[src], 0.0) + 1.0
                    b.le(row, M - tb.wait, implied=True)
                else:
                    b.le(row, M - tb.wait - T[src], implied=True)

    def step_times(self, k: int, acts: list, low: list[float], high: list[float]) -> None:
        """Valid rows tying the step's times to its edges' bounds (one edge at most is taken):
        tau[k+1] - tau[k] >= sum wait_e x_e, low(e) x_e <= tau[k+1] <= hi_e x_e, tau[k] <= hi_e - wait_e,
        each aggregated over the step's edges with the step's own bounds for the case of no action.
        They hold in every integer solution and make the LP relaxation see windows and durations."""
        if not acts:
            return
        b, t0, t1 = self.b, self.tau[k], self.tau[k + 1]
        lo1, hi0, hi1 = low[k + 1], high[k], high[k + 1]
        wait, lower, upper, before = {t1: -1.0, t0: 1.0}, {t1: -1.0}, {t1: 1.0}, {t0: 1.0}
        for col, e in acts:
            tb = self.times[e.eid]
            src_earliest = min(self.earliest[k].get(e.src, self.start), tb.hi)
            if tb.wait > 0:
                wait[col] = tb.wait
            lower[col] = max(tb.lo, src_earliest + tb.wait) - lo1
            upper[col] = hi1 - min(tb.hi, hi1)
            before[col] = hi0 - min(max(tb.hi - tb.wait, low[k]), hi0)
        for row, rhs in ((wait, 0.0), (lower, -lo1), (upper, hi1), (before, hi0)):
            b.le(row, rhs, implied=True)

    def persist_registers(self, k: int, active, x_cols) -> None:
        """x_cols: the selectors of step k."""
        carried: dict[object, list[int]] = {}
        for col, _, e in x_cols:
            defined = dict(e.outs)
            for r in self.aut.nodes[e.dst].registers:
                if r in defined:  # the chain gave r a new value: its end value, not the old one, goes on
                    self.equal_if(col, {self.reg(k + 1, r): 1.0}, 0.0, defined[r], k)
                else:
                    carried.setdefault(r, []).append(col)
        for r, cols in carried.items():
            now, nxt = self.reg(k, r), self.reg(k + 1, r)
            big = self.b.upper[now] - self.b.lower[now]  # an edge of step k+1 that does not define r carries it
            self.b.if_any_le(cols, {nxt: 1.0, now: -1.0}, 0.0, big)
            self.b.if_any_le(cols, {nxt: -1.0, now: 1.0}, 0.0, big)

    def successor_state(self, k: int, acts: list) -> None:
        """F(do(a,s)) = gamma+ or (F(s) and not gamma-), linearised; numeric: new value or persist.
        A step's edge is one action or a chain of them (then its effects are the chain's net effects)."""
        plus: dict[object, dict[int, float]] = {}
        minus: dict[object, dict[int, float]] = {}
        assigns: dict[object, list[tuple[list[int], Lin]]] = {}
        for col, edge in acts:
            e = edge.effects or self.aut.effects[edge.action]
            cols = [col]
            for g in e.adds:
                plus.setdefault(g, {})[col] = 1.0
            for g in e.dels:
                if g not in e.adds:
                    minus.setdefault(g, {})[col] = 1.0
            for f, key, val in e.numeric:
                assigns.setdefault((f, key), []).append((cols, val))
        b = self.b
        for g in self.rel_inst:
            s0, s1 = self.s[(k, g)], self.s[(k + 1, g)]
            gp, gm = plus.get(g, {}), minus.get(g, {})
            b.le(add_coeffs({s1: -1.0}, gp), 0.0)                     # s1 >= gamma+
            b.le(add_coeffs({s1: -1.0, s0: 1.0}, gm, -1.0), 0.0)       # s1 >= s0 - gamma-
            b.le(add_coeffs({s1: 1.0, s0: -1.0}, gp, -1.0), 0.0)       # s1 <= s0 + gamma+
            b.le(add_coeffs(add_coeffs({s1: 1.0}, gp, -1.0), gm), 1.0)       # s1 <= 1 - gamma- + gamma+
        for g in self.num_inst:
            v0, v1 = self.v[(k, g)], self.v[(k + 1, g)]
            big = 2 * self.bound
            cols = [c for cs, _ in assigns.get(g, []) for c in cs]  # none assigns g at step k+1: it persists
            b.unless_le(cols, {v1: 1.0, v0: -1.0}, 0.0, big)
            b.unless_le(cols, {v1: -1.0, v0: 1.0}, 0.0, big)
            for cs, val in assigns.get(g, []):
                for c in cs:
                    self.equal_if(c, {v1: 1.0}, 0.0, val, k)


def reachable(nodes, start: int) -> set[int]:
    """The states reachable from `start` (itself included)."""
    seen, stack = {start}, [start]
    while stack:
        n = nodes[stack.pop()]
        for e in (*n.eps, *n.acts):
            if e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return seen


def exclusive_groups(uses: list, after: dict[int, set[int]]) -> list[list]:
    """Split (edge, columns) pairs greedily into groups of edges none of which reaches another: each edge
    joins the first group it is exclusive with. A group keeps its edges' sources and the union of the
    states their ends reach, so that the test is two set look-ups, not one per edge of the group."""
    groups: list[tuple[list, set, set]] = []  # (pairs, their sources, the states reachable from their ends)
    for e, ys in uses:
        for pairs, sources, reached in groups:
            if e.src not in reached and sources.isdisjoint(after[e.dst]):
                pairs.append((e, ys))
                sources.add(e.src)
                reached |= after[e.dst]
                break
        else:
            groups.append(([(e, ys)], {e.src}, set(after[e.dst])))
    return [pairs for pairs, _, _ in groups]


def _literals(guard) -> list[RLit]:
    if isinstance(guard, RLit):
        return [guard]
    if isinstance(guard, RAnd):
        return [x for a in guard.args for x in _literals(a)]
    return []


def _args(key) -> str:
    return f"({','.join(map(str, key))})" if key else ""


PRUNE_ALLOWANCE = 1e-6  # relative: the LPs' bounds and their sums are floats (ulp 1.5e-8 at 1e8)


def too_late(arrive: float, hi: float) -> bool:
    """Is `arrive` (the earliest time an edge can be reached, a sum of the time-bound LPs' floats) past
    its latest time `hi` by more than float error? An allowance relative to the magnitude: an absolute
    1e-9 once dropped `b(now + 0.2) poss t <= 100000000.3` after `a(now + 0.1)` from 100000000 (the
    float sum is one ulp, 1.5e-8, above) and gave a false optimum (tests/cases/found/pruning_ulp.gol)."""
    return arrive > hi + PRUNE_ALLOWANCE * max(1.0, abs(hi), abs(arrive))


def exact_times(times: dict, bound: float) -> dict:
    """The edge time bounds of a model for an exact solver: none of the time-bound LPs' (HiGHS's floats,
    which a 1e-9 allowance does not make proofs), only what holds exactly in every execution: the time of
    an action is in the box [-T, T] and no earlier than `now` (the temporal rule). So the reachability
    pruning (`active_sets`, the arc encoding's `prune`) drops no edge and leaves out no column on a
    float comparison, and an edge whose guard the LP found infeasible is kept (docs/encoding.md section 7)."""
    from tgolc.compiler.passes.timebounds import EdgeTimes
    return {eid: EdgeTimes(-bound, bound, 0.0) for eid in times}


def model_bound(bound, aut: Automaton, objective) -> float:
    """The MILP's T from a TimeBound (passes/timebounds.py): for an objective that may be unbounded, wide
    enough that an unbounded one shows as an unbounded action sequence (runtime/retime.py proves it)."""
    if not bound.proven:
        return bound.reach
    weight = 0.0
    if objective[0] == "expr":
        lin = objective_expression(aut, objective[1])
        denominator = math.lcm(*[c.denominator for c in lin.coeffs.values()]) if lin.coeffs else 1
        weight = float(sum(abs(c) for c in lin.coeffs.values()) * denominator)
    return bound.box(weight)


def proven_box(bound, aut: Automaton, objective):
    """(the TimeBound, the MILP's T): T is model_bound's, and a proven bound whose box for this objective
    passes what the solvers can represent (a wide ray, passes/timebounds.py) is assumed instead."""
    from tgolc.compiler.passes.timebounds import MAX_PROVEN_BOUND, TimeBound

    box = model_bound(bound, aut, objective)
    if bound.proven and box > MAX_PROVEN_BOUND:
        why = f"the proven bound's box {box:.3g} for this objective is past what the solvers can represent"
        return TimeBound(bound.reach, False, why), bound.reach
    return bound, box


def objective_expression(aut: Automaton, obj: ir.Objective) -> Lin:
    """The objective's expression over `now` and numeric-fluent symbols (refused if it is not a number)."""
    from tgolc.compiler.passes.ground import objective_lin

    val = objective_lin(aut.model, obj)
    if not isinstance(val, Lin):
        raise CompileError("an objective must be a number", obj.span)
    return val


def encode(aut: Automaton, horizon: int, objective, max_actions: int | None = None, margin: float = EPS,
           deadline: Deadline = NO_DEADLINE, pruning: bool = True) -> MilpModel:
    """The MILP of executions with at most `horizon` steps (and at most `max_actions` actions). Strict
    inequalities get the `margin`; 0 relaxes them to <= (if that is infeasible, so is the program).
    `pruning` False: no pruning by float bounds (`exact_times`), for an exact solver."""
    return Encoder(aut, horizon, objective, max_actions, margin=margin, deadline=deadline, pruning=pruning).build()


def has_strict(aut: Automaton) -> bool:
    """Does some guard hold a strict inequality (`<`, `!=`), which the MILP encodes with a margin?"""
    def strict(r) -> bool:
        if isinstance(r, RLin):
            return r.op in ("<", "!=")
        return isinstance(r, (RAnd, ROr)) and any(strict(a) for a in r.args)
    return any(strict(e.guard) for n in aut.nodes for e in (*n.eps, *n.acts))


def encode_prefixes(aut: Automaton, horizon: int, min_actions: int, deadline: Deadline = NO_DEADLINE,
                    pruning: bool = True) -> MilpModel:
    """The least end time of a run of at most `horizon` steps with at least `min_actions` actions that need
    not finish (strict inequalities relaxed): a lower bound on the makespan of every execution with at
    least `min_actions` actions that takes its first `min_actions` within `horizon` steps."""
    return Encoder(aut, horizon, ("makespan", None), None, prefix_of=min_actions, deadline=deadline, pruning=pruning).build()
