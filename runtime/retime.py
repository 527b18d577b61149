"""Exact times for an action sequence chosen by the compiler: the program's own constraints for
that sequence, solved exactly, with the objective's optimum fixed and then the paper's chooseTimes."""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import z3

from compiler.semantics import ir
from compiler.semantics.linear import Lin
from runtime.search import explore
from runtime.semantics import Limits, Semantics, Situation
from runtime.store import Store, _fraction
from runtime.trace import Schedule, TimedAction


@dataclass
class Retimed:
    schedule: Schedule
    objective: Fraction | None


def retime(model: ir.Model, actions: list[tuple[str, tuple[str, ...]]], objective: tuple[str, ir.Objective | None],
           program: str) -> Retimed | None:
    """None when no branch of the program performs this sequence (then the compiler is wrong)."""
    trace = [(name, args, None) for name, args in actions]
    best: tuple | None = None
    store = Store()
    sem = Semantics(model, store, Limits(max_steps=len(trace) + 1), trace)
    for sit in explore(sem):
        value, fixed = _optimum(store, sem, sit, objective)
        if value is not None or best is None:
            better = best is None or (value is not None and (best[0] is None or _better(value, best[0], objective)))
            if better:
                times = store.choose_times_with([a.time for a in sit.actions()], fixed)
                best = (value, times, sit)
    if best is None:
        return None
    value, times, sit = best
    timed = [TimedAction(a.name, tuple(map(str, a.args)), t.value) for a, t in zip(sit.actions(), times)]
    name = objective[0] if objective[0] != "expr" else objective[1].sense
    if objective[0] == "makespan":
        value = timed[-1].time if timed else model.start
    if objective[0] == "actions":
        value = Fraction(len(timed))
    return Retimed(Schedule(timed, program, "", (name, value)), value)


def _better(a, b, objective) -> bool:
    kind, obj = objective
    if kind == "expr" and obj.sense == "maximize":
        return a > b
    return a < b


def _optimum(store: Store, sem: Semantics, sit: Situation, objective):
    """The exact optimum of the objective on this branch, and the constraint that fixes it."""
    kind, obj = objective
    if kind in ("none", "actions"):
        return None, []
    lin = sit.start if kind == "makespan" else sem.value(obj.expr, {}, sit)
    if lin.is_const:
        return lin.const, []
    opt = z3.Optimize()
    opt.add(*store.solver.assertions())
    expr = store.z3(lin)
    h = opt.minimize(expr) if kind == "makespan" or obj.sense == "minimize" else opt.maximize(expr)
    if opt.check() != z3.sat:
        return None, []
    text = str(h.value())
    if "oo" in text or "epsilon" in text:
        return None, []
    value = _fraction(h.value())
    return value, [expr == z3.RealVal(f"{value.numerator}/{value.denominator}")]
