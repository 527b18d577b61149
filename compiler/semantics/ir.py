"""The resolved program: symbols bound, sorts checked, variables unique. Both the runtime semantics
and the MILP compiler read this form and nothing else.

Terms, formulas and program statements are frozen dataclasses with spans; symbols (sorts, fluents,
actions, procedures, ...) are identity-hashed so that recursive procedures can refer to each other.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.source import Span

NUMBER = "number"  # the sort of rational numbers (data, times, real-valued variables)


@dataclass(frozen=True)
class Obj:
    """A ground object term: a constant (`cm`) or a constructed term (`office(sue)`)."""

    name: str
    args: tuple[Obj, ...] = ()

    def __str__(self) -> str:
        return self.name if not self.args else f"{self.name}({', '.join(map(str, self.args))})"


# ---- symbols
@dataclass(eq=False)
class Sort:
    name: str
    elems: tuple[Obj, ...]
    span: Span | None = None


@dataclass(eq=False)
class Var:
    """A variable. role: 'bound' (bound by an atom, an equality or enumeration of its sort),
    'enum' (a typed pi variable: its sort is enumerated where it is introduced),
    'real' (a real-valued variable: a fresh unknown of the linear constraint store),
    'param' (a procedure or action parameter: given a value by the caller)."""

    name: str
    sort: str
    role: str
    span: Span | None = None

    def __repr__(self) -> str:
        return f"?{self.name}"


@dataclass(eq=False)
class Relation:
    name: str
    arg_sorts: tuple[str, ...]
    rows: list[tuple] = field(default_factory=list)  # in source order; values are Obj or Fraction
    span: Span | None = None


@dataclass(eq=False)
class Function:
    name: str
    arg_sorts: tuple[str, ...]
    result: str
    table: dict[tuple, object] = field(default_factory=dict)
    span: Span | None = None


@dataclass(eq=False)
class Fluent:
    """A relational fluent (sort None) or a functional fluent with a finite sort or `number`."""

    name: str
    params: tuple[Var, ...]
    sort: str | None
    default: object  # initial value for every instance not listed in `initial` (False for relational)
    initial: dict[tuple, object] = field(default_factory=dict)
    effects: list[Effect] = field(default_factory=list)
    span: Span | None = None

    @property
    def relational(self) -> bool:
        return self.sort is None


@dataclass(eq=False)
class Action:
    name: str
    params: tuple[Var, ...]  # without the time parameter
    time: Var
    poss: Formula
    span: Span | None = None
    exogenous: bool = False  # performed by the world (observed by the monitor), never by the program


@dataclass(eq=False)
class Effect:
    """`true|false|= value after action(pattern) when cond` for one fluent.

    `pattern` has one term per action parameter (time excluded) over the fluent's parameters and
    the effect's own variables; `time` names the action's occurrence time inside value and cond."""

    fluent: Fluent
    kind: str  # "true" | "false" | "value"
    action: Action
    pattern: tuple[Term, ...]
    time: Var
    value: Term | None
    when: Formula
    span: Span | None = None


@dataclass(eq=False)
class Proc:
    name: str
    params: tuple[Var, ...]
    body: Prog | None = None
    span: Span | None = None


# ---- terms
@dataclass(frozen=True)
class Const:
    value: Obj
    span: Span | None = None


@dataclass(frozen=True)
class Ctor:
    name: str
    args: tuple[Term, ...]
    sort: str
    span: Span | None = None


@dataclass(frozen=True)
class VarRef:
    var: Var
    span: Span | None = None


@dataclass(frozen=True)
class Num:
    value: Fraction
    span: Span | None = None


@dataclass(frozen=True)
class Now:
    span: Span | None = None


@dataclass(frozen=True)
class FunApp:
    function: Function
    args: tuple[Term, ...]
    span: Span | None = None


@dataclass(frozen=True)
class FluentVal:
    fluent: Fluent
    args: tuple[Term, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Add:
    left: Term
    right: Term
    span: Span | None = None


@dataclass(frozen=True)
class Mul:
    """A product in which at least one side is a constant when evaluated (checked statically)."""

    left: Term
    right: Term
    span: Span | None = None


@dataclass(frozen=True)
class Div:
    left: Term
    right: Term  # constant when evaluated, never zero
    span: Span | None = None


@dataclass(frozen=True)
class Neg:
    arg: Term
    span: Span | None = None


Term = Const | Ctor | VarRef | Num | Now | FunApp | FluentVal | Add | Mul | Div | Neg


# ---- formulas
@dataclass(frozen=True)
class TrueF:
    span: Span | None = None


@dataclass(frozen=True)
class FalseF:
    span: Span | None = None


@dataclass(frozen=True)
class Atom:
    """A relation or relational-fluent atom."""

    symbol: Relation | Fluent
    args: tuple[Term, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Eq:
    """Equality of two object terms (negated: disequality)."""

    left: Term
    right: Term
    negated: bool = False
    span: Span | None = None


@dataclass(frozen=True)
class Cmp:
    """A linear comparison left op right, op in <= < >= > = !=."""

    op: str
    left: Term
    right: Term
    span: Span | None = None


@dataclass(frozen=True)
class NotF:
    arg: Formula
    span: Span | None = None


@dataclass(frozen=True)
class AndF:
    args: tuple[Formula, ...]
    span: Span | None = None


@dataclass(frozen=True)
class OrF:
    args: tuple[Formula, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Exists:
    vars: tuple[Var, ...]
    body: Formula
    span: Span | None = None


@dataclass(frozen=True)
class Forall:
    vars: tuple[Var, ...]
    body: Formula
    span: Span | None = None


Formula = TrueF | FalseF | Atom | Eq | Cmp | NotF | AndF | OrF | Exists | Forall


# ---- programs
@dataclass(frozen=True)
class Test:
    cond: Formula
    span: Span | None = None


@dataclass(frozen=True)
class Act:
    action: Action
    args: tuple[Term, ...]
    time: Term
    span: Span | None = None


@dataclass(frozen=True)
class Call:
    proc: Proc
    args: tuple[Term, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Pi:
    vars: tuple[Var, ...]
    body: Prog
    span: Span | None = None


@dataclass(frozen=True)
class Seq:
    items: tuple[Prog, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Choice:
    items: tuple[Prog, ...]
    span: Span | None = None


@dataclass(frozen=True)
class If:
    cond: Formula
    then: Prog
    orelse: Prog
    span: Span | None = None


@dataclass(frozen=True)
class While:
    cond: Formula
    body: Prog
    span: Span | None = None


@dataclass(frozen=True)
class Star:
    body: Prog
    span: Span | None = None


@dataclass(frozen=True)
class Nil:
    span: Span | None = None


@dataclass(frozen=True)
class Conc:
    """ConGolog's `p1 || p2 || ...`: the branches' steps interleave; it ends when every branch can."""

    items: tuple[Prog, ...]
    span: Span | None = None


@dataclass(frozen=True)
class PConc:
    """ConGolog's prioritised concurrency `p1 >> p2 >> ...`: branch i takes a step only when no
    branch before it can take one; it ends when every branch can."""

    items: tuple[Prog, ...]
    span: Span | None = None


@dataclass(frozen=True)
class ConcStar:
    """ConGolog's concurrent iteration `p ||*`: it may end at any time, or start a new copy of p
    that runs concurrently with the rest."""

    body: Prog
    span: Span | None = None


@dataclass(frozen=True)
class Interrupt:
    """`<vars : cond -> body>`: while the interrupts run, `pi vars [?(cond); body]` again and again."""

    vars: tuple[Var, ...]
    cond: Formula
    body: Prog
    span: Span | None = None


@dataclass(frozen=True)
class Interrupts:
    """`prioritized_interrupts { i1; ...; in }`: `i1 >> ... >> in >> stop`, where the step `stop`
    (no action) ends the interrupts' loops: it happens when none of them can take a step."""

    items: tuple[Interrupt, ...]
    span: Span | None = None


