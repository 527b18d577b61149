"""Robust times: the same action sequence and objective value, each time where it has most room.

In: a branch's constraints and the facts so far. Out: times that minimise

    sum over the branch's windows  (E_w - centre_w)^2

where a *window* is a test that bounds one linear expression E of the times from both sides
(`t1 <= t + wait + travelTime(cm, office(p)) <= t2` bounds the arrival at p's office by the
tuple's numbers): each such arrival is put as near the middle of its window as the others allow.
A branch without windows minimises instead the squared distance of each action from the middle
of its slack interval [earliest, latest]. The objective stays at its optimum (makespan <= its
least value), so robust times are as good as the earliest ones.

This is a QP, solved in floating point by PIQP (or Clarabel) through cvxpy; its answer is then
made exact (runtime/lp.py `exact_completion`: the free variables snapped to the simplest nearby
rationals, the others computed from them through the equalities) and checked exactly against
every constraint. If the snapped times fail,
an exact LP rule takes over and says so: action by action, first to last, the time nearest the
QP's within the exact range the earlier choices leave (two z3 optimisations per action).
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.lp import exact_completion
from tgolc.runtime.timeline import Branch, Label
from tgolc.runtime.timing import BranchTimes, Chosen, Facts

SOLVERS = ("PIQP", "CLARABEL")
OPTIONS = {"PIQP": {"eps_abs": 1e-10, "eps_rel": 1e-10}, "CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10,
                                                                   "tol_feas": 1e-10}}
SNAP = 1e-6  # the QP's answers are this accurate; the snapped values are checked exactly


@dataclass(frozen=True)
class Window:
    expr: Lin  # the bounded expression, without its constant
    lo: Fraction
    hi: Fraction
    label: Label

    @property
    def centre(self) -> Fraction:
        return (self.lo + self.hi) / 2


def windows(branch: Branch) -> list[Window]:
    """Per test and per expression E it bounds from both sides, the tightest lo <= E <= hi."""
    bounds: dict[tuple, list] = {}
    for c in branch.constraints:
        lin, op = c
        if c.label.kind != "test" or op not in ("<=", "<") or not lin.coeffs:
            continue
        expr, sign = _canonical(lin)  # lin = sign * expr + const <= 0
        entry = bounds.setdefault((c.label, expr), [None, None])
        if sign > 0:  # expr <= -const
            entry[1] = -lin.const if entry[1] is None else min(entry[1], -lin.const)
        else:  # expr >= const
            entry[0] = lin.const if entry[0] is None else max(entry[0], lin.const)
    return [Window(expr, lo, hi, label) for (label, expr), (lo, hi) in bounds.items()
            if lo is not None and hi is not None and lo < hi]


def _canonical(lin: Lin) -> tuple[Lin, int]:
    """The expression part of lin with a positive first coefficient, and the sign taken out."""
    first = lin.coeffs[min(lin.coeffs, key=repr)]
    sign = 1 if first > 0 else -1
    return Lin({k: v * sign for k, v in lin.coeffs.items()}), sign


def choose_robust(bt: BranchTimes, facts: Facts) -> Chosen | None:
    base = bt.choose(facts, "earliest")
    if base is None:
        return None
    targets = window_targets(bt) or slack_targets(bt, facts, base.objective)
    if not targets:
        return Chosen(base.times, base.objective, "earliest", base.notes + ["robust: nothing to centre; kept the earliest times"])
    values = solve_qp(bt, facts, targets, base.objective)
    if values is not None and bt.exactly_satisfied(facts, values) and _within_objective(bt, values, base.objective):
        rest = [k for k in range(bt.n) if k not in facts.times]
        times = {k: _eval(bt.branch.times[k], values) for k in rest}
        return Chosen(times, base.objective, "qp+exact check")
    fallback = nearest_exact(bt, facts, values, base)
    why = "the QP solver failed" if values is None else "the QP's times, snapped to rationals, violate a constraint"
    fallback.notes.append(f"robust: {why}; used the exact LP rule (nearest exact time, action by action)")
    return fallback


def window_targets(bt: BranchTimes) -> list[tuple[Lin, Fraction]]:
    return [(w.expr, w.centre) for w in windows(bt.branch)]


def slack_targets(bt: BranchTimes, facts: Facts, value) -> list[tuple[Lin, Fraction]]:
    bound = bt.objective_bound(value)
    out = []
    for k in range(bt.n):
        if k in facts.times:
            continue
        lo, hi = bt.time_range(facts, k, bound)
        if lo is not None and hi is not None and lo.value is not None and hi.value is not None and hi.value > lo.value:
            out.append((bt.branch.times[k], (lo.value + hi.value) / 2))
    return out


def solve_qp(bt: BranchTimes, facts: Facts, targets, value) -> dict | None:
    """The QP in floats; every variable snapped to a rational (None if no solver succeeds)."""
    import cvxpy as cp
    import numpy as np

    branch = bt.branch
    lins = [c[0] for c in branch.constraints] + [t for t, _ in targets] + list(branch.times)
    keys = sorted({k for lin in lins for k in lin.coeffs})
    col = {k: i for i, k in enumerate(keys)}
    x = cp.Variable(len(keys))

    def affine(lin: Lin):
        row = np.zeros(len(keys))
        for k, c in lin.coeffs.items():
            row[col[k]] = float(c)
        return row @ x + float(lin.const)

    cons = []
    for c in branch.constraints:
        lin, op = c
        if (c.label.kind == "link" and c.label.step in facts.deviated) or op == "!=" or not lin.coeffs:
            continue
        cons.append(affine(lin) == 0 if op == "=" else affine(lin) <= 0)
    cons += [affine(branch.times[k]) == float(v) for k, v in facts.observed]
    if value is not None and branch.objective is not None and bt.sense:
        obj = affine(branch.objective)
        cons.append(obj <= float(value) if bt.sense == "min" else obj >= float(value))
    goal = cp.Minimize(sum(cp.square(affine(lin) - float(centre)) for lin, centre in targets))
    problem = cp.Problem(goal, cons)
    for solver in SOLVERS:
        try:
            problem.solve(solver=getattr(cp, solver), **OPTIONS[solver])
        except (cp.error.SolverError, AttributeError):
            continue
        if problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and x.value is not None:
            approx = {k: float(x.value[i]) for k, i in col.items()}
            return exact_completion(bt.equalities(facts), approx, SNAP)
    return None


def _within_objective(bt: BranchTimes, values: dict, value) -> bool:
    if value is None or bt.branch.objective is None or not bt.sense:
        return True
    got = _eval(bt.branch.objective, values)
    return got <= value if bt.sense == "min" else got >= value


def nearest_exact(bt: BranchTimes, facts: Facts, values: dict | None, base: Chosen) -> Chosen:
    """The exact LP rule: first to last, fix each time to the value nearest the QP's (or, without
    a QP answer, the middle) within its exact range given the earlier choices."""
    bound = bt.objective_bound(base.objective)
    fixed = facts
    times: dict[int, Fraction] = {}
    for k in range(bt.n):
        if k in facts.times:
            continue
        lo, hi = bt.time_range(fixed, k, bound)
        want = _eval(bt.branch.times[k], values) if values is not None else None
        times[k] = _clamp(want, lo, hi, base.times[k])
        fixed = Facts(fixed.observed + ((k, times[k]),), fixed.deviated)
    if not bt.feasible(fixed, bound):  # cannot happen: every choice lies in its exact range
        return Chosen(base.times, base.objective, "earliest", list(base.notes))
    return Chosen(times, base.objective, "exact LP rule")


def _clamp(want, lo, hi, default: Fraction) -> Fraction:
    low = lo.value if lo is not None else None
    high = hi.value if hi is not None else None
    if want is None:
        want = (low + high) / 2 if low is not None and high is not None else default
    if low is not None and (want < low or (want == low and not lo.attained)):
        want = low if lo.attained else (low + (high if high is not None else low + 2)) / 2
    if high is not None and (want > high or (want == high and not hi.attained)):
        want = high if hi.attained else ((low if low is not None else high - 2) + high) / 2
    return want


def _eval(lin: Lin, values: dict) -> Fraction:
    return lin.const + sum(c * values[k] for k, c in lin.coeffs.items())


