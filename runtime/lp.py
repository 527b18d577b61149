"""Floating-point LP candidates for a timeline branch (HiGHS, embedded through highspy).

In: a branch's labelled constraints (exact rationals), its time variables and its objective. Out:
*candidate* values as floats, which the caller snaps to rationals and verifies exactly with z3
(runtime/timing.py); nothing here is trusted as it is. Strict inequalities are relaxed to
non-strict ones and disequalities dropped: a candidate on such a boundary fails the exact
verification and the caller falls back to the exact method. The model is built once per branch
and then changed in place (bounds of observed times, rows of dropped links, the objective row),
so that re-timing after an observation is one warm-started solve or two.

`certified_minimum` is the exact use of an LP: the least value of an expression over a set of
constraints, from one HiGHS solve whose primal point and row duals are turned into rationals and
*checked*: the point satisfies every row exactly (strict rows strictly) and the duals prove, by
weak duality, that nothing is lower. The store (runtime/store.py) and the re-timing
(runtime/retime.py) use it where the difference graph does not decide, before z3.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from tgolc.compiler.quiet import quiet_stdout
from tgolc.compiler.semantics.linear import Lin


class FloatLP:
    def __init__(self, constraints, times: list[Lin], objective: Lin | None):
        import highspy
        import numpy as np

        self.np = np
        with quiet_stdout():
            self.highs = highspy.Highs()
            self.highs.setOptionValue("output_flag", False)
        self.inf = highspy.kHighsInf
        self.optimal = highspy.HighsModelStatus.kOptimal
        lins = [c[0] for c in constraints] + list(times) + ([objective] if objective is not None else [])
        keys = sorted({k for lin in lins for k in lin.coeffs})
        self.col = {k: i for i, k in enumerate(keys)}
        for _ in keys:
            self.highs.addVar(-self.inf, self.inf)
        self.rows: dict[int, tuple[int, float, float]] = {}  # constraint index -> (row, lower, upper)
        self.nrows = 0
        for i, (lin, op) in enumerate(constraints):
            if op != "!=" and lin.coeffs:
                rhs = -float(lin.const)
                self.rows[i] = (self._row(lin, rhs if op == "=" else -self.inf, rhs), rhs if op == "=" else -self.inf, rhs)
        self.times = times
        self.objective = objective
        self.objective_row = self._row(objective, -self.inf, self.inf) if objective is not None and objective.coeffs else None
        self.relaxed: set[int] = set()

    def _row(self, lin: Lin, lo: float, hi: float) -> int:
        ind = self.np.array([self.col[k] for k in lin.coeffs], dtype=self.np.int32)
        val = self.np.array([float(v) for v in lin.coeffs.values()])
        self.highs.addRow(lo, hi, len(ind), ind, val)
        self.nrows += 1
        return self.nrows - 1

    def relax(self, dropped: set[int]) -> None:
        """Relax the rows of these constraints (dropped links); restore any relaxed before."""
        for i in dropped - self.relaxed:
            if i in self.rows:
                self.highs.changeRowBounds(self.rows[i][0], -self.inf, self.inf)
        for i in self.relaxed - dropped:
            if i in self.rows:
                r, lo, hi = self.rows[i]
                self.highs.changeRowBounds(r, lo, hi)
        self.relaxed = set(dropped)

    def fix_times(self, values: dict[int, Fraction | None]) -> None:
        """Fix (or, with None, free) the times of these actions."""
        for k, v in values.items():
            col = self.time_col(k)
            if col is not None:
                lo, hi = (-self.inf, self.inf) if v is None else (float(v), float(v))
                self.highs.changeColBounds(col, lo, hi)

    def bound_objective(self, value: float | None, maximise: bool = False) -> None:
        """objective <= value (>= when maximising); None: no bound."""
        if self.objective_row is None:
            return
        shift = -float(self.objective.const)
        if value is None:
            self.highs.changeRowBounds(self.objective_row, -self.inf, self.inf)
        elif maximise:
            self.highs.changeRowBounds(self.objective_row, value + shift, self.inf)
        else:
            self.highs.changeRowBounds(self.objective_row, -self.inf, value + shift)

    def time_col(self, k: int) -> int | None:
        t = self.times[k]
        if len(t.coeffs) != 1 or next(iter(t.coeffs.values())) != 1:
            return None
        return self.col.get(next(iter(t.coeffs)))

    def solve(self, weights: dict[int, float], objective_weight: float = 0.0, maximise: bool = False):
        """Minimise (maximise) sum weights[k] T_k + objective_weight * objective: column values or None."""
        n = len(self.col)
        cost = self.np.zeros(n)
        for k, w in weights.items():
            col = self.time_col(k)
            if col is not None:
                cost[col] += w
        if objective_weight and self.objective is not None:
            for key, c in self.objective.coeffs.items():
                cost[self.col[key]] += objective_weight * float(c)
        self.highs.changeColsCost(n, self.np.arange(n, dtype=self.np.int32), -cost if maximise else cost)
        self.highs.run()
        if self.highs.getModelStatus() != self.optimal:
            return None
        return list(self.highs.getSolution().col_value)

    def value(self, solution: list[float], lin: Lin) -> float:
        return float(lin.const) + sum(float(c) * solution[self.col[k]] for k, c in lin.coeffs.items())


def snap(x: float, tol: float = 1e-9) -> Fraction:
    """The simplest rational within `tol` of a solver's float: what it stands for (with tol 1e-6,
    106.9999999 is 107 and 91.3333333 is 274/3). The caller checks the result exactly."""
    r = round(x)
    if abs(x - r) <= tol:  # the common case, without rational arithmetic
        return Fraction(r)
    v = Fraction(x)
    t = Fraction(tol)
    return simplest_between(v - t, v + t)


def simplest_between(lo: Fraction, hi: Fraction) -> Fraction:
    """The rational with the smallest denominator in [lo, hi] (continued fractions)."""
    if lo <= 0 <= hi:
        return Fraction(0)
    if hi < 0:
        return -simplest_between(-hi, -lo)
    n = lo.numerator // lo.denominator
    if n == lo or n + 1 <= hi:
        return Fraction(n if n == lo else n + 1)
    return n + 1 / simplest_between(1 / (hi - n), 1 / (lo - n))


def exact_completion(equalities: list[Lin], approx: dict, tol: float) -> dict:
    """Exact values near a float solution that satisfy every equality exactly: each equality
    eliminates one variable (the most recently created: times go, the program's choices such as
    `wait` stay), the remaining free variables are snapped, the eliminated ones computed from them."""
    subst: dict = {}  # eliminated variable -> its expression over free variables
    users: dict = {}  # free variable -> eliminated variables whose expression mentions it
    for eq in equalities:
        e = _expand(eq, subst)
        if not e.coeffs:
            continue  # implied by the others (or inconsistent: the exact check will say so)
        pivot = max(e.coeffs, key=repr)
        expr = (e - Lin({pivot: e.coeffs[pivot]})).scale(-1 / e.coeffs[pivot])
        for v in users.pop(pivot, set()):
            subst[v] = _replace(subst[v], pivot, expr)
            for k in expr.coeffs:
                users.setdefault(k, set()).add(v)
        subst[pivot] = expr
        for k in expr.coeffs:
            users.setdefault(k, set()).add(pivot)
    values = {k: snap(x, tol) for k, x in approx.items() if k not in subst}
    for k, expr in subst.items():
        values[k] = expr.const + sum(c * values.get(v, Fraction(0)) for v, c in expr.coeffs.items())
    return values


def _expand(lin: Lin, subst: dict) -> Lin:
    out = Lin(None, lin.const)
    for k, c in lin.coeffs.items():
        out = out + (subst[k].scale(c) if k in subst else Lin({k: c}))
    return out


def _replace(lin: Lin, var, expr: Lin) -> Lin:
    c = lin.coeffs.get(var)
    return lin if c is None else lin - Lin({var: c}) + expr.scale(c)


# ---------------------------------------------------------------------------------------------
# Exact least values by one HiGHS LP and a certificate checked in rationals
@dataclass(frozen=True)
class Certified:
    """The least value of an expression, proved: `point` satisfies every constraint exactly (the
    strict ones strictly, so the least value is attained) and a dual solution, checked exactly,
    shows that no point does better."""

    value: Fraction
    point: dict


def certified_minimum(constraints, objective: Lin) -> Certified | None:
    """min objective subject to constraints (lin op 0, op in <= < =), exactly; None when the LP is
    not optimal or its answer cannot be proved (a `!=` row, a strict row tight at the optimum, a
    rounding that does not reconstruct): then ask an exact solver."""
    rows = [(lin, op) for lin, op in constraints if lin.coeffs]
    if any(op == "!=" for _, op in rows) or any(not _holds(lin.const, op) for lin, op in constraints if not lin.coeffs):
        return None
    keys = sorted({k for lin, _ in rows for k in lin.coeffs} | set(objective.coeffs), key=repr)
    solved = _solve_lp(rows, objective, keys)
    if solved is None:
        return None
    x, duals = solved
    point = _exact_point(rows, keys, x)
    if point is None:
        return None
    value = _value(objective, point)
    if not _dual_proves(rows, objective, keys, duals, value - objective.const):
        return None
    return Certified(value, point)


def _solve_lp(rows, objective: Lin, keys: list):
    import highspy
    import numpy as np

    col = {k: i for i, k in enumerate(keys)}
    with quiet_stdout():
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
    inf = highspy.kHighsInf
    for k in keys:
        c = objective.coeffs.get(k, 0)
        h.addVar(-inf, inf)
        if c:
            h.changeColCost(col[k], float(c))
    for lin, op in rows:
        ind = np.array([col[k] for k in lin.coeffs], dtype=np.int32)
        val = np.array([float(v) for v in lin.coeffs.values()])
        rhs = -float(lin.const)
        h.addRow(rhs if op == "=" else -inf, rhs, len(ind), ind, val)
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    sol = h.getSolution()
    return list(sol.col_value), list(sol.row_dual)


def _exact_point(rows, keys: list, x: list[float]) -> dict | None:
    """The LP's point as rationals that satisfy every row exactly (snapped, else completed through
    the equalities); None if neither does."""
    approx = dict(zip(keys, x))
    point = {k: snap(v) for k, v in approx.items()}
    if all(_holds(_value(lin, point), op) for lin, op in rows):
        return point
    point = exact_completion([lin for lin, op in rows if op == "="], approx, 1e-7)
    if all(_holds(_value(lin, point), op) for lin, op in rows):
        return point
    return None


def _dual_proves(rows, objective: Lin, keys: list, duals: list[float], value: Fraction) -> bool:
    """Weak duality, exactly: with y >= 0 on the inequality rows and sum_r y_r a_r = -c, every
    feasible x has c.x = -y.(A x) >= y.const = value, so value is the least."""
    ys = [-snap(d, 1e-7) for d in duals]  # HiGHS' row duals are d objective / d rhs: <= 0 on active upper bounds
    if any(y < 0 for y, (_, op) in zip(ys, rows) if op != "="):
        return False
    total = {k: Fraction(objective.coeffs.get(k, 0)) for k in keys}
    for y, (lin, _) in zip(ys, rows):
        if y:
            for k, a in lin.coeffs.items():
                total[k] += y * a
    if any(total.values()):
        return False
    return sum((y * lin.const for y, (lin, _) in zip(ys, rows) if y), Fraction(0)) == value


def _value(lin: Lin, point: dict) -> Fraction:
    return lin.const + sum((c * point.get(k, 0) for k, c in lin.coeffs.items()), Fraction(0))


def _holds(v: Fraction, op: str) -> bool:
    return v <= 0 if op == "<=" else v < 0 if op == "<" else v == 0 if op == "=" else v != 0