CONCURRENT = (Conc, PConc, ConcStar, Interrupts)  # the constructs of ConGolog's concurrency

Prog = Test | Act | Call | Pi | Seq | Choice | If | While | Star | Nil | Conc | PConc | ConcStar | Interrupts


@dataclass(frozen=True)
class GroundAction:
    """An action with object arguments: as the interpreter performs it (with its time, a linear term
    over the constraint store's unknowns) or as an edge of the compiler's automaton (time None: the
    edge carries it)."""

    action: Action
    args: tuple[Obj, ...]
    time: object = None  # a Lin (compiler/semantics/linear.py) or None

    @property
    def name(self) -> str:
        return self.action.name

    def __str__(self) -> str:
        return f"{self.name}({', '.join(map(str, self.args))})" if self.args else self.name


@dataclass(frozen=True)
class Objective:
    sense: str  # "minimize" | "maximize"
    expr: Term
    span: Span | None = None


@dataclass(eq=False)
class Model:
    """A whole resolved .gol program: its domain, its procedures and its main program."""

    path: str
    sorts: dict[str, Sort]
    objects: dict[Obj, str]  # every ground object and its sort
    relations: dict[str, Relation]
    functions: dict[str, Function]
    fluents: dict[str, Fluent]
    actions: dict[str, Action]
    procs: dict[str, Proc]
    main: Prog
    start: Fraction
    objective: Objective | None = None

    def domain(self, sort: str) -> tuple[Obj, ...]:
        return self.sorts[sort].elems
