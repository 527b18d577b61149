"""Exact times for an action sequence chosen by the compiler: the program's own constraints for
that sequence, solved exactly, with the objective's optimum fixed and then the paper's chooseTimes."""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Constraint, Lin, constraint
from tgolc.runtime.lp import certified_minimum
from tgolc.runtime.search import Hints, explore
from tgolc.runtime.semantics import Limits, Semantics, Situation, numeric_args, schedule_args
from tgolc.runtime.store import Bound, Store, _epsilons, _fraction
from tgolc.runtime.trace import Schedule, TimedAction


@dataclass
class Retimed:
    schedule: Schedule
    objective: Fraction | None  # the schedule's objective value
    # False: for this action sequence the objective's optimum is not attained. A strict inequality
    # leaves its infimum (its supremum, when maximising) open, or the objective is unbounded; the
    # schedule then only comes near `bound` (within 1, or within a width the constraints leave).
    attained: bool = True
    bound: Fraction | None = None  # the optimum, or the open infimum/supremum; None: unbounded or no objective
    # True: timed along the compiler's hinted bindings only (retime's `hints`), the best of those branches; a
    # caller that needs the best of every branch (the value differs from the solver's) times it again without
    hinted: bool = False


@dataclass
class Optimum:
    """The objective on one branch: its optimum or open bound, and the constraints that fix the value
    the schedule takes (the optimum, or a value near the open bound)."""

    bound: Fraction | None
    attained: bool
    fixed: list[Constraint]
    value: Fraction | None = None  # the value `fixed` gives the objective


def retime(model: ir.Model, actions: list[tuple[str, tuple[str, ...]]], objective: tuple[str, ir.Objective | None],
           program: str, deadline: float | None = None, hints=None, guided: bool = True) -> Retimed | None:
    """None when no branch of the program performs this sequence (then the compiler is wrong).
    `deadline` (on time.monotonic()'s clock): past it, runtime.search.TimeUp is raised. `hints`: the
    objects the compiler's answer binds typed `pi` variables to (per action, runtime.search.Hints): only
    the branches with those bindings are timed, the best of them if one attains its optimum (then
    `Retimed.hinted`); else, or with no hints, every branch that performs the sequence. `guided`: the
    search prunes the branches whose next action cannot be the sequence's (runtime/semantics.py,
    `Semantics.next_given`; the same branches, found sooner: False only to compare)."""
    trace = [(name, args, None) for name, args in actions]
    if hints is not None and any(hints):
        found = _best(model, trace, objective, deadline, Hints(hints, model), guided)
        if found is not None and found[0][0].attained:
            return _retimed(model, objective, program, *found, hints=tuple(hints))
    found = _best(model, trace, objective, deadline, None, guided)
    return None if found is None else _retimed(model, objective, program, *found, hints=None)


def _best(model: ir.Model, trace: list, objective, deadline: float | None, hints: Hints | None,
          guided: bool) -> tuple | None:
    """The best branch performing the trace (among those with the hinted bindings), or None: ((its
    Optimum, the chosen times, its final situation, the numeric arguments' values, its derivation),
    the store and the semantics that found it)."""
    best: tuple | None = None
    store = Store()
    sem = Semantics(model, store, Limits(max_steps=len(trace) + 1), trace, guided=guided)
    path: list[int] = []
    for sit in explore(sem, deadline, record=path, hints=hints):
        opt = optimum(store, sem, sit, objective)
        if best is None or better(opt, best[0], objective):
            actions = sit.actions()
            numbers = [x for a in actions for x in numeric_args(a)]
            chosen = store.choose_times_with([a.time for a in actions] + numbers, opt.fixed)
            best = (opt, chosen[:len(actions)], sit, [c.value for c in chosen[len(actions):]], tuple(path))
    return None if best is None else (best, store, sem)


def _retimed(model: ir.Model, objective, program: str, best: tuple, store: Store, sem: Semantics, *,
             hints: tuple | None) -> Retimed:
    opt, times, sit, numbers, derivation = best
    values = iter(numbers)
    timed = [TimedAction(a.name, schedule_args(a, values), t.value) for a, t in zip(sit.actions(), times)]
    name = objective[0] if objective[0] != "expr" else objective[1].sense
    value = opt.value
    if objective[0] == "makespan":
        value = timed[-1].time if timed else model.start
    if objective[0] == "actions":
        value = Fraction(len(timed))
    if objective[0] == "expr" and value is None:  # unbounded: the value chooseTimes' times give it
        value = value_at(store, sem.value(objective[1].expr, {}, sit), sit, times, numbers)
    schedule = Schedule(timed, program, "", (name, value), derivation=derivation, hints=hints)
    return Retimed(schedule, value, opt.attained, opt.bound, hints is not None)


