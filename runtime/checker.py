"""The trace checker: is a timed action sequence an execution of the program from S0?

It runs the same semantics as the interpreter, restricted to the given actions and times, and on
failure names the first action that no branch of the program could match, and why.
"""
from __future__ import annotations

from dataclasses import dataclass

from tgolc.compiler.errors import ExecutionError
from tgolc.compiler.semantics import ir
from tgolc.runtime.search import Hints, explore
from tgolc.runtime.semantics import Limits, Semantics, Why
from tgolc.runtime.store import Store
from tgolc.runtime.trace import Schedule, TimedAction, parse_number

# at the same depth, the more specific explanation wins
_PRIORITY = ["time", "precondition", "constraint", "finished-early", "unfinished", "mismatch", "test", "limit"]


@dataclass
class CheckResult:
    valid: bool
    reason: str | None = None
    kind: str | None = None
    index: int | None = None  # 1-based index of the first action that cannot be matched (None: the end)
    action: TimedAction | None = None
    span: object = None

    def render(self) -> str:
        if self.valid:
            return "valid: the schedule is an execution of the program"
        where = f"action {self.index} ({self.action})" if self.action is not None else "the end of the schedule"
        loc = f"\n    at {self.span.location}\n{self.span.excerpt()}" if self.span is not None else ""
        return f"invalid at {where}: {self.reason}{loc}"


def check_schedule(model: ir.Model, schedule: Schedule, limits: Limits | None = None,
                   deadline: float | None = None) -> CheckResult:
    """`deadline` (on time.monotonic()'s clock): past it, runtime.search.TimeUp is raised."""
    bad = _unknown_action(model, schedule)
    result = _run(model, schedule, limits, deadline)
    if bad is not None and not result.valid and (result.index is None or bad.index <= result.index):
        return bad  # the schedule is fine up to an action the program does not even have
    return result


def _run(model: ir.Model, schedule: Schedule, limits: Limits | None, deadline: float | None = None) -> CheckResult:
    trace = [(a.name, a.args, a.time) for a in schedule.actions]
    limits = limits or Limits(max_steps=len(trace) + 1)
    if schedule.derivation is not None and _follows(model, trace, limits, schedule.derivation, deadline, schedule.hints):
        return CheckResult(True)
    sem = Semantics(model, Store(), limits, trace)
    for _ in explore(sem, deadline):
        return CheckResult(True)
    if not sem.failures:
        return CheckResult(False, "the program has no execution at all", "test", 1 if trace else None,
                           schedule.actions[0] if trace else None)
    depth = max(d for d, _ in sem.failures)
    at_depth = [w for d, w in sem.failures if d == depth]
    why: Why = min(at_depth, key=lambda w: _PRIORITY.index(w.kind))
    index = depth + 1 if depth < len(trace) else None
    action = schedule.actions[depth] if depth < len(trace) else None
    return CheckResult(False, why.message, why.kind, index, action, why.span)


def _follows(model: ir.Model, trace: list, limits: Limits, derivation: tuple[int, ...], deadline: float | None,
             hints: tuple | None = None) -> bool:
    """Does the given derivation perform the schedule? The same semantics and the same exact constraints
    as the search, along one path: a path that reaches the end is an execution of the schedule whoever
    proposed it; one that does not proves nothing (the search decides). An error of the semantics on the
    way (an effect condition it cannot decide, ...) proves nothing either: the search, which may never
    take that path, decides. `hints`: the bindings the derivation was recorded under (Schedule.hints)."""
    sem = Semantics(model, Store(), limits, trace, guided=True)  # as the re-timing recorded it
    try:
        along = Hints(hints, model) if hints is not None else None
        return next(explore(sem, deadline, follow=derivation, hints=along), None) is not None
    except ExecutionError:
        return False


def _unknown_action(model: ir.Model, schedule: Schedule) -> CheckResult | None:
    names: dict[str, set[str]] = {}  # sort -> its objects as the schedule writes them
    for i, a in enumerate(schedule.actions, 1):
        act = model.actions.get(a.name)
        if act is None:
            return CheckResult(False, f"`{a.name}` is not an action of the program", "mismatch", i, a)
        if len(a.args) != len(act.params):
            return CheckResult(False, f"`{a.name}` takes {len(act.params)} arguments besides the time, given {len(a.args)}",
                               "mismatch", i, a)
        for x, p in zip(a.args, act.params):
            if p.sort == ir.NUMBER:
                if parse_number(x) is None:
                    return CheckResult(False, f"`{x}` is not a number (the argument `{p.name}` of {a.name})", "mismatch", i, a)
                continue
            if p.sort not in names:
                names[p.sort] = {str(o) for o in model.domain(p.sort)}
            if x not in names[p.sort]:
                return CheckResult(False, f"`{x}` is not an object of sort {p.sort}", "mismatch", i, a)
    return None
