"""Oracles from the reference semantics, for the differential tests.

`best_value` is the best value of an objective over *every* execution the interpreter's search
finds within a horizon and over *every* time assignment the execution's constraints allow: the
exact optimum (or infimum, when a strict inequality leaves it unattained) read off the
interpreter's own constraint store with z3. The interpreter's chooseTimes does not minimise the
makespan, so its printed times are no oracle for the compiler's optimum.

`is_execution` decides whether a timed action sequence is an execution without the checker: it
runs the search with the action names and arguments fixed and the times free, and asks the store
of each branch whether the given times satisfy its constraints.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

import z3
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.search import TimeUp, explore
from tgolc.runtime.semantics import Limits, Semantics, Situation
from tgolc.runtime.store import Store


@dataclass(frozen=True)
class Value:
    value: Fraction | None  # None: unbounded
    attained: bool  # False: only an infimum (supremum), left open by a strict inequality


@dataclass(frozen=True)
class Best:
    value: Value | None  # None: no execution
    executions: int
    complete: bool  # every execution within the horizon was looked at


def objective_of(model: ir.Model, spec: str | None) -> tuple[str, ir.Objective | None]:
    """The compiler's form of an objective: the file's own when spec is None."""
    if spec is None:
        return ("expr", model.objective) if model.objective else ("makespan", None)
    return spec, None


def best_value(model: ir.Model, objective, horizon: int, trace: list | None = None,
               max_executions: int = 400, seconds: float = 20.0) -> Best:
    store = Store()
    sem = Semantics(model, store, Limits(max_steps=horizon), trace)
    best: Value | None = None
    count = 0
    maximize = objective[0] == "expr" and objective[1].sense == "maximize"
    try:
        for sit in explore(sem, time.monotonic() + seconds):
            count += 1
            best = _better(best, _optimum(store, _objective_lin(sem, sit, objective), maximize), maximize)
            if count >= max_executions:
                return Best(best, count, False)
    except TimeUp:
        return Best(best, count, False)
    return Best(best, count, True)


def _objective_lin(sem: Semantics, sit: Situation, objective) -> Lin:
    kind, obj = objective
    if kind == "makespan":
        return sit.start
    if kind == "actions":
        return Lin.num(sit.length)
    if kind == "none":
        return Lin.num(0)
    return sem.value(obj.expr, {}, sit)


def _optimum(store: Store, lin: Lin, maximize: bool) -> Value:
    if lin.is_const:
        return Value(lin.const, True)
    opt = z3.Optimize()
    opt.add(*store.solver.assertions())
    expr = store.z3(lin)
    handle = opt.maximize(expr) if maximize else opt.minimize(expr)
    assert opt.check() == z3.sat, "a yielded execution has infeasible constraints"
    bound = handle.upper() if maximize else handle.lower()
    text = str(bound)
    if "oo" in text:
        return Value(None, False)
    if "epsilon" not in text:
        return Value(_fraction(bound), True)
    eps = [x for x in _consts(bound) if "epsilon" in str(x)]
    return Value(_fraction(z3.substitute(bound, *[(e, z3.RealVal(0)) for e in eps])), False)


def _better(a: Value | None, b: Value, maximize: bool) -> Value:
    if a is None:
        return b
    if a.value is None or b.value is None:  # unbounded wins
        return a if a.value is None else b
    if a.value == b.value:
        return Value(a.value, a.attained or b.attained)
    return b if (b.value > a.value) == maximize else a


def _fraction(v) -> Fraction:
    v = z3.simplify(v)
    return Fraction(v.numerator_as_long(), v.denominator_as_long()) if z3.is_rational_value(v) else Fraction(v.as_long())


def _consts(e):
    stack, out = [e], []
    while stack:
        x = stack.pop()
        if z3.is_const(x) and not (z3.is_rational_value(x) or z3.is_int_value(x)):
            out.append(x)
        stack.extend(x.children())
    return out


# ---------------------------------------------------------------------------------------------
def is_execution(model: ir.Model, steps: list[tuple[str, tuple[str, ...], Fraction]]) -> bool:
    """Is this timed action sequence an execution of the program? (independent of the checker)"""
    trace = [(n, tuple(args), None) for n, args, _ in steps]
    store = Store()
    sem = Semantics(model, store, Limits(max_steps=len(trace) + 1), trace)
    for sit in explore(sem):
        lins = [a.time for a in sit.actions()]
        fixed = [z3.simplify(store.z3(lin) == z3.RealVal(f"{t.numerator}/{t.denominator}"))
                 for lin, (_, _, t) in zip(lins, steps)]
        solver = z3.Solver()
        solver.add(*store.solver.assertions(), *fixed)
        if solver.check() == z3.sat:
            return True
    return False
