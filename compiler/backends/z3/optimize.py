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

    def out_of_time() -> bool:
        return time_limit is not None and time.monotonic() - called >= time_limit

    exact = m.exact_form()
    if out_of_time():
        return SolveResult("unknown", None, None, None, None, time.monotonic() - called, NAME)
    ctx = z3.Context()  # one context per solve: nothing shared between solves or threads
    opt = z3.Optimize(ctx=ctx)
    opt.from_string(smtlib(exact, cuts))  # z3's parser builds the terms far faster than its Python API
    goal = None
    if exact.objective:
        expr = _objective(z3, ctx, exact)
        goal = opt.minimize(expr) if exact.sense == "min" else opt.maximize(expr)
    if out_of_time():
        return SolveResult("unknown", None, None, None, None, time.monotonic() - called, NAME)
    if time_limit is not None:
        opt.set("timeout", max(1, int((time_limit - (time.monotonic() - called)) * 1000)))
    answer = opt.check()
    seconds = time.monotonic() - called  # building the exact model and z3's counts: it is this backend's cost

    def result(status, values=None, objective=None, bound=None, gap=None):
        return SolveResult(status, values, objective, bound, gap, seconds, NAME, strict=True)

    if answer == z3.unsat:
        return result("infeasible")
    values = _assignment(z3, opt, exact)
    if values is None and answer == z3.sat:
        raise SolverError("Z3's answer breaks a row of the exact model")
    if values is None:  # stopped with no assignment, or one that is not an answer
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


def _objective(z3, ctx, exact):
    """The objective over the columns it names (z3 constants of the same names and sorts as in `smtlib`)."""
    def col(i: int):
        return z3.Int(f"c{i}", ctx) if exact.integer[i] else z3.Real(f"c{i}", ctx)

    def num(v: Fraction):
        return z3.RealVal(str(v), ctx) if v.denominator != 1 else z3.IntVal(v.numerator, ctx)

    return z3.Sum([col(c) if v == 1 else num(v) * col(c) for c, v in exact.objective.items()])


# ---------------------------------------------------------------------------------------------
# the exact model as SMT-LIB 2 text: columns c0, c1, ... (Int or Real), their bounds, the rows
def smtlib(exact, cuts=()) -> str:
    """The exact model's columns, bounds and rows (and the no-good cuts) as SMT-LIB 2 declarations and
    assertions; an indicator row is `(=> (and (or (= on 1) ...) (= off 0) ...) row)`."""
    lines = [f"(declare-const c{i} {'Int' if integer else 'Real'})" for i, integer in enumerate(exact.integer)]
    lines += [f"(assert (and (<= {_text(lo)} c{i}) (<= c{i} {_text(hi)})))"
              for i, (lo, hi) in enumerate(zip(exact.lower, exact.upper))]
    lines += [f"(assert {_row_text(row)})" for row in exact.rows]
    for ones, zeros in cuts:  # a no-good cut: this assignment of the selectors again is excluded
        cut = {**{c: Fraction(1) for c in ones}, **{c: Fraction(-1) for c in zeros}}
        lines.append(f"(assert (<= {_sum_text(cut)} {len(ones) - 1}))")
    return "\n".join(lines)


def write_smtlib(m, path: str) -> None:
    """Write the exact model this backend solves (`smtlib`, then its objective as z3's `minimize` or
    `maximize` extension, `(check-sat)` and `(get-model)`: `z3 FILE.smt2` solves it), a comment per
    column naming what it stands for (the encoder's names, as in the LP file). Written atomically
    (compiler/output.py); the caller has refused an existing file without --force."""
    from tgolc.compiler.output import atomic_path

    exact = m.exact_form()
    lines = ["; tgolc's exact model (the Z3 backend's): rational numbers, strict rows strict, indicator rows as =>",
             *(f"; c{i}: {name}" for i, name in enumerate(m.names)), smtlib(exact)]
    if exact.objective:
        lines.append(f"({'minimize' if exact.sense == 'min' else 'maximize'} {_sum_text(exact.objective)})")
    lines += ["(check-sat)", "(get-model)", ""]
    with atomic_path(path, force=True) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines))


