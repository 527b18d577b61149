"""What a Gantt chart of a schedule shows, computed from the reference semantics (no plotting here:
runtime/plot.py draws a `Chart` with matplotlib).

In: a model and a schedule. Out: a `Chart`:
  * one row per ground fluent whose value changes, found by replaying the schedule through the
    successor state axioms (`Semantics.do_action` from `initial_situation`): a relational fluent
    (a process such as going(cm, office(joe)) or singing) is a bar from the action that makes it
    true to the one that makes it false; a functional fluent is a row of labelled segments;
  * one marker per action at its time;
  * time windows as bands on the rows they concern. A window is a relation with number columns
    used in a test (or a precondition) that compares those columns with times: in
    `?(wantsCoffee(p, t1, t2) and ... t1 <= t + wait + travelTime(cm, office(p)) <= t2)`, t1 bounds
    a time from below and t2 from above, so every tuple wantsCoffee(sue, 140, 160) is the window
    [140, 160] of the object sue; it is shaded on the rows of fluents that have sue as an argument
    (hasCoffee(sue)), else on rows that mention sue inside an argument, else on a row of its own.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product

from tgolc.compiler.errors import ScheduleFormatError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin
from tgolc.runtime.semantics import GroundAction, Limits, Semantics, initial_situation
from tgolc.runtime.store import Store
from tgolc.runtime.trace import Schedule, fmt_time, parse_number


@dataclass
class Bar:
    start: Fraction
    end: Fraction
    text: str = ""
    open_end: bool = False  # still true (or still this value) when the schedule ends


@dataclass
class Row:
    label: str
    kind: str  # "process" (a relational fluent) | "value" (a functional fluent)
    bars: list[Bar]
    objects: frozenset[ir.Obj] = frozenset()  # the objects among its arguments
    nested: frozenset[ir.Obj] = frozenset()  # and the ones inside them (office(sue) -> sue)


@dataclass
class Band:
    row: int
    lo: Fraction | None
    hi: Fraction | None
    text: str


@dataclass
class Marker:
    time: Fraction
    text: str


@dataclass
class Chart:
    title: str
    start: Fraction
    end: Fraction
    rows: list[Row] = field(default_factory=list)
    bands: list[Band] = field(default_factory=list)
    markers: list[Marker] = field(default_factory=list)

    def _repr_svg_(self) -> str:
        """The chart drawn as SVG (runtime/plot.py), for notebooks."""
        from tgolc.runtime.plot import svg
        return svg(self)


def chart(model: ir.Model, schedule: Schedule, title: str = "") -> Chart:
    times, states = replay(model, schedule)
    end = times[-1] if times else model.start
    out = Chart(title or model.path, model.start, end)
    out.rows = fluent_rows(model, times, states)
    out.markers = [Marker(a.time, _show(a.name, a.args)) for a in schedule.actions]
    out.bands = window_bands(model, out)
    return out


def schedule_svg(schedule: Schedule, model: ir.Model | None = None, title: str = "") -> str | None:
    """The schedule's Gantt chart as SVG; the model is read from `schedule.program` when not given.
    None when there is no model to replay the schedule with (a program given as text)."""
    if model is None:
        from pathlib import Path

        from tgolc.compiler.frontend.parser import parse_file
        from tgolc.compiler.semantics.resolve import resolve

        if not schedule.program or not Path(schedule.program).is_file():
            return None
        model = resolve(parse_file(schedule.program), schedule.program)
    if title == "" and schedule.objective is not None:
        name, value = schedule.objective
        title = f"{schedule.program}: {schedule.status}" + (f", {name} = {fmt_time(value)}" if value is not None else "")
    return chart(model, schedule, title)._repr_svg_()


def replay(model: ir.Model, schedule: Schedule) -> tuple[list[Fraction], list]:
    """The time and the fluent values after each action (index 0: the initial situation)."""
    sem = Semantics(model, Store(), Limits())
    sit = initial_situation(model)
    times, states = [model.start], [sit.values]
    for i, a in enumerate(schedule.actions, 1):
        sit = sem.do_action(GroundAction(_action(model, a.name, i), _objects(model, a, i), Lin.num(a.time)), sit)
        times.append(a.time)
        states.append(sit.values)
    return times, states


def _action(model: ir.Model, name: str, i: int) -> ir.Action:
    if name not in model.actions:
        raise ScheduleFormatError(f"action {i}: `{name}` is not an action of the program")
    return model.actions[name]


def _objects(model: ir.Model, a, i: int) -> tuple[ir.Obj | Lin, ...]:
    act = model.actions[a.name]
    if len(a.args) != len(act.params):
        raise ScheduleFormatError(f"action {i}: `{a.name}` takes {len(act.params)} arguments besides the time")
    out: list[ir.Obj | Lin] = []
    for text, p in zip(a.args, act.params):
        if p.sort == ir.NUMBER:
            value = parse_number(text)
            if value is None:
                raise ScheduleFormatError(f"action {i}: `{text}` is not a number (the argument `{p.name}`)")
            out.append(Lin.num(value))
            continue
        found = {str(o): o for o in model.domain(p.sort)}.get(text)
        if found is None:
            raise ScheduleFormatError(f"action {i}: `{text}` is not an object of sort {p.sort}")
        out.append(found)
    return tuple(out)


# ---------------------------------------------------------------------------------------------
def fluent_rows(model: ir.Model, times: list[Fraction], states: list) -> list[Row]:
    """Fluents in declaration order; a fluent's instances in the order they first change."""
    rows = []
    for fl in model.fluents.values():
        changing = []
        for key in product(*(model.domain(v.sort) for v in fl.params)):
            values = [_value(s[fl.name], key, fl.relational) for s in states]
            if len(set(values)) > 1:
                first = next(i for i in range(1, len(values)) if values[i] != values[0])
                changing.append((first, _row(fl, key, times, values)))
        rows += [row for _, row in sorted(changing, key=lambda x: x[0])]
    return rows


