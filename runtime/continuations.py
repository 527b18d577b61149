"""Continuations of an executed prefix: what the program can still do after what has happened.

In: a model and the executed actions with their observed times. Out, from the reference semantics
(`LabelledSemantics` with an open end, runtime/timeline.py):
  * `replan`: the best continuation by depth-first branch and bound (for makespan every further
    action must come before the best end found so far; other objectives enumerate), or, when no
    continuation exists, the constraints that cut the branches (`Reason`s: which test, which
    window, after which actions);
  * `can_do`: whether the program can perform these actions at all (times free), and if not why;
  * `check_given_prefix`: is prefix + rest an execution, the prefix taken as what happened
    (deviations from the program's durations included), the rest checked the checker's way.
`best_continuation` asks the compiler's MILP with the prefix fixed first (compiler.api.continue_model)
and uses this search when the MILP cannot answer and to explain failures.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass
from fractions import Fraction
from typing import Protocol

import z3
from tgolc.compiler.result import Objective, ObjectiveKind, Status
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.checker import _PRIORITY, CheckResult, check_schedule
from tgolc.runtime.search import TimeUp, explore
from tgolc.runtime.semantics import GroundAction, Why
from tgolc.runtime.store import _fraction
from tgolc.runtime.timeline import (
    Deviation,
    Failure,
    Label,
    LabelledSemantics,
    LabelledStore,
    LabelledWhy,
    ReachedEnd,
    Step,
    Tagged,
    objective_value,
    sense,
)
from tgolc.runtime.trace import Schedule, TimedAction


@dataclass
class Reason:
    """A constraint that cuts continuations: its label, how many it cut, and one of them."""

    label: Label
    count: int
    example: list[GroundAction]  # the actions after the prefix on one branch cut there

    def render(self, prefix_length: int) -> str:
        after = [_show(a) for a in self.example[prefix_length:]]
        path = "right away" if not after else "after " + _abbreviate(after)
        what = self.label.what
        subject = f"{what} can no longer be met" if self.label.kind == "test" and what else \
            f"{self.label.describe()} can no longer hold"
        where = f" (the test at {self.label.span.location})" if self.label.kind == "test" and what and self.label.span else ""
        many = f"; {self.count} continuations end there" if self.count > 1 else ""
        return f"{subject}{where}: {path}{many}"


@dataclass
class Replanned:
    steps: list[Step]  # the whole sequence: the prefix and the continuation
    objective: Fraction | None
    deviations: dict[int, Deviation]
    proven: bool  # the search was complete: no better continuation exists
    planner: str = "search"  # which found it: "milp" (compiler.api.continue_model) or "search" (`replan`)
    milp_note: str = ""  # why the MILP did not answer, when the search did


@dataclass
class NoContinuation:
    reasons: list[Reason]
    complete: bool  # the search was complete (else it was cut by its time limit)
    structural: Why | None = None  # when no time constraint was involved: the deepest other failure


@dataclass
class Search:
    time_limit: float = 10.0
    max_extra: int = 200  # most actions after the prefix
    explain_limit: int = 5  # most reasons reported
    # re-plan with this first (the interpreter's search explains failures): the compiler's MILP of every
    # continuation, `tgolc.compiler.api.continue_model`, injected by the caller (the runtime does not
    # import the compiler); None: the interpreter's search alone
    planner: Planner | None = None


class Planner(Protocol):
    """The best continuation of an executed prefix, untimed (compiler.api.continue_model's signature)."""

    def __call__(self, model: ir.Model, executed: list, objective: tuple, *, time_limit: float | None,
                 max_actions: int | None): ...


def best_continuation(model: ir.Model, executed: list[TimedAction], objective: tuple | None,
                      options: Search | None = None) -> Replanned | NoContinuation:
    """The best continuation of what happened: the MILP with the executed prefix fixed
    (`options.planner`, compiler.api.continue_model), one solve over every continuation; the interpreter's
    branch and bound (`replan`) when the MILP does not model the prefix or stops without an
    answer, and to name the constraints that cut every branch when there is no continuation."""
    options = options or Search()
    if options.planner is None:
        return replan(model, executed, objective, options)
    found = options.planner(model, executed, Objective.of(objective), time_limit=options.time_limit,
                           max_actions=options.max_extra)
    if found.steps is not None:
        return Replanned(found.steps, None, {}, found.status == Status.OPTIMAL and found.provably_bounded, "milp")
    searched = replan(model, executed, objective, options)  # for the reasons too; it is the judge
    if found.status == Status.INFEASIBLE and found.provably_bounded:
        if isinstance(searched, NoContinuation):
            searched.complete = True  # the MILP proved it even if the search ran out of time
    elif isinstance(searched, Replanned):  # the MILP does not model this prefix (unsupported) or stopped
        searched.milp_note = found.message or str(found.status)
    return searched


def replan(model: ir.Model, executed: list[TimedAction], objective: tuple | None,
           options: Search | None = None) -> Replanned | NoContinuation:
    options = options or Search()
    steps = [(a.name, a.args) for a in executed]
    store = LabelledStore()
    sem = LabelledSemantics(model, store, steps, observed={k: a.time for k, a in enumerate(executed)},
                            open_end=True, max_extra=options.max_extra)
    best: Replanned | None = None
    deadline = _time.monotonic() + options.time_limit
    complete = True
    try:
        for sit in explore(sem, deadline):
            value = _optimum(store, objective_value(sem, sit, objective), sense(objective))
            if best is None or _better(value, best.objective, sense(objective)):
                done = _concrete_steps(store, sit.actions(), executed, objective_value(sem, sit, objective),
                                       sense(objective))
                best = Replanned(done, value, {k: d for k, d in sem.deviations.items() if k < len(steps)}, False)
                if sense(objective) is None:
                    break
                if Objective.of(objective).kind == ObjectiveKind.MAKESPAN and value is not None:
                    sem.bound = value
    except TimeUp:
        complete = False
    if best is not None:
        best.proven = complete and sense(objective) is not None and not sem.cut
        return best
    return NoContinuation(_reasons(sem, len(steps), options.explain_limit), complete and not sem.cut, _structural(sem))


def _concrete_steps(store: LabelledStore, actions: list[GroundAction], executed: list[TimedAction], lin,
                    direction: str | None) -> list[Step]:
    """A branch's actions as steps with every numeric argument a number: an executed action's as
    observed; a continuation's argument over unknowns (a pi over the reals) the value that one model
    of the branch's constraints gives it, a model at the objective's optimum where there is one (the
    monitor then times the rest with these arguments fixed, and the optimum's times still fit them)."""
    steps = [(a.name, executed[k].args if k < len(executed) else tuple(map(str, a.args))) for k, a in enumerate(actions)]
    open_args = [(k, i) for k, a in enumerate(actions) if k >= len(executed)
                 for i, x in enumerate(a.args) if isinstance(x, Lin) and not x.is_const]
    if not open_args:
        return steps
    opt = z3.Optimize()
    opt.add(*store.solver.assertions())
    if lin is not None and direction is not None and not lin.is_const:
        opt.minimize(store.z3(lin)) if direction == "min" else opt.maximize(store.z3(lin))
    if opt.check() != z3.sat:  # cannot happen: the search yields satisfiable branches only
        raise AssertionError("a branch of the search has no model")
    m = opt.model()
    for k, i in open_args:
        args = list(steps[k][1])
        args[i] = str(_fraction(m.eval(store.z3(actions[k].args[i]), model_completion=True)))
        steps[k] = (steps[k][0], tuple(args))
    return steps


def _optimum(store: LabelledStore, lin, direction: str | None) -> Fraction | None:
    """The exact optimum of the objective on the current branch (None: no objective, or unbounded)."""
    if lin is None or direction is None:
        return None
    if lin.is_const:
        return lin.const
    opt = z3.Optimize()
    opt.add(*store.solver.assertions())
    expr = store.z3(lin)
    h = opt.minimize(expr) if direction == "min" else opt.maximize(expr)
    if opt.check() != z3.sat:
        return None
    bound = h.lower() if direction == "min" else h.upper()
    if "oo" in str(bound) or "epsilon" in str(bound):
        return None
    return _fraction(bound)


def _better(value, than, direction) -> bool:
    if than is None:
        return value is not None
    if value is None:
        return False
    return value < than if direction == "min" else value > than


# ---------------------------------------------------------------------------------------------
def _reasons(sem: LabelledSemantics, executed: int, limit: int) -> list[Reason]:
    """The distinct constraints that cut branches after everything that happened (branches cut
    inside the prefix are ways the program could have gone but did not), the most frequent first."""
    groups: dict[tuple, Reason] = {}
    after = [f for f in sem.labelled_failures if len(f.path) >= executed]
    for f in after[:2000]:
        for label in _blame(f):
            key = (label.kind, label.span.location if label.span else None, label.what)
            if key in groups:
                groups[key].count += 1
            else:
                groups[key] = Reason(label, 1, f.path)
    ranked = sorted(groups.values(), key=lambda r: (r.label.kind != "test", -r.count))
    return ranked[:limit]


def _blame(f: Failure) -> list[Label]:
    """The failing test itself, or (for a failure at an action) the tests in an unsat core."""
    if isinstance(f.why, LabelledWhy) and f.why.label is not None:
        return [f.why.label]
    core = _core(f.constraints)
    tests = [label for label in core if label.kind == "test"]
    return tests or core[:1]


def _core(constraints) -> list[Label]:
    """The labels of an unsat core of these constraints (empty if they are satisfiable)."""
    solver = z3.Solver()
    lits, labels = [], []
    for i, c in enumerate(constraints):
        if isinstance(c, Tagged):
            lit = z3.Bool(f"c{i}")
            solver.add(z3.Implies(lit, _z3(c)))
            lits.append(lit)
            labels.append(c.label)
    if solver.check(*lits) != z3.unsat:
        return []
    core = {str(x) for x in solver.unsat_core()}
    return [label for lit, label in zip(lits, labels) if str(lit) in core]


def _z3(c):
    lin, op = c
    e = z3.RealVal(f"{lin.const.numerator}/{lin.const.denominator}")
    for k, v in lin.coeffs.items():
        e = e + z3.RealVal(f"{v.numerator}/{v.denominator}") * z3.Real(f"v{k}")
    return {"<=": e <= 0, "<": e < 0, "=": e == 0, "!=": e != 0}[op]


def _structural(sem: LabelledSemantics) -> Why | None:
    if not sem.failures:
        return None
    depth = max(d for d, _ in sem.failures)
    return min((w for d, w in sem.failures if d == depth), key=lambda w: _PRIORITY.index(w.kind))


# ---------------------------------------------------------------------------------------------
def can_do(model: ir.Model, executed: list[TimedAction], step: Step) -> Why | None:
    """None when some branch of the program performs the executed actions at their observed
    times and then this action (at some time); else why not."""
    steps = [(a.name, a.args) for a in executed] + [step]
    sem = LabelledSemantics(model, LabelledStore(), steps, observed={k: a.time for k, a in enumerate(executed)},
                            open_end=True, max_extra=1, stop_at_end=True)
    try:
        for _ in explore(sem):  # a branch that performed every step (the last one may be the world's) and ended
            return None
    except ReachedEnd:
        return None
    if sem.reached_end:
        return None
    return _structural(sem) or Why("test", "the program has no execution that starts this way", None)


def check_given_prefix(model: ir.Model, executed: list[TimedAction], rest: list[TimedAction]) -> CheckResult:
    """Is executed + rest an execution, the executed prefix taken as what happened?"""
    full = Schedule(list(executed) + list(rest), model.path)
    plain = check_schedule(model, full)
    if plain.valid:
        return plain
    steps = [(a.name, a.args) for a in full.actions]
    n = len(executed)
    sem = LabelledSemantics(model, LabelledStore(), steps, observed={k: a.time for k, a in enumerate(executed)},
                            fixed={n + k: a.time for k, a in enumerate(rest)})
    for _ in explore(sem):
        return CheckResult(True, f"valid given the executed prefix ({len(sem.deviations)} deviation(s) from the program's times)")
    return plain


def _show(a: GroundAction) -> str:
    return f"{a.name}({', '.join(map(str, a.args))})" if a.args else a.name


def _abbreviate(items: list[str], keep: int = 3) -> str:
    if len(items) <= 2 * keep + 1:
        return ", ".join(items)
    return ", ".join(items[:keep]) + f", ... ({len(items) - 2 * keep} more), " + ", ".join(items[-keep:])