def _maximize(objective) -> bool:
    kind, obj = objective
    return kind == "expr" and obj.sense == "maximize"


def better(a: Optimum, b: Optimum, objective) -> bool:
    """Is branch a's optimum better than branch b's? An open bound loses to the same bound attained;
    unbounded beats every bound; without an objective the first branch stays."""
    if objective[0] in ("none", "actions"):
        return False
    a_unbounded, b_unbounded = a.bound is None and not a.attained, b.bound is None and not b.attained
    if a_unbounded or b_unbounded:
        return a_unbounded and not b_unbounded
    if a.bound is None or b.bound is None:  # no value at all (an infeasible branch): the other wins
        return b.bound is None and a.bound is not None
    if a.bound != b.bound:
        return a.bound > b.bound if _maximize(objective) else a.bound < b.bound
    return a.attained and not b.attained


def optimum(store: Store, sem: Semantics, sit: Situation, objective) -> Optimum:
    """The exact optimum of the objective on this branch (or its open bound), and the rows fixing it.
    The store's shortest paths give it when the objective is one point in time (the makespan) and
    every constraint a difference; else one certified LP; else (an open bound, a `!=`) z3's Optimize."""
    kind, obj = objective
    if kind in ("none", "actions"):
        return Optimum(None, True, [])
    lin = sit.start if kind == "makespan" else sem.value(obj.expr, {}, sit)
    if lin.is_const:
        return Optimum(lin.const, True, [], lin.const)
    maximize = _maximize(objective)
    bound = store.bound(lin, maximize)
    if bound is None:
        bound = _lp_bound(store, lin, maximize)
    if bound is None:
        bound = _z3_bound(store, lin, maximize)
        if bound is None:  # cannot happen: explore yields feasible branches only
            return Optimum(None, True, [])
    if bound.value is None:
        return Optimum(None, False, [])
    if bound.attained:
        return Optimum(bound.value, True, [_fix(lin, bound.value)], bound.value)
    near = _near(store, lin, bound.value, -1 if maximize else 1)
    return Optimum(bound.value, False, [] if near is None else [_fix(lin, near)], near)


def _lp_bound(store: Store, lin: Lin, maximize: bool) -> Bound | None:
    """The optimum by one HiGHS LP with an exact certificate (runtime/lp.py); None if unproved."""
    least = certified_minimum(store.rows(), -lin if maximize else lin)
    if least is None:
        return None
    return Bound(-least.value if maximize else least.value, True)


def _z3_bound(store: Store, lin: Lin, maximize: bool) -> Bound | None:
    import z3  # the fallback only: a compile whose re-timing the graph or the LP decides never loads it
    opt = z3.Optimize()
    opt.add(*store.solver.assertions())
    expr = store.z3(lin)
    handle = opt.maximize(expr) if maximize else opt.minimize(expr)
    if opt.check() != z3.sat:
        return None
    limit = handle.upper() if maximize else handle.lower()
    text = str(limit)
    if "oo" in text:
        return Bound(None, False)
    if "epsilon" not in text:
        return Bound(_fraction(limit), True)
    return Bound(_fraction(z3.substitute(limit, *[(e, z3.RealVal(0)) for e in _epsilons(limit)])), False)


def _fix(lin: Lin, value: Fraction) -> Constraint:
    return constraint(lin, "=", Lin.num(value))


def _near(store: Store, lin: Lin, bound: Fraction, direction: int) -> Fraction | None:
    """The first of bound + 1, bound + 1/2, bound + 1/4, ... (minus, when maximising) that the branch
    allows: a schedule that comes near an open bound (as chooseTimes does for an open time)."""
    delta = Fraction(1)
    for _ in range(200):
        candidate = bound + direction * delta
        if store.feasible_with([_fix(lin, candidate)]):
            return candidate
        delta /= 2
    return None


def value_at(store: Store, lin: Lin, sit: Situation, times, numbers=()) -> Fraction | None:
    """The objective's value when the actions take these times and their numeric arguments these
    values (in order; None if they do not fix it)."""
    if lin.is_const:
        return lin.const
    import z3
    solver = z3.Solver()
    solver.add(*store.solver.assertions())
    solver.add(*[store.z3(a.time) == _real(t.value) for a, t in zip(sit.actions(), times)])
    solver.add(*[store.z3(x) == _real(v) for x, v in zip([x for a in sit.actions() for x in numeric_args(a)], numbers)])
    if solver.check() != z3.sat:
        return None
    return _fraction(solver.model().eval(store.z3(lin), model_completion=True))


def _real(value: Fraction):
    import z3
    return z3.RealVal(f"{value.numerator}/{value.denominator}")