def _value(v, key, relational: bool):
    if relational:
        return key in v
    x = v[key]
    return x if isinstance(x, ir.Obj) else x.const


def _row(fl: ir.Fluent, key: tuple, times: list[Fraction], values: list) -> Row:
    label = fl.name + (f"({', '.join(map(str, key))})" if key else "")
    segments = _segments(times, values)
    if fl.relational:
        bars = [Bar(s, e, "", open_end) for s, e, v, open_end in segments if v]
    else:
        bars = [Bar(s, e, _text(v), open_end) for s, e, v, open_end in segments]
    objs = frozenset(key)
    return Row(label, "process" if fl.relational else "value", bars, objs, frozenset(_inside(key)))


def _segments(times: list[Fraction], values: list) -> list[tuple]:
    """Maximal runs of equal values: (start, end, value, open_end)."""
    out, start = [], 0
    for i in range(1, len(values) + 1):
        if i == len(values) or values[i] != values[start]:
            end = times[i] if i < len(values) else times[-1]
            out.append((times[start], end, values[start], i == len(values)))
            start = i
    return out


def _text(v) -> str:
    return str(v) if isinstance(v, ir.Obj) else fmt_time(v)


def _inside(key) -> set[ir.Obj]:
    out, stack = set(), list(key)
    while stack:
        o = stack.pop()
        if isinstance(o, ir.Obj):
            out.add(o)
            stack.extend(o.args)
    return out


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WindowRelation:
    """A relation whose number columns bound times in some test: which column bounds from below,
    which from above, which columns are objects."""

    relation: ir.Relation
    lower: frozenset[int]
    upper: frozenset[int]

    def objects(self, row: tuple) -> list[ir.Obj]:
        return [v for v, s in zip(row, self.relation.arg_sorts) if s != ir.NUMBER]

    def bounds(self, row: tuple) -> tuple[Fraction | None, Fraction | None]:
        lo = max((row[c] for c in self.lower), default=None)
        hi = min((row[c] for c in self.upper), default=None)
        return lo, hi


def window_relations(model: ir.Model) -> list[WindowRelation]:
    found: dict[str, tuple[set, set, ir.Relation]] = {}
    for formula in program_formulas(model):
        for atom in _atoms(formula):
            for col, lower in _time_bounds(atom, formula):
                entry = found.setdefault(atom.symbol.name, (set(), set(), atom.symbol))
                entry[0 if lower else 1].add(col)
    return [WindowRelation(rel, frozenset(lo), frozenset(hi)) for lo, hi, rel in found.values()]


