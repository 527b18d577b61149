"""Schedules: timed action sequences, and the tgolc-schedule/1 JSON format shared by all tools."""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.errors import ScheduleFormatError
from tgolc.compiler.semantics.limits import MAX_SCHEDULE_BYTES
from tgolc.compiler.source import read_file, shown

FORMAT = "tgolc-schedule/1"


@dataclass(frozen=True)
class TimedAction:
    name: str
    args: tuple[str, ...]  # ground terms in .gol syntax, without the time
    time: Fraction

    def __str__(self) -> str:
        return f"{self.name}({', '.join([*self.args, fmt_time(self.time)])})"


@dataclass
class Schedule:
    actions: list[TimedAction]
    program: str = ""
    status: str = "execution"
    objective: tuple[str, Fraction | None] | None = None
    extra: dict = field(default_factory=dict)
    # How the reference semantics derived these actions (runtime/search.py's `explore`, `record`), when
    # it did (the exact re-timing): a hint that lets the checker try that derivation before searching.
    # Not part of the schedule: not compared, not written to JSON.
    derivation: tuple[int, ...] | None = field(default=None, compare=False, repr=False)
    # the bindings (runtime.search.Hints' scopes) the re-timing's search was restricted to when it recorded
    # `derivation`, which is followed under the same bindings (None: recorded by the whole search)
    hints: tuple | None = field(default=None, compare=False, repr=False)

    def to_json(self) -> dict:
        doc = {"format": FORMAT, "program": self.program, "status": self.status}
        if self.objective is not None:
            name, value = self.objective
            doc["objective"] = {"name": name, "value": fmt_time(value) if value is not None else None}
        doc.update(self.extra)
        doc["actions"] = [{"name": a.name, "args": list(a.args), "time": fmt_time(a.time)} for a in self.actions]
        return doc

    def dumps(self) -> str:
        return json.dumps(self.to_json())

    def _repr_html_(self) -> str:
        """A table of the schedule (step, time, action) and its Gantt chart, for notebooks."""
        return schedule_html(self, with_chart=True)

    def _repr_svg_(self) -> str | None:
        """The Gantt chart (runtime/gantt.py) for notebooks, when the program file can be read."""
        from tgolc.runtime.gantt import schedule_svg
        return schedule_svg(self)

    def table(self) -> str:
        width = max([len(fmt_time(a.time)) for a in self.actions] + [4])
        lines = [f"{'step':>4}  {'time':>{width}}  action"]
        for i, a in enumerate(self.actions, 1):
            args = f"({', '.join(a.args)})" if a.args else ""
            lines.append(f"{i:>4}  {fmt_time(a.time):>{width}}  {a.name}{args}")
        return "\n".join(lines)


def schedule_html(schedule: Schedule, with_chart: bool = False) -> str:
    """The schedule as an HTML table (its program, status and objective as the caption) and, with
    `with_chart`, its Gantt chart below as inline SVG (when the program file can be read): notebook
    front ends show one representation, the HTML, so the chart goes inside it."""
    from html import escape

    caption = [schedule.program or "schedule", schedule.status]
    if schedule.objective is not None:
        name, value = schedule.objective
        caption.append(f"{name} = {fmt_time(value)}" if value is not None else name)
    rows = "".join(f"<tr><td>{i}</td><td>{escape(fmt_time(a.time))}</td><td>{escape(a.name)}"
                   f"{escape('(' + ', '.join(a.args) + ')') if a.args else ''}</td></tr>"
                   for i, a in enumerate(schedule.actions, 1))
    table = (f'<table class="tgolc-schedule"><caption>{escape(", ".join(caption))}</caption>'
             f"<thead><tr><th>step</th><th>time</th><th>action</th></tr></thead><tbody>{rows}</tbody></table>")
    svg = schedule._repr_svg_() if with_chart and schedule.actions else None
    if svg is None:
        return table
    return f'<div class="tgolc-schedule">{table}<div class="tgolc-gantt">{svg[svg.index("<svg"):]}</div></div>'



def fmt_time(t: Fraction) -> str:
    t = Fraction(t)
    return str(t.numerator) if t.denominator == 1 else f"{t.numerator}/{t.denominator}"


