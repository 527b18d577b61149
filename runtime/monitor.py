"""The execution monitor of Reiter's Section 7: leave the times free, sense each action's actual
time, add it, recompute the rest of the schedule, or fail when no continuation exists.

In: a model, a schedule to execute, and observed occurrences one at a time. Out, after each, an
`Update`:
  * on-schedule   the action happened when planned: the rest stands;
  * retimed       the same action sequence still fits: its rest re-timed exactly (an LP over the
                  timeline's constraints, runtime/timing.py: no search, milliseconds);
  * replanned     it does not fit, or the robot did something else the program allows, or the
                  world performed an exogenous action (declared `exogenous action`; its effects
                  apply, and the program goes on from the situation it leaves): a new
                  continuation from everything that happened (runtime/continuations.py);
  * failed        no continuation exists: the constraints that can no longer be met, by name;
  * rejected      the observation contradicts the program (an action it cannot do there, time
                  going backwards): a reason, and nothing changes.
An observed time that differs from a time the program had fixed from earlier times alone (the
robot took longer than travelTime says) is a *deviation*: accepted, reported, and the program
continues from what happened (runtime/timeline.py explains the rule).

    monitor = Monitor(model, schedule)
    update = monitor.observe("endGo", ("office(bill)", "cm"), Fraction(123))
    update.status, update.rest        # 'retimed', [TimedAction(...), ...]
"""
from __future__ import annotations

import re
import time as _time
from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.errors import MonitorError, ScheduleFormatError
from tgolc.compiler.result import Objective, ObjectiveKind
from tgolc.compiler.semantics import ir
from tgolc.compiler.source import SourceFile, Span
from tgolc.runtime.checker import CheckResult, check_schedule
from tgolc.runtime.continuations import NoContinuation, Replanned, Search, best_continuation, can_do, check_given_prefix
from tgolc.runtime.timeline import Deviation, Step, build_timeline, sense
from tgolc.runtime.timing import BranchTimes, Chosen, Facts
from tgolc.runtime.trace import Schedule, TimedAction, fmt_time, parse_number, parse_time

POLICIES = ("earliest", "latest", "robust")


@dataclass(frozen=True)
class Observation:
    name: str
    args: tuple[str, ...]
    time: Fraction

    @property
    def step(self) -> Step:
        return (self.name, self.args)

    def action(self) -> TimedAction:
        return TimedAction(self.name, self.args, self.time)

    def __str__(self) -> str:
        shown = f"{self.name}({', '.join(self.args)})" if self.args else self.name
        return f"{shown} at {fmt_time(self.time)}"


@dataclass
class Update:
    status: str  # on-schedule | retimed | replanned | failed | rejected
    observation: Observation | None
    message: str
    rest: list[TimedAction] = field(default_factory=list)
    deviation: Deviation | None = None
    reasons: list[str] = field(default_factory=list)
    objective: tuple[str, Fraction | None] | None = None
    verdict: CheckResult | None = None
    seconds: float = 0.0
    executed: int = 0  # actions executed after this update
    planner: str | None = None  # replanned: which found the continuation, "milp" or "search"


@dataclass
class _Track:
    """One branch of the current plan and what has happened on it."""

    times: BranchTimes
    facts: Facts


