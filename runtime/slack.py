"""Slack and times to taste for a schedule's action sequence.

In: a model, a schedule (its action sequence is kept) and the objective. Out:
  * `slack`: per action, its earliest and latest time consistent with every constraint of the
    program for that sequence and with the objective bound (makespan <= its optimum for the
    sequence; for `maximize` the objective >= its optimum; none and actions: no bound), exact;
  * `retimed`: the same sequence with times chosen `earliest` (the compiler's rule: objective
    optimum, then the paper's chooseTimes), `latest` (objective optimum, then each time as late
    as possible, first to last) or `robust` (runtime/robust.py).
When several branches of the program perform the sequence, a time's range is the union over them.
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from tgolc.compiler.errors import TimesError
from tgolc.compiler.semantics import ir
from tgolc.runtime.timeline import build_timeline, sense
from tgolc.runtime.timing import BranchTimes, Chosen, Extreme, Facts
from tgolc.runtime.trace import Schedule, TimedAction, fmt_time


@dataclass(frozen=True)
class Range:
    earliest: Fraction | None  # None: unbounded below (cannot happen after a start time)
    latest: Fraction | None  # None: unbounded
    earliest_open: bool = False  # the bound is an infimum a strict inequality leaves open
    latest_open: bool = False

    @property
    def width(self) -> Fraction | None:
        if self.earliest is None or self.latest is None:
            return None
        return self.latest - self.earliest


def branch_times(model: ir.Model, schedule: Schedule, objective: tuple | None) -> list[BranchTimes]:
    steps = [(a.name, a.args) for a in schedule.actions]
    timeline = build_timeline(model, steps, objective)
    if not timeline.branches:
        raise TimesError("the program cannot perform this action sequence, so it has no slack to compute")
    return [BranchTimes(b, sense(objective)) for b in timeline.branches]


def slack(model: ir.Model, schedule: Schedule, objective: tuple | None = None,
          branches: list[BranchTimes] | None = None) -> list[Range]:
    """The objective bound is the sequence's optimum, the best over the branches that perform it;
    a branch that cannot reach it contributes nothing. `branches`: branch_times' answer, when the caller
    has it already (the same sequence and objective)."""
    branches = branch_times(model, schedule, objective) if branches is None else branches
    optima = [(bt, bt.optimum(Facts())) for bt in branches]
    optima = [(bt, o) for bt, o in optima if o is not None]
    if not optima:
        raise TimesError("no times satisfy the program's constraints for this action sequence")
    best = _best([o for _, o in optima], branches[0].sense)
    ranges: list[Range] | None = None
    for bt, _ in optima:
        mine = branch_slack(bt, best)
        if mine is not None:
            ranges = mine if ranges is None else [_union(a, b) for a, b in zip(ranges, mine)]
    return ranges


def _best(optima: list[Extreme], direction: str | None) -> Extreme | None:
    bounded = [o for o in optima if o.value is not None]
    if direction is None or not bounded:
        return None
    pick = min if direction == "min" else max
    value = pick(o.value for o in bounded)
    return Extreme(value, any(o.attained for o in bounded if o.value == value))


def branch_slack(bt: BranchTimes, best: Extreme | None) -> list[Range] | None:
    """Per action of this branch: its range under the objective bound (None: none reaches it)."""
    bound = bt.objective_bound(best.value) if best is not None and best.attained else []
    if not bt.feasible(Facts(), bound):
        return None
    out = []
    for k in range(bt.n):
        lo, hi = bt.time_range(Facts(), k, bound)
        out.append(Range(_val(lo), _val(hi), lo is not None and not lo.attained, hi is not None and not hi.attained))
    return out


def _val(e: Extreme | None) -> Fraction | None:
    return None if e is None else e.value


def _union(a: Range, b: Range) -> Range:
    lo = min(a.earliest, b.earliest) if a.earliest is not None and b.earliest is not None else None
    hi = max(a.latest, b.latest) if a.latest is not None and b.latest is not None else None
    lo_open = (a.earliest_open if a.earliest == lo else True) and (b.earliest_open if b.earliest == lo else True)
    hi_open = (a.latest_open if a.latest == hi else True) and (b.latest_open if b.latest == hi else True)
    return Range(lo, hi, lo_open, hi_open)


def retimed(model: ir.Model, schedule: Schedule, objective: tuple | None, policy: str,
            branches: list[BranchTimes] | None = None) -> tuple[Schedule, list[str]]:
    """The schedule's sequence with its times chosen by `policy`, and notes on how (`branches`: as for slack)."""
    best: Chosen | None = None
    for bt in branch_times(model, schedule, objective) if branches is None else branches:
        chosen = choose(bt, Facts(), policy)
        if chosen is not None and (best is None or _better(chosen.objective, best.objective, bt.sense)):
            best = chosen
    if best is None:
        raise TimesError("no times satisfy the program's constraints for this action sequence")
    if policy == "latest" and any("unbounded" in n for n in best.notes):
        raise TimesError("there are no latest times: some action can happen arbitrarily late",
                         hint="state an objective that bounds it, or use --times earliest", notes=best.notes)
    timed = [TimedAction(a.name, a.args, best.times[k]) for k, a in enumerate(schedule.actions)]
    name = schedule.objective[0] if schedule.objective else "makespan"
    value = best.objective if best.objective is not None else (schedule.objective[1] if schedule.objective else None)
    if name == "makespan":
        value = timed[-1].time if timed else model.start
    out = Schedule(timed, schedule.program, schedule.status, (name, value), dict(schedule.extra))
    return out, best.notes


def choose(bt: BranchTimes, facts: Facts, policy: str) -> Chosen | None:
    if policy == "robust":
        from tgolc.runtime.robust import choose_robust
        return choose_robust(bt, facts)
    return bt.choose(facts, policy)


def _better(value, than, direction) -> bool:
    if value is None or than is None or direction is None:
        return False
    return value < than if direction == "min" else value > than


# ---------------------------------------------------------------------------------------------
def show_bound(v: Fraction | None, is_open: bool, upper: bool) -> str:
    if v is None:
        return "inf" if upper else "-inf"
    return ("(" if is_open and not upper else "") + fmt_time(v) + (")" if is_open and upper else "")


def slack_table(schedule: Schedule, ranges: list[Range]) -> str:
    """The schedule table with earliest, latest and slack columns."""
    rows = [(fmt_time(a.time), show_bound(r.earliest, r.earliest_open, False), show_bound(r.latest, r.latest_open, True),
             "inf" if r.width is None else fmt_time(r.width), a) for a, r in zip(schedule.actions, ranges)]
    widths = [max([len(h)] + [len(row[i]) for row in rows]) for i, h in enumerate(("time", "earliest", "latest", "slack"))]
    head = f"{'step':>4}  " + "  ".join(f"{h:>{w}}" for h, w in zip(("time", "earliest", "latest", "slack"), widths)) + "  action"
    lines = [head]
    for i, (*cells, a) in enumerate(rows, 1):
        args = f"({', '.join(a.args)})" if a.args else ""
        lines.append(f"{i:>4}  " + "  ".join(f"{c:>{w}}" for c, w in zip(cells, widths)) + f"  {a.name}{args}")
    return "\n".join(lines)


def slack_json(ranges: list[Range]) -> list[dict]:
    """`earliest`/`latest` per action for the schedule JSON (null: unbounded)."""
    return [{"earliest": None if r.earliest is None else fmt_time(r.earliest),
             "latest": None if r.latest is None else fmt_time(r.latest)} for r in ranges]
