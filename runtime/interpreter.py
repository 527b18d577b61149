"""The reference interpreter: the paper's Do(program, S0, s) by depth-first search, then
chooseTimes (earliest first action, then the next, ...), exactly."""
from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.result import Objective, ObjectiveKind
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.retime import Optimum, better, optimum, value_at
from tgolc.runtime.search import TimeUp, explore
from tgolc.runtime.semantics import Failure, GroundAction, Limits, Semantics, numeric_args, schedule_args, show_action
from tgolc.runtime.store import Store
from tgolc.runtime.trace import Schedule, TimedAction, fmt_time


@dataclass
class Execution:
    actions: list[GroundAction]
    schedule: Schedule
    notes: list[str] = field(default_factory=list)  # e.g. an infimum that a strict inequality leaves unattained
    # the objective's optimum over every time this action sequence allows (None unless asked for):
    # what the compiler optimises, where `schedule.objective` is its value at chooseTimes' times
    best: Optimum | None = None
    derivations: int = 1  # the search's ways to this schedule (see `interpret`)

    def merge(self, other: Execution, objective: Objective) -> None:
        """Another derivation of the same schedule: counted, and its optimum kept if it is better
        (the times it allows may differ, e.g. a branch's test of `now` taken before or after another
        branch's action, though chooseTimes picks the same ones)."""
        self.derivations += 1
        if other.best is not None and (self.best is None or better(other.best, self.best, objective)):
            self.best = other.best


@dataclass
class InterpretResult:
    executions: list[Execution]
    exhausted: bool  # the whole search space was explored (no more executions exist)
    cut: bool  # a search bound cut some branch
    timed_out: bool
    limits: Limits
    seconds: float
    deepest: Failure | None = None  # the failure with the most actions behind it: why there is no execution
    objective: Objective = Objective.makespan()  # what each execution's schedule reports

    @property
    def derivations(self) -> int:
        """The search's derivations behind the executions listed (more than them where several
        derivations give the same schedule)."""
        return sum(ex.derivations for ex in self.executions)

    def best(self) -> tuple[int, Optimum] | None:
        """The execution (1-based) whose times can reach the best objective value, and that value; None
        without executions, without their optima, or for an objective with no value (none, actions:
        the first execution)."""
        found = None
        for i, ex in enumerate(self.executions, 1):
            if ex.best is not None and (found is None or better(ex.best, found[1], self.objective)):
                found = (i, ex.best)
        return found

    def explanation(self) -> str | None:
        """Where the search got furthest and what failed there, with its place and a caret; None if
        nothing failed (or an execution was found, which needs no explanation)."""
        if self.executions or self.deepest is None:
            return None
        why = self.deepest.why
        text = f"the deepest point reached, {_after(self.deepest.sit.actions())}: {why.message}"
        return f"{why.span.location}: {text}\n{why.span.excerpt()}" if why.span is not None else text

    def deepest_json(self) -> dict | None:
        if self.executions or self.deepest is None:
            return None
        why = self.deepest.why
        return {"actions": [_ground(a) for a in self.deepest.sit.actions()], "kind": why.kind, "reason": why.message,
                "at": why.span.location if why.span is not None else None}

    @property
    def status(self) -> str:
        if self.executions:
            return "execution"
        if self.exhausted and not self.cut:
            return "no-execution"
        return "unknown"


def _ground(a: GroundAction) -> str:
    return show_action(a)


def _after(actions: list[GroundAction]) -> str:
    if not actions:
        return "before any action"
    names = [_ground(a) for a in actions]
    shown = names if len(names) <= 6 else [*names[:2], "...", *names[-3:]]
    return f"after {len(names)} action{'s' if len(names) != 1 else ''} ({', '.join(shown)})"


def executions(model: ir.Model, limits: Limits | None = None, deadline: float | None = None,
               sem_out: list | None = None, objective: Objective | None = None,
               optima: bool = False) -> Iterator[Execution]:
    """Every execution in the paper's search order, each with its times chosen. Its schedule reports
    `objective` (default: the program's declaration, else the makespan) at those times; `optima`:
    each also carries the objective's optimum over the times its action sequence allows."""
    goal = objective or Objective.of_model(model)
    store = Store()
    sem = Semantics(model, store, limits or Limits())
    if sem_out is not None:
        sem_out.append(sem)
    for sit in explore(sem, deadline):
        actions = sit.actions()
        # chooseTimes, then the numeric arguments by the same rule (each least, first action first)
        numbers = [x for a in actions for x in numeric_args(a)]
        chosen_all = store.choose_times([a.time for a in actions] + numbers)
        chosen, numbers = chosen_all[:len(actions)], [c.value for c in chosen_all[len(actions):]]
        values = iter(numbers)
        notes = [f"action {i} ({a.name}): the infimum {fmt_time(c.infimum)} of its time is not attained "
                 f"(a strict inequality); chose {fmt_time(c.value)}"
                 for i, (a, c) in enumerate(zip(actions, chosen), 1) if not c.attained and c.infimum is not None]
        timed = [TimedAction(a.name, schedule_args(a, values), c.value) for a, c in zip(actions, chosen)]
        value = _objective_value(model, store, sem, sit, goal, chosen, numbers)
        sched = Schedule(timed, model.path, "execution", (goal.name, value))
        best = optimum(store, sem, sit, goal) if optima and goal.valued else None
        yield Execution(actions, sched, notes, best)


def _objective_value(model: ir.Model, store: Store, sem: Semantics, sit, goal: Objective, chosen,
                     numbers=()) -> Fraction | None:
    """The objective's value when the actions take the chosen times and numeric arguments (none: no value)."""
    if goal.kind is ObjectiveKind.MAKESPAN:
        return chosen[-1].value if chosen else model.start
    if goal.kind is ObjectiveKind.ACTIONS:
        return Fraction(len(chosen))
    if goal.kind is ObjectiveKind.NONE:
        return None
    lin: Lin = sem.value(goal.expr.expr, {}, sit)
    return value_at(store, lin, sit, chosen, numbers)


def interpret(model: ir.Model, *, all: bool = False, limits: Limits | None = None,
              time_limit: float | None = None, objective: Objective | None = None) -> InterpretResult:
    """The first execution (`all`: every one, each with its objective's optimum, so that the best
    compares with the compiler's). `objective`: what to report (default: the program's declaration,
    else the makespan).

    Under `all` each distinct schedule (the actions with the arguments and times chooseTimes gives
    them: the ground situation the paper's query answers) is listed once, at its first derivation in
    search order, with the best optimum over the derivations that give it: the search derives one
    schedule in several ways where a concurrent branch's test can come before or after another
    branch's action (ConGolog's tests are steps), and each way may allow other times."""
    goal = objective or Objective.of_model(model)
    limits = limits or Limits()
    start = time.monotonic()
    deadline = start + time_limit if time_limit else None
    found: list[Execution] = []
    holder: list[Semantics] = []
    exhausted = timed_out = False
    try:
        index: dict[tuple, Execution] = {}
        for ex in executions(model, limits, deadline, holder, goal, optima=all):
            if not all:
                found.append(ex)
                break
            key = tuple((a.name, a.args, a.time) for a in ex.schedule.actions)
            if key in index:
                index[key].merge(ex, goal)
            else:
                index[key] = ex
                found.append(ex)
        else:
            exhausted = True
    except TimeUp:
        timed_out = True
    sem = holder[0] if holder else None
    return InterpretResult(found, exhausted, sem.cut if sem else False, timed_out, limits, time.monotonic() - start,
                           sem.deepest if sem else None, goal)