class Monitor:
    def __init__(self, model: ir.Model, schedule: Schedule, *, objective: tuple | None = None,
                 times: str = "earliest", search: Search | None = None, check: str = "replan"):
        if times not in POLICIES:
            raise MonitorError(f"unknown --times {times!r}", hint=f"use one of {', '.join(POLICIES)}")
        self.model = model
        self.objective = Objective.of(objective)
        self.policy = times
        self.search = search or Search()
        self.check = check  # "always" | "replan" | "never": which new schedules the checker re-checks
        verdict = check_schedule(model, schedule)
        if not verdict.valid:
            raise MonitorError(f"the schedule is not an execution of the program: {verdict.render()}")
        self.executed: list[TimedAction] = []
        self.failed = False
        self.failure = ""  # why it failed, when it has: no continuation, or none found within the limits
        self._value = schedule.objective[1] if schedule.objective else None  # for minimize/maximize
        self.plan(list(schedule.actions))

    # ------------------------------------------------------------- state
    def plan(self, actions: list[TimedAction], facts: Facts | None = None) -> None:
        self.steps: list[Step] = [(a.name, self.canonical(a.name, a.args)) for a in actions]
        timeline = build_timeline(self.model, self.steps, self.objective)
        direction = sense(self.objective)
        self.tracks = [_Track(BranchTimes(b, direction), facts or Facts()) for b in timeline.branches]
        for t in self.tracks:  # build the LP and warm the solver now, not on the first observation
            t.times.lp()
            t.times.feasible(t.facts)
        self.rest = actions[len(self.executed):]

    @property
    def schedule(self) -> Schedule:
        """What happened, then what is planned."""
        return Schedule(self.executed + self.rest, self.model.path, "monitored", self.objective_value())

    def objective_value(self) -> tuple[str, Fraction | None]:
        name = self.objective.name
        everything = self.executed + self.rest
        if self.objective.kind == ObjectiveKind.MAKESPAN:
            return name, everything[-1].time if everything else self.model.start
        if self.objective.kind == ObjectiveKind.ACTIONS:
            return name, Fraction(len(everything))
        return name, self._value

    # ------------------------------------------------------------- observations
    def observe_line(self, line: str, lineno: int = 1, where: str = "<stdin>") -> Update | None:
        """One line as read from a stream, its newline included: None for a blank or comment line
        (`# ...`). A line without its newline is the last one and may have been cut short (`... 8`
        at the end of a file may be the start of `... 80`): it is rejected, never acted upon."""
        text = line.split("#", 1)[0].strip()
        if not text:
            return None
        if not line.endswith("\n"):
            end = len(line.rstrip())
            e = MonitorError("the last line has no newline at its end, so it may have been cut short; it is not acted upon",
                             _span(line, lineno, where, end, end + 1), hint="end every observation with a newline")
            return Update("rejected", None, e.render(), self.rest, executed=len(self.executed))
        return self.observe_text(text, lineno, where)

    def observe_text(self, line: str, lineno: int = 1, where: str = "<stdin>") -> Update:
        try:
            obs = parse_observation(line, lineno, where)
        except MonitorError as e:
            return Update("rejected", None, e.render(), self.rest, executed=len(self.executed))
        return self.observe(obs.name, obs.args, obs.time)

    def observe(self, name: str, args: tuple[str, ...], time: Fraction) -> Update:
        start = _time.monotonic()
        obs = Observation(name, self.canonical(name, tuple(_normal(a) for a in args)), Fraction(time))
        update = self._observe(obs)
        update.seconds = _time.monotonic() - start
        update.executed = len(self.executed)
        if update.status != "rejected":
            update.objective = self.objective_value()
        return update

    def canonical(self, name: str, args: tuple[str, ...]) -> tuple[str, ...]:
        """The numeric arguments as exact numbers, written one way: `3.0`, `6/2` and `3` are one number,
        `3` (as a schedule writes it); the others as they are (reject_reason judges them)."""
        act = self.model.actions.get(name)
        if act is None or len(args) != len(act.params):
            return args
        return tuple(fmt_time(v) if p.sort == ir.NUMBER and (v := parse_number(x)) is not None else x
                     for x, p in zip(args, act.params))

    def _observe(self, obs: Observation) -> Update:
        problem = self.reject_reason(obs)
        if problem is not None:
            return Update("rejected", obs, problem, self.rest)
        k = len(self.executed)
        if not self.failed and self.rest and self.steps[k] == obs.step:  # the planned action
            if self.rest[0].time == obs.time:
                return self.on_schedule(k, obs)
            return self.retime(k, obs) or self.replan(obs, *self.conflict(k, obs))
        why = can_do(self.model, self.executed, obs.step)
        if why is not None:
            return Update("rejected", obs, why.message, self.rest)
        if self.model.actions[obs.name].exogenous:  # the world acted: the program goes on from what it did
            return self.replan(obs, f"the world performed {obs.name}, an exogenous action", "")
        return self.replan(obs, self.elsewhere(k), "")

    def conflict(self, k: int, obs: Observation) -> tuple[str, str]:
        """Why the planned sequence no longer fits (its first constraint that cannot hold), and a
        note on the observation's deviation if it is one."""
        t = self.tracks[0] if self.tracks else None
        if t is None:
            return "the plan no longer fits", ""
        deviation = t.times.deviation(t.facts, k, obs.time)
        label = t.times.first_conflict(t.facts.add(k, obs.time, deviation))
        note = self.deviation_note(t, deviation)
        if label is None:
            return "the planned sequence no longer fits", note
        what = f"{label.what} can no longer be met" if label.kind == "test" and label.what else f"{label.describe()} can no longer hold"
        where = f" (the test at {label.span.location})" if label.kind == "test" and label.what and label.span else ""
        return f"the planned sequence no longer fits: {what}{where}", note

    def elsewhere(self, k: int) -> str:
        if self.failed:
            return "the program had no continuation"
        if k < len(self.steps):
            name, args = self.steps[k]
            return f"the plan had {name}({', '.join(args)}) here" if args else f"the plan had {name} here"
        return "the plan had ended"

    def reject_reason(self, obs: Observation) -> str | None:
        act = self.model.actions.get(obs.name)
        if act is None:
            return f"`{obs.name}` is not an action of the program"
        if len(obs.args) != len(act.params):
            return f"`{obs.name}` takes {len(act.params)} argument(s) besides the time, given {len(obs.args)}"
        for x, p in zip(obs.args, act.params):
            if p.sort == ir.NUMBER:
                if parse_number(x) is None:
                    return f"`{x}` is not a number (the argument `{p.name}` of {act.name})"
                continue
            if x not in {str(o) for o in self.model.domain(p.sort)}:
                return f"`{x}` is not an object of sort {p.sort}"
        if self.executed and obs.time < self.executed[-1].time:
            last = self.executed[-1]
            return f"time goes backwards: {fmt_time(obs.time)} is before {fmt_time(last.time)}, the time of {last}"
        if not self.executed and obs.time < self.model.start:
            return f"{fmt_time(obs.time)} is before the start of the program ({fmt_time(self.model.start)})"
        return None

    # ------------------------------------------------------------- the three outcomes
    def on_schedule(self, k: int, obs: Observation) -> Update:
        for t in self.tracks:
            t.facts = t.facts.add(k, obs.time, None)
        self.executed.append(obs.action())
        self.rest = self.rest[1:]
        done = "the schedule is complete" if not self.rest else "the rest stands"
        return Update("on-schedule", obs, done, self.rest)

    def retime(self, k: int, obs: Observation) -> Update | None:
        """The same action sequence with the observation added: None if it no longer fits."""
        best = None
        for t in self.tracks:
            deviation = t.times.deviation(t.facts, k, obs.time)
            facts = t.facts.add(k, obs.time, deviation)
            chosen = self.choose(t.times, facts)
            if chosen is not None and (best is None or _better(chosen.objective, best[2].objective, self.tracks[0].times.sense)):
                best = (t, facts, chosen, deviation)
        if best is None:
            return None
        track, facts, chosen, deviation = best
        planned = self.rest[0].time
        before = self.rest[1:]
        track.facts = facts
        self.tracks = [track]
        self.executed.append(obs.action())
        self.rest = self.timed_rest(chosen)
        self._value = chosen.objective
        what = "the rest is unchanged" if self.rest == before else "the rest re-timed"
        message = f"{_difference(obs.time, planned)} than planned, {what}" + _continuing(self.deviation_note(track, deviation))
        verdict = self.verify() if self.check == "always" else None
        return Update("retimed", obs, message + _notes(chosen), self.rest, deviation, verdict=verdict)

    def replan(self, obs: Observation, why: str, note: str) -> Update:
        executed = self.executed + [obs.action()]
        found = best_continuation(self.model, executed, self.objective, self.search)
        self.executed = executed
        if isinstance(found, NoContinuation):
            return self.fail(obs, found, note)
        actions = [TimedAction(n, a, Fraction(0)) for n, a in found.steps]
        self.plan(actions)
        best = None
        for t in self.tracks:
            t.facts = replay(t.times, executed)
            chosen = self.choose(t.times, t.facts)
            if chosen is not None and (best is None or _better(chosen.objective, best[1].objective, t.times.sense)):
                best = (t, chosen)
        if best is None:
            return self.fail(obs, NoContinuation([], False), note)
        track, chosen = best
        self.tracks = [track]
        self.rest = self.timed_rest(chosen)
        self._value = chosen.objective
        self.failed = False
        proven = "" if found.proven else " (the search was cut by its time limit: a better continuation may exist)"
        verdict = self.verify() if self.check != "never" else None
        last = len(executed) - 1
        deviation = found.deviations.get(last) or track.times.deviation(replay(track.times, executed[:last]), last,
                                                                        executed[last].time)
        note = note or self.deviation_note(track, deviation)
        message = f"{why}; a new continuation from what happened" + _planner(found) + proven + _continuing(note)
        return Update("replanned", obs, message + _notes(chosen), self.rest, deviation, verdict=verdict,
                      planner=found.planner)

    def fail(self, obs: Observation, found: NoContinuation, note: str = "") -> Update:
        self.failed = True
        self.steps = [(a.name, a.args) for a in self.executed]
        self.tracks = []
        self.rest = []
        reasons = [r.render(len(self.executed)) for r in found.reasons]
        if not reasons and found.structural is not None:
            reasons = [found.structural.message]
        head = "no continuation of the program meets its constraints any more"
        if not reasons:
            head = "no continuation of the program from here"
        if not found.complete:
            head = "no continuation found within the search limits (there may be one)"
        self.failure = head
        return Update("failed", obs, head + note, [], reasons=reasons)

    # ------------------------------------------------------------- helpers
    def choose(self, times: BranchTimes, facts: Facts) -> Chosen | None:
        if self.policy == "robust":
            from tgolc.runtime.robust import choose_robust
            return choose_robust(times, facts)
        return times.choose(facts, self.policy)

    def timed_rest(self, chosen: Chosen) -> list[TimedAction]:
        k0 = len(self.executed)
        return [TimedAction(n, a, chosen.times[k]) for k, (n, a) in enumerate(self.steps) if k >= k0]

    def verify(self) -> CheckResult:
        return check_given_prefix(self.model, self.executed, self.rest)

    def deviation_note(self, track: _Track, deviation: Deviation | None) -> str:
        if deviation is None:
            return ""
        link = track.times.branch.constraints[track.times.links[deviation.index]].label
        where = f" ({link.span.location})" if link.span is not None else ""
        return f"; a deviation: the program's time for it is {fmt_time(deviation.expected)}{where}"