def parse_time(text, where: str) -> Fraction:
    if isinstance(text, bool) or not isinstance(text, (str, int)):
        raise ScheduleFormatError(f"{where}: a time is a string such as \"80\" or \"161/2\", not {json.dumps(text)}")
    text = str(text).strip()
    if len(text) > 200 or not _RATIONAL.match(text):
        raise ScheduleFormatError(f"{where}: {json.dumps(text[:40])} is not a rational number such as \"80\", \"-1.5\" or \"161/2\"")
    try:
        value = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise ScheduleFormatError(f"{where}: {json.dumps(text)} is not a rational number") from None
    if abs(value.numerator) > 10**60 or value.denominator > 10**60:
        raise ScheduleFormatError(f"{where}: the time {text} is too large")
    return value


def parse_number(text: str) -> Fraction | None:
    """A numeric action argument as a schedule writes it ("5/2", "-1.5", "3"); None if it is not one."""
    text = text.strip()
    if len(text) > 200 or not _RATIONAL.match(text):
        return None
    try:
        value = Fraction(text)
    except (ValueError, ZeroDivisionError):
        return None
    return value if abs(value.numerator) <= 10**60 and value.denominator <= 10**60 else None


_RATIONAL = re.compile(r"^[+-]?\d+(\.\d+)?([eE][+-]?\d{1,3})?(/\d+)?$")


def load_schedule(path: str) -> Schedule:
    """A schedule file (a regular file of at most MAX_SCHEDULE_BYTES, read by compiler/source.py)."""
    where = shown(str(path))
    try:
        raw = read_file(path, MAX_SCHEDULE_BYTES)
    except OSError as e:
        raise ScheduleFormatError(f"cannot read schedule {where}: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScheduleFormatError(f"{where}: not UTF-8 text (byte {e.start + 1})") from None
    lines = [l for l in text.splitlines() if l.strip()]
    if not lines:
        raise ScheduleFormatError(f"{where}: empty file; expected a {FORMAT} JSON object")
    try:
        doc = json.loads(lines[0] if len(lines) > 1 and lines[0].strip().startswith("{") and _is_json(lines[0]) else text)
    except json.JSONDecodeError as e:
        raise ScheduleFormatError(f"{where}:{e.lineno}:{e.colno}: invalid JSON: {e.msg}") from None
    except (ValueError, RecursionError) as e:
        raise ScheduleFormatError(f"{where}: invalid JSON: {shown(str(e)[:100]) or type(e).__name__}") from None
    return schedule_from_json(doc, where)


def _is_json(line: str) -> bool:
    try:
        json.loads(line)
        return True
    except (ValueError, RecursionError):
        return False


def schedule_from_json(doc, where: str = "schedule") -> Schedule:
    if not isinstance(doc, dict):
        raise ScheduleFormatError(f"{where}: expected a JSON object with \"format\": \"{FORMAT}\"")
    if doc.get("format") != FORMAT:
        raise ScheduleFormatError(f"{where}: \"format\" must be \"{FORMAT}\", found {json.dumps(doc.get('format'))}")
    actions = doc.get("actions")
    if not isinstance(actions, list):
        raise ScheduleFormatError(f"{where}: \"actions\" must be a list")
    out = []
    for i, a in enumerate(actions, 1):
        at = f"{where}: action {i}"
        if not isinstance(a, dict) or not isinstance(a.get("name"), str):
            raise ScheduleFormatError(f"{at}: expected {{\"name\": ..., \"args\": [...], \"time\": ...}}")
        args = a.get("args", [])
        if not isinstance(args, list) or not all(isinstance(x, str) for x in args):
            raise ScheduleFormatError(f"{at}: \"args\" must be a list of strings")
        for text in (a["name"], *args):
            if shown(text) != text:  # a terminal escape, ...: never part of a name or a term, never printed
                raise ScheduleFormatError(f"{at}: {json.dumps(text)[:60]} contains a control character")
        if "time" not in a:
            raise ScheduleFormatError(f"{at}: missing \"time\"")
        out.append(TimedAction(a["name"], tuple(_normal_term(x) for x in args), parse_time(a["time"], at)))
    objective = None
    if isinstance(doc.get("objective"), dict):
        obj = doc["objective"]
        objective = (str(obj.get("name")), parse_time(obj["value"], f"{where}: objective") if obj.get("value") is not None else None)
    return Schedule(out, str(doc.get("program", "")), str(doc.get("status", "")), objective)


def _normal_term(text: str) -> str:
    return "".join(text.split()).replace(",", ", ")