def program_formulas(model: ir.Model) -> list[ir.Formula]:
    """Every test, if/while condition and precondition of the program."""
    out = [a.poss for a in model.actions.values() if a.poss is not None]
    stack: list = [model.main] + [p.body for p in model.procs.values() if p.body is not None]
    while stack:
        prog = stack.pop()
        if isinstance(prog, ir.Test):
            out.append(prog.cond)
        elif isinstance(prog, (ir.If, ir.While, ir.Interrupt)):
            out.append(prog.cond)
        for name in getattr(prog, "__dataclass_fields__", {}):
            child = getattr(prog, name)
            if isinstance(child, tuple):
                stack.extend(c for c in child if _is_prog(c))
            elif _is_prog(child):
                stack.append(child)
    return out


def _is_prog(x) -> bool:
    return isinstance(x, (ir.Seq, ir.Choice, ir.Test, ir.If, ir.While, ir.Star, ir.Pi, ir.Call, ir.Act, ir.Nil,
                          ir.Interrupt, *ir.CONCURRENT))


def _atoms(f) -> list[ir.Atom]:
    from tgolc.runtime.timeline import relation_atoms
    return [a for a in relation_atoms(f) if ir.NUMBER in a.symbol.arg_sorts]


def _time_bounds(atom: ir.Atom, formula) -> list[tuple[int, bool]]:
    """(column, bounds-from-below?) for the atom's number columns compared with a time in the formula."""
    own = {t.var: i for i, (t, s) in enumerate(zip(atom.args, atom.symbol.arg_sorts))
           if s == ir.NUMBER and isinstance(t, ir.VarRef)}
    out = []
    for cmp in _comparisons(formula):
        for side, other, flip in ((cmp.left, cmp.right, False), (cmp.right, cmp.left, True)):
            if isinstance(side, ir.VarRef) and side.var in own and _mentions_time(other, set(own)):
                op = _FLIP[cmp.op] if flip else cmp.op  # now: column op other
                if op in ("<", "<=", "="):
                    out.append((own[side.var], True))
                if op in (">", ">=", "="):
                    out.append((own[side.var], False))
    return out


_FLIP = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "=": "=", "!=": "!="}


def _comparisons(f) -> list[ir.Cmp]:
    out, stack = [], [f]
    while stack:
        x = stack.pop()
        if isinstance(x, ir.Cmp):
            out.append(x)
        elif isinstance(x, (ir.AndF, ir.OrF)):
            stack.extend(x.args)
        elif isinstance(x, ir.NotF):
            stack.append(x.arg)
        elif isinstance(x, (ir.Exists, ir.Forall)):
            stack.append(x.body)
    return out


def _mentions_time(t, own: set) -> bool:
    """The term involves `now` or a numeric variable that is not a column of the relation."""
    match t:
        case ir.Now():
            return True
        case ir.VarRef(var=v):
            return v.sort == ir.NUMBER and v not in own and v.role in ("real", "param")
        case ir.Add(left=a, right=b) | ir.Mul(left=a, right=b) | ir.Div(left=a, right=b):
            return _mentions_time(a, own) or _mentions_time(b, own)
        case ir.Neg(arg=a):
            return _mentions_time(a, own)
    return False


def window_bands(model: ir.Model, c: Chart) -> list[Band]:
    bands = []
    for wr in window_relations(model):
        for row in wr.relation.rows:
            lo, hi = wr.bounds(row)
            if lo is None and hi is None:
                continue
            objs = wr.objects(row)
            text = f"{wr.relation.name}({', '.join(str(v) if isinstance(v, ir.Obj) else fmt_time(v) for v in row)})"
            for r in _rows_for(c, objs, wr.relation.name):
                bands.append(Band(r, lo, hi, text))
    return bands


def _rows_for(c: Chart, objs: list[ir.Obj], relation: str) -> list[int]:
    wanted = set(objs)
    direct = [i for i, r in enumerate(c.rows) if wanted and wanted <= r.objects]
    if direct:
        return direct
    nested = [i for i, r in enumerate(c.rows) if wanted and wanted <= r.nested]
    if nested:
        return nested
    label = f"{relation}({', '.join(map(str, objs))})" if objs else relation
    for i, r in enumerate(c.rows):
        if r.label == label:
            return [i]
    c.rows.append(Row(label, "window", [], frozenset(objs), frozenset(objs)))
    return [len(c.rows) - 1]


def _show(name: str, args) -> str:
    return f"{name}({', '.join(args)})" if args else name
