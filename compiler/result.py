"""The compiler's values: what it is asked to optimise (`Objective`), what it can say of an answer
(`Status`), and what a compile returns (`CompileResult`, `Continuation`). The command line's option
lists are derived from them (compiler/commands.py)."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import NamedTuple

from tgolc.compiler.semantics import ir


class Status(StrEnum):
    """An answer's status: a `str` (JSON output, messages and comparisons with text are unchanged)."""

    OPTIMAL = "optimal"  # proven best (over every execution, or within the horizon the message names)
    FEASIBLE = "feasible"  # an execution, not proven best
    INFEASIBLE = "infeasible"  # proven: no execution (within the horizon the message names)
    UNBOUNDED = "unbounded"  # the objective has no optimum: executions make it arbitrarily good
    UNKNOWN = "unknown"  # nothing proven (a time limit, an assumed bound, a margin that may matter)
    UNSUPPORTED = "unsupported"  # continue_model: the prefix walk does not model this program's state


class ObjectiveKind(StrEnum):
    MAKESPAN = "makespan"  # minimise the time of the last action
    NONE = "none"  # any execution
    ACTIONS = "actions"  # minimise the number of actions
    EXPR = "expr"  # the program's (or --objective's) `minimize EXPR` / `maximize EXPR`


OBJECTIVE_WORDS = (ObjectiveKind.MAKESPAN, ObjectiveKind.NONE, ObjectiveKind.ACTIONS)  # --objective's plain words
SENSES = ("minimize", "maximize")


class Objective(NamedTuple):
    """What to optimise: a kind and, for EXPR, the resolved `minimize`/`maximize` declaration. A pair, so
    that the layers that read it as `(kind, expr)` (the encoders, runtime/retime.py, runtime/timeline.py)
    take it as it is."""

    kind: ObjectiveKind
    expr: ir.Objective | None = None

    @classmethod
    def makespan(cls) -> Objective:
        return cls(ObjectiveKind.MAKESPAN)

    @classmethod
    def word(cls, text: str) -> Objective:
        """makespan, none or actions."""
        return cls(ObjectiveKind(text))

    @classmethod
    def of_model(cls, model: ir.Model) -> Objective:
        """The program's own objective declaration, else the makespan."""
        return cls(ObjectiveKind.EXPR, model.objective) if model.objective is not None else cls.makespan()

    @classmethod
    def of(cls, value: tuple | None) -> Objective:
        """An objective given as a pair (kind, expr) or None (the makespan), as older callers give it."""
        if value is None:
            return cls.makespan()
        kind, expr = value
        return cls(ObjectiveKind(kind), expr)

    @property
    def maximize(self) -> bool:
        return self.kind is ObjectiveKind.EXPR and self.expr.sense == "maximize"

    @property
    def sense(self) -> str:
        """'max' or 'min' (none and actions: 'min')."""
        return "max" if self.maximize else "min"

    @property
    def name(self) -> str:
        """makespan, none, actions, minimize or maximize: how results and schedules name it."""
        return self.expr.sense if self.kind is ObjectiveKind.EXPR else str(self.kind)

    @property
    def valued(self) -> bool:
        """Does it give executions a value to compare (not `none`, not `actions`)?"""
        return self.kind in (ObjectiveKind.MAKESPAN, ObjectiveKind.EXPR)


@dataclass
class CompileResult:
    status: Status
    horizon: int | None  # the most actions considered; None: every execution (the bound is provable)
    objective_name: str
    objective: object = None  # exact value (Fraction) of the schedule's objective
    schedule: object = None  # runtime.trace.Schedule
    gap: float | None = None
    bound_active: bool = False
    provably_bounded: bool = False  # every execution has at most `horizon` actions
    stats: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)
    check: object = None  # runtime.checker.CheckResult
    message: str = ""
    attained: bool = True  # False: the optimum is an infimum (supremum) no schedule reaches
    bound_proven: bool = True  # False: the model's time bound is assumed (passes/timebounds.py)
    bound_note: str = ""  # why it is not proven
    longer_checked: bool = False  # deepening: no execution longer than `horizon` can beat this one
    longer_note: str = ""
    milp_objective: float | None = None  # the solver's value (floating point), for comparing horizons
    unproven_infeasible: bool = False  # `unknown`: the model is infeasible, but its time bound is assumed
    margin_note: str = ""  # `feasible` although the solver said optimal: the strict inequalities' margin hid better
    model: ir.Model | None = None  # the resolved program compiled (its objective declaration that of `goal`)
    goal: Objective | None = None  # the objective compiled for
    notes: list[str] = field(default_factory=list)  # how --times chose the schedule's times
    slack: list | None = None  # runtime.slack.Range per action (--slack)

    def __post_init__(self) -> None:
        self.status = Status(self.status)

    def _repr_html_(self) -> str:
        """Status, objective and model size, then the schedule's table (notebooks)."""
        from html import escape

        value = "" if self.objective is None else f" = {self.objective}"
        head = f"<b>{escape(self.status)}</b>: {escape(self.objective_name + value)}"
        if self.message and self.message != self.status:
            head += f" ({escape(self.message)})"
        s = self.stats
        size = (f"{s['variables']} variables ({s.get('binaries')} binary), {s.get('rows')} rows; "
                f"solved in {self.seconds.get('solve', 0):.2f} s" if s.get("variables") is not None else "")
        if self.check is not None:
            size += f"; checked: {'valid' if self.check.valid else 'INVALID'}"
        table = self.schedule._repr_html_() if self.schedule is not None else ""
        return f'<div class="tgolc-result"><p>{head}</p>' + (f"<p>model: {escape(size)}</p>" if size else "") + f"{table}</div>"

    def _repr_svg_(self) -> str | None:
        """The schedule's Gantt chart (notebooks); None without a schedule."""
        return None if self.schedule is None else self.schedule._repr_svg_()


@dataclass
class Continuation:
    """What `continue_model` found: the whole action sequence (the prefix, then the rest), untimed."""

    status: Status  # optimal | feasible | infeasible | unknown | unsupported
    steps: list[tuple[str, tuple[str, ...]]] | None
    provably_bounded: bool
    message: str
    stats: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.status = Status(self.status)