def _text(value: Fraction) -> str:
    """A rational in SMT-LIB: 3, (- 3), (/ 1 3), (- (/ 1 3))."""
    magnitude = str(abs(value.numerator)) if value.denominator == 1 else f"(/ {abs(value.numerator)} {value.denominator})"
    return magnitude if value >= 0 else f"(- {magnitude})"


def _sum_text(coeffs: dict) -> str:
    terms = [f"c{c}" if v == 1 else f"(* {_text(v)} c{c})" for c, v in coeffs.items()]
    return "0" if not terms else terms[0] if len(terms) == 1 else f"(+ {' '.join(terms)})"


OPS = {"<=": "<=", "<": "<", "=": "="}


def _row_text(row) -> str:
    held = f"({OPS[row.op]} {_sum_text(row.coeffs)} {_text(row.rhs)})"
    conditions = []
    if row.on:
        conditions.append(f"(= c{row.on[0]} 1)" if len(row.on) == 1 else f"(or {' '.join(f'(= c{c} 1)' for c in row.on)})")
    conditions += [f"(= c{c} 0)" for c in row.off]
    if not conditions:
        return held
    condition = conditions[0] if len(conditions) == 1 else "(and " + " ".join(conditions) + ")"
    return f"(=> {condition} {held})"


def _fraction(z3, v) -> Fraction:
    if z3.is_int_value(v):
        return Fraction(v.as_long())
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())
    raise SolverError(f"Z3 returned a value that is not a rational number: {v}")


def _assignment(z3, opt, exact) -> list[Fraction] | None:
    """z3's assignment as Fractions, checked against every exact row (an assignment that breaks one is
    no answer: None), or None when z3 has none. Read from the model's SMT-LIB text in one call (one
    Python call per column is slow on models of thousands of columns)."""
    try:
        text = opt.model().sexpr()
    except z3.Z3Exception:
        return None
    found = model_values(text)
    values = [found.get(f"c{i}", lo) for i, lo in enumerate(exact.lower)]
    if not all(lo <= v <= hi for v, lo, hi in zip(values, exact.lower, exact.upper)):
        return None
    if not all(_holds(row, values) for row in exact.rows):
        return None
    return values


def model_values(text: str) -> dict[str, Fraction]:
    """name -> value of a z3 model's `(define-fun NAME () SORT VALUE)` entries, VALUE a rational
    (3, 6.0, (- 3), (/ 5.0 6.0), (- (/ 5.0 6.0)))."""
    tokens = text.replace("(", " ( ").replace(")", " ) ").split()
    out: dict[str, Fraction] = {}
    stack: list[list] = [[]]
    for tok in tokens:
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    for entry in stack[0]:
        if isinstance(entry, list) and len(entry) == 5 and entry[0] == "define-fun" and entry[2] == []:
            out[entry[1]] = _value(entry[4])
    return out


def _value(expr) -> Fraction:
    if isinstance(expr, str):
        return Fraction(expr)
    if expr[0] == "-" and len(expr) == 2:
        return -_value(expr[1])
    if expr[0] == "/" and len(expr) == 3:
        return _value(expr[1]) / _value(expr[2])
    raise SolverError(f"Z3 returned a value that is not a rational number: {expr}")


def _holds(row, values: list[Fraction]) -> bool:
    if row.on and not any(values[c] == 1 for c in row.on):
        return True
    if any(values[c] != 0 for c in row.off):
        return True
    lhs = sum((v * values[c] for c, v in row.coeffs.items()), Fraction(0))
    return lhs <= row.rhs if row.op == "<=" else lhs < row.rhs if row.op == "<" else lhs == row.rhs