def replay(times: BranchTimes, executed: list[TimedAction]) -> Facts:
    """The facts of a branch after these observations, deviations decided one by one."""
    facts = Facts()
    for k, a in enumerate(executed):
        facts = facts.add(k, a.time, times.deviation(facts, k, a.time))
    return facts


def _planner(found: Replanned) -> str:
    """Which planner found the continuation: the MILP, or the interpreter's search and why not the MILP."""
    if found.planner == "milp":
        return " (by the MILP)"
    return f" (by the interpreter's search: {found.milp_note})" if found.milp_note else " (by the interpreter's search)"


def _better(value, than, direction) -> bool:
    if value is None or than is None or direction is None:
        return False
    return value < than if direction == "min" else value > than


def _difference(observed: Fraction, planned: Fraction) -> str:
    d = observed - planned
    return f"{fmt_time(abs(d))} {'later' if d > 0 else 'earlier'}"


def _continuing(note: str) -> str:
    return note + ", and the rest continues from what happened" if note else ""


def _notes(chosen: Chosen) -> str:
    return "".join(f"\n    note: {n}" for n in chosen.notes)


def _normal(term: str) -> str:
    return "".join(term.split()).replace(",", ", ")


# ---------------------------------------------------------------------------------------------
_LINE = re.compile(r"^\s*(?P<act>[A-Za-z_][A-Za-z0-9_']*\s*(?:\((?P<args>.*)\))?)\s+(?:at\s+)?(?P<time>\S+)\s*$")


