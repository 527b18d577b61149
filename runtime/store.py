"""The exact linear constraint store of the reference semantics, on z3's rational arithmetic.

Scopes are pushed when a branch adds constraints and popped when the search backtracks over it,
the way a constraint logic programming system keeps its store. Times are fixed afterwards the way
the paper's chooseTimes does it (see `choose_times`).
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import z3
from tgolc.compiler.semantics.linear import Constraint, Lin, ground_truth


@dataclass
class ChosenTime:
    value: Fraction
    attained: bool  # False: the infimum was not attained (a strict inequality); value lies just above it
    infimum: Fraction | None


class Store:
    def __init__(self) -> None:
        self.solver = z3.Solver()
        self.solver.set("arith.solver", 2)
        self.vars: list[z3.ArithRef] = []
        self.names: list[str] = []
        self.level = 0

    def new_var(self, name: str) -> Lin:
        index = len(self.vars)
        self.vars.append(z3.Real(f"{name}#{index}"))
        self.names.append(name)
        return Lin.var(index)

    def z3(self, lin: Lin) -> z3.ArithRef:
        expr = z3.RealVal(f"{lin.const.numerator}/{lin.const.denominator}")
        for k, v in lin.coeffs.items():
            expr = expr + z3.RealVal(f"{v.numerator}/{v.denominator}") * self.vars[k]
        return expr

    def z3_constraint(self, c: Constraint):
        lin, op = c
        e = self.z3(lin)
        return {"<=": e <= 0, "<": e < 0, "=": e == 0, "!=": e != 0}[op]

    def push(self, constraints) -> bool:
        """Open a scope with these constraints; False if the store became infeasible (pop it anyway)."""
        self.solver.push()
        self.level += 1
        symbolic = []
        for c in constraints:
            truth = ground_truth(c)
            if truth is False:
                return False
            if truth is None:
                symbolic.append(self.z3_constraint(c))
        if not symbolic:
            return True
        self.solver.add(*symbolic)
        return self.solver.check() == z3.sat

    def pop_to(self, level: int) -> None:
        if self.level > level:
            self.solver.pop(self.level - level)
            self.level = level

    def feasible_with(self, constraints) -> bool:
        ok = self.push(constraints)
        self.pop_to(self.level - 1)
        return ok

    def choose_times(self, times: list[Lin]) -> list[ChosenTime]:
        """chooseTimes: minimise the first time, fix it, then the next, ... (exact)."""
        return self.choose_times_with(times, [])

    def choose_times_with(self, times: list[Lin], extra: list) -> list[ChosenTime]:
        """chooseTimes under extra z3 constraints (e.g. the objective fixed at its optimum)."""
        opt = z3.Optimize()
        opt.add(*self.solver.assertions(), *extra)
        out = []
        for t in times:
            if t.is_const:
                out.append(ChosenTime(t.const, True, t.const))
                continue
            expr = self.z3(t)
            opt.push()
            handle = opt.minimize(expr)
            opt.check()
            lower = handle.lower()
            opt.pop()
            value, attained, infimum = _infimum(opt, expr, lower)
            opt.add(expr == z3.RealVal(f"{value.numerator}/{value.denominator}"))
            out.append(ChosenTime(value, attained, infimum))
        return out


def _fraction(v) -> Fraction:
    v = z3.simplify(v)
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())
    if z3.is_int_value(v):
        return Fraction(v.as_long())
    raise ValueError(str(v))


def _infimum(opt: z3.Optimize, expr, lower) -> tuple[Fraction, bool, Fraction | None]:
    text = str(lower)
    if "oo" in text:
        # unbounded below: cannot happen for action times (start(S0) bounds the first one); take the model's value
        opt.check()
        return _fraction(opt.model().eval(expr, model_completion=True)), False, None
    if "epsilon" not in text:
        return _fraction(lower), True, _fraction(lower)
    inf = _fraction(z3.substitute(lower, *[(c, z3.RealVal(0)) for c in _epsilons(lower)]))
    delta = Fraction(1)
    for _ in range(200):
        opt.push()
        opt.add(expr == z3.RealVal(f"{(inf + delta).numerator}/{(inf + delta).denominator}"))
        ok = opt.check() == z3.sat
        opt.pop()
        if ok:
            return inf + delta, False, inf
        delta /= 2
    opt.check()
    return _fraction(opt.model().eval(expr, model_completion=True)), False, inf


def _epsilons(e):
    out = []
    stack = [e]
    while stack:
        x = stack.pop()
        if z3.is_const(x) and not z3.is_rational_value(x) and not z3.is_int_value(x) and "epsilon" in str(x):
            out.append(x)
        stack.extend(x.children())
    return out
