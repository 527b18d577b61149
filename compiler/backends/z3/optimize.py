"""Solve a MilpModel exactly with z3's optimiser: rational numbers, strict rows kept strict, no tolerance.

In: a MilpModel (its `exact_form()`: encode.ExactModel), a time limit, no-good cuts (backend.solve).
Out: a backend.SolveResult whose statuses mean what HiGHS's mean:
  optimal     z3 proved the optimum of the exact model (`sat` for an Optimize with its objective). When a
              strict row leaves the optimum open, z3's value is X + epsilon; the answer's action sequence
              then has the infimum X, which the exact re-timing finds and compiler/api.py reports as
              `feasible` with "the infimum X is not attained" (as for every solver);
  infeasible  z3 proved that no assignment meets the rows (`unsat`);
  feasible    z3 stopped at the time limit with an assignment (checked against the exact rows here);
  unknown     it stopped with none.
The columns are z3 Ints (integer columns) and Reals; indicator rows (`sel = 1 -> row`) are z3
implications, so no big-M and no bound derived in floating point enters the model. A relative gap is
honoured by proving optimality (gap 0, which meets any gap asked for); z3's optimiser runs on one
thread, so `threads` has no effect.
"""
from __future__ import annotations

import time
from fractions import Fraction

from tgolc.compiler.errors import SolverError

NAME = "Z3"


def solve_exact(m, time_limit: float | None, cuts=()):
    """Solve m's exact form; `time_limit`: seconds from this call (building z3's model counts)."""
    import numpy as np
    import z3
    from tgolc.compiler.backends.milp.backend import SolveResult

    called = time.monotonic()
    exact = m.exact_form()
    ctx = z3.Context()  # one context per solve: nothing shared between solves or threads
    opt = z3.Optimize(ctx=ctx)
    cols = _columns(z3, ctx, exact)
    for c, lo, hi in zip(cols, exact.lower, exact.upper):
        opt.add(c >= _num(z3, ctx, lo), c <= _num(z3, ctx, hi))
    for row in exact.rows:
        opt.add(_row(z3, ctx, cols, row))
    for ones, zeros in cuts:  # a no-good cut: this assignment of the selectors again is excluded
        opt.add(z3.Sum([cols[c] for c in ones] + [-cols[c] for c in zeros] + [z3.IntVal(0, ctx)]) <= len(ones) - 1)
    goal = None
    if exact.objective:
        expr = _sum(z3, ctx, cols, exact.objective)
        goal = opt.minimize(expr) if exact.sense == "min" else opt.maximize(expr)
    if time_limit is not None:
        left = time_limit - (time.monotonic() - called)
        if left <= 0:
            return SolveResult("unknown", None, None, None, None, time.monotonic() - called, NAME)
        opt.set("timeout", max(1, int(left * 1000)))
    start = time.monotonic()
    answer = opt.check()
    seconds = time.monotonic() - start

    def result(status, values=None, objective=None, bound=None, gap=None):
        return SolveResult(status, values, objective, bound, gap, seconds, NAME)

    if answer == z3.unsat:
        return result("infeasible")
    values = _assignment(z3, opt, cols, exact)
    if values is None:
        return result("unknown")
    found = float(sum(v * values[c] for c, v in exact.objective.items()))
    array = np.array([float(v) for v in values])
    if answer == z3.unknown:  # stopped (the time limit): the assignment is feasible, nothing is proven
        return result("feasible", array, found)
    if goal is None:
        return result("optimal", array, 0.0, 0.0, 0.0)
    infinite, value, _ = (_fraction(z3, v) for v in (goal.lower_values() if exact.sense == "min" else goal.upper_values()))
    if infinite != 0:  # the columns are bounded, so the exact model is never unbounded
        raise SolverError("Z3 reported an unbounded objective over a bounded model")
    return result("optimal", array, float(value), float(value), 0.0)


def _columns(z3, ctx, exact) -> list:
    return [z3.Int(f"c{i}", ctx) if integer else z3.Real(f"c{i}", ctx) for i, integer in enumerate(exact.integer)]


def _num(z3, ctx, value: Fraction):
    return z3.RealVal(str(value), ctx) if value.denominator != 1 else z3.IntVal(value.numerator, ctx)


def _sum(z3, ctx, cols: list, coeffs: dict):
    terms = [cols[c] if v == 1 else _num(z3, ctx, v) * cols[c] for c, v in coeffs.items()]
    return z3.Sum(terms) if terms else z3.IntVal(0, ctx)


def _row(z3, ctx, cols: list, row):
    """The row as a z3 constraint, under its indicator: (some `on` column is 1 and every `off` one 0) -> row."""
    lhs, rhs = _sum(z3, ctx, cols, row.coeffs), _num(z3, ctx, row.rhs)
    held = lhs <= rhs if row.op == "<=" else lhs < rhs if row.op == "<" else lhs == rhs
    conditions = []
    if row.on:
        conditions.append(z3.Or([cols[c] == 1 for c in row.on]))
    conditions += [cols[c] == 0 for c in row.off]
    return z3.Implies(z3.And(conditions), held) if conditions else held


def _fraction(z3, v) -> Fraction:
    if z3.is_int_value(v):
        return Fraction(v.as_long())
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())
    raise SolverError(f"Z3 returned a value that is not a rational number: {v}")


def _assignment(z3, opt, cols: list, exact) -> list[Fraction] | None:
    """z3's assignment as Fractions, checked against every exact row (an assignment that breaks one is
    no answer: None), or None when z3 has none."""
    try:
        model = opt.model()
    except z3.Z3Exception:
        return None
    values = [_fraction(z3, model.eval(c, model_completion=True)) for c in cols]
    if not all(_holds(row, values) for row in exact.rows):
        return None
    if not all(lo <= v <= hi for v, lo, hi in zip(values, exact.lower, exact.upper)):
        return None
    return values


def _holds(row, values: list[Fraction]) -> bool:
    if row.on and not any(values[c] == 1 for c in row.on):
        return True
    if any(values[c] != 0 for c in row.off):
        return True
    lhs = sum((v * values[c] for c, v in row.coeffs.items()), Fraction(0))
    return lhs <= row.rhs if row.op == "<=" else lhs < row.rhs if row.op == "<" else lhs == row.rhs
