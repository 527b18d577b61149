"""Schedules to look at and to execute, for the command line: slack tables, Gantt charts and the
execution monitor, composed from the runtime (runtime/slack.py, gantt.py, plot.py, monitor.py)
around a compiled or given schedule (times to taste and slack are computed by the compile itself,
compiler/pipeline.py's `times` pass)."""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from tgolc.compiler.result import ObjectiveKind
from tgolc.compiler.semantics import ir
from tgolc.runtime.trace import Schedule, TimedAction, fmt_time


def image_target(path: str, force: bool, program: str) -> Path:
    """The chart's file, refused before any work if it cannot be written (compiler/output.py)."""
    from tgolc.compiler.output import check_target
    from tgolc.runtime.plot import check_format

    check_format(path)
    return check_target(path, force, protect=(program,), what="chart")


def draw(model: ir.Model, schedule: Schedule, target: Path, title: str, force: bool) -> None:
    """Render to a temporary file beside the target (same ending: the format), then rename it."""
    from tgolc.compiler.output import atomic_path
    from tgolc.runtime.gantt import chart
    from tgolc.runtime.plot import render

    c = chart(model, schedule, title)
    with atomic_path(target, force) as tmp:
        render(c, tmp)


# ---------------------------------------------------------------------------------------------
def schedule_doc(base: dict, ranges) -> dict:
    if ranges is not None:
        from tgolc.runtime.slack import slack_json

        for action, extra in zip(base["actions"], slack_json(ranges)):
            action.update(extra)
    return base


def table(schedule: Schedule, ranges) -> str:
    if ranges is None:
        return schedule.table()
    from tgolc.runtime.slack import slack_table

    return slack_table(schedule, ranges)


# ---------------------------------------------------------------------------------------------
def monitor(args) -> int:
    """`tgolc monitor`: observations from stdin, one per line; an update after each."""
    from tgolc.compiler.api import continue_model, load_program
    from tgolc.runtime.continuations import Search
    from tgolc.runtime.monitor import Monitor
    from tgolc.runtime.trace import load_schedule

    model, objective = load_program(args.program, args.objective)
    schedule = load_schedule(args.schedule)

    search = Search(time_limit=args.time_limit, max_extra=args.max_extra, planner=continue_model)
    mon = Monitor(model, schedule, objective=objective, times=args.times, search=search,
                  check="always" if args.check_every else "replan")
    out = _Printer(args.json, mon)
    out.start(schedule)
    rejected = False
    for lineno, line in enumerate(sys.stdin, 1):
        update = mon.observe_line(line, lineno)
        if update is None:  # blank, or a comment
            continue
        rejected |= update.status == "rejected"
        out.update(update, line.split("#", 1)[0].strip())
    out.finish()
    return 1 if mon.failed else (2 if rejected else 0)


class _Printer:
    def __init__(self, as_json: bool, mon):
        self.json = as_json
        self.mon = mon

    def start(self, schedule: Schedule) -> None:
        if self.json:
            return
        name, value = self.mon.objective_value()
        shown = f", {name} = {fmt_time(value)}" if value is not None else ""
        print(f"monitoring {self.mon.model.path}: {len(schedule.actions)} actions{shown}; "
              "one observed action per line on stdin (ACTION TIME)")

    def update(self, u, text: str) -> None:
        if self.json:
            print(json.dumps(update_json(u)), flush=True)
            return
        what = str(u.observation) if u.observation is not None else text
        print(f"{u.executed if u.status != 'rejected' else '-':>3} {what}: {_status(u.status)}: {_plain(u.message)}")
        for r in u.reasons:
            print(f"      - {_plain(r)}")
        if u.status in ("retimed", "replanned"):
            print(rest_table(u.rest, u.executed))
            if u.objective is not None and u.objective[1] is not None:
                print(f"      {u.objective[0]} = {fmt_time(u.objective[1])}")
        if u.verdict is not None:
            print(f"      checked: {'valid' if u.verdict.valid else 'INVALID: ' + u.verdict.render()}"
                  + (" (given the executed prefix, with its deviations)" if u.verdict.valid and u.verdict.reason else ""))
        sys.stdout.flush()

    def finish(self) -> None:
        if self.json:
            return
        if self.mon.failed:
            print(f"the monitor has failed: {self.mon.failure}", file=sys.stderr)  # "there may be one" when cut short


def _status(status: str) -> str:
    return {"on-schedule": "on schedule", "retimed": "re-timed", "replanned": "re-planned"}.get(status, status)


def _plain(message: str) -> str:
    """Messages with source paths shown relative to the working directory when that is shorter."""
    cwd = os.getcwd() + os.sep
    return message.replace(cwd, "")


def rest_table(rest: list[TimedAction], done: int) -> str:
    width = max([len(fmt_time(a.time)) for a in rest] + [4])
    lines = [f"      {'step':>4}  {'time':>{width}}  action"]
    for i, a in enumerate(rest, done + 1):
        args = f"({', '.join(a.args)})" if a.args else ""
        lines.append(f"      {i:>4}  {fmt_time(a.time):>{width}}  {a.name}{args}")
    return "\n".join(lines)


def update_json(u) -> dict:
    def action(a: TimedAction) -> dict:
        return {"name": a.name, "args": list(a.args), "time": fmt_time(a.time)}

    doc = {"status": u.status, "message": _plain(u.message), "executed": u.executed,
           "observation": None if u.observation is None else action(u.observation.action()),
           "deviation": None if u.deviation is None else {"expected": fmt_time(u.deviation.expected),
                                                          "observed": fmt_time(u.deviation.observed)},
           "reasons": [_plain(r) for r in u.reasons], "rest": [action(a) for a in u.rest],
           "ms": round(u.seconds * 1000, 3)}
    if u.objective is not None:
        doc["objective"] = {"name": u.objective[0], "value": None if u.objective[1] is None else fmt_time(u.objective[1])}
    if u.verdict is not None:
        doc["checked"] = bool(u.verdict.valid)
    if u.planner is not None:
        doc["planner"] = u.planner
    return doc


def plot(args) -> int:
    """`tgolc plot PROGRAM SCHEDULE.json -o OUT`."""
    from tgolc.compiler.api import load_model
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.trace import load_schedule

    target = image_target(args.output, args.force, args.program)
    model = load_model(args.program)
    schedule = load_schedule(args.schedule)
    verdict = check_schedule(model, schedule)
    if not verdict.valid:
        print(f"tgolc: warning: the schedule is not an execution of the program ({_plain(verdict.render())}); "
              "plotting it anyway", file=sys.stderr)
    name, value = schedule.objective or (ObjectiveKind.MAKESPAN.value, None)
    title = args.title or f"{args.program}" + (f": {name} {fmt_time(value)}" if value is not None else "")
    draw(model, schedule, target, title, args.force)
    print(f"wrote {target}")
    return 0 if verdict.valid else 1