def parse_observation(line: str, lineno: int = 1, where: str = "<stdin>") -> Observation:
    """`ACTION TIME`, e.g. `pickupCoffee 83` or `startGo(cm, office(joe)) 84` (also `... at 84`)."""
    m = _LINE.match(line)
    if m is None:
        raise MonitorError("expected an observed action and its time, e.g. `pickupCoffee 83` or "
                           "`startGo(cm, office(joe)) 84`", _span(line, lineno, where, 0, len(line.rstrip()) or 1))
    name = m.group("act").split("(")[0].strip()
    args = tuple(_normal(a) for a in _split_args(m.group("args"))) if m.group("args") is not None else ()
    if any(not a for a in args):
        raise MonitorError("an empty argument", _span(line, lineno, where, m.start("args"), m.end("args")))
    try:
        time = parse_time(m.group("time"), "the time")
    except ScheduleFormatError as e:
        raise MonitorError(e.message, _span(line, lineno, where, m.start("time"), m.end("time"))) from None
    return Observation(name, args, time)


def _split_args(text: str) -> list[str]:
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch == "," and depth == 0:
            out.append(cur)
            cur = ""
            continue
        depth += ch == "("
        depth -= ch == ")"
        cur += ch
    out.append(cur)
    return [a.strip() for a in out] if text.strip() else []


def _span(line: str, lineno: int, where: str, start: int, end: int) -> Span:
    source = SourceFile(where, "\n" * (lineno - 1) + line.rstrip("\n"))
    return Span(source, lineno, start + 1, lineno, max(end, start + 1) + 1)
