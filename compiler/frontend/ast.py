"""The surface syntax tree: what the user wrote, names unresolved, every node with its span."""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from tgolc.compiler.source import Span


@dataclass(frozen=True)
class Node:
    span: Span


# ---- expressions (formulas and terms share one tree; the resolver tells them apart)
@dataclass(frozen=True)
class Num(Node):
    value: Fraction


@dataclass(frozen=True)
class App(Node):
    """A name, possibly applied: a variable, object, fluent, relation, function or constructor."""

    name: str
    args: tuple[Expr, ...] | None  # None: written without parentheses


@dataclass(frozen=True)
class Poss(Node):
    """`poss(a(args, t))` as a formula: the precondition of that action, in the current situation."""

    call: Call


@dataclass(frozen=True)
class Not(Node):
    arg: Expr


@dataclass(frozen=True)
class And(Node):
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class Or(Node):
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class Implies(Node):
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Iff(Node):
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Quant(Node):
    kind: str  # "some" | "all"
    params: tuple[Param, ...]
    body: Expr


@dataclass(frozen=True)
class Compare(Node):
    """A chain a op1 b op2 c ...: (a op1 b) and (b op2 c) ..."""

    ops: tuple[str, ...]
    operands: tuple[Expr, ...]


@dataclass(frozen=True)
class Arith(Node):
    op: str  # + - * /
    left: Expr
    right: Expr


@dataclass(frozen=True)
class Negate(Node):
    arg: Expr


Expr = Num | App | Poss | Not | And | Or | Implies | Iff | Quant | Compare | Arith | Negate


# ---- programs
@dataclass(frozen=True)
class Test(Node):
    cond: Expr


@dataclass(frozen=True)
class If(Node):
    cond: Expr
    then: Prog
    orelse: Prog | None


@dataclass(frozen=True)
class While(Node):
    cond: Expr
    body: Prog


@dataclass(frozen=True)
class Pi(Node):
    params: tuple[Param, ...]
    body: Prog


@dataclass(frozen=True)
class Call(Node):
    name: str
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class Nil(Node):
    pass


@dataclass(frozen=True)
class Seq(Node):
    items: tuple[Prog, ...]


@dataclass(frozen=True)
class Choice(Node):
    items: tuple[Prog, ...]


@dataclass(frozen=True)
class Star(Node):
    body: Prog


@dataclass(frozen=True)
class Conc(Node):
    """`p1 || p2 || ...`: the branches interleave (ConGolog's concurrency)."""

    items: tuple[Prog, ...]


@dataclass(frozen=True)
class PConc(Node):
    """`p1 >> p2 >> ...`: prioritised concurrency; a branch acts only when no earlier one can."""

    items: tuple[Prog, ...]


@dataclass(frozen=True)
class ConcStar(Node):
    """`p ||*`: concurrent iteration, any number of copies of p interleaved."""

    body: Prog


@dataclass(frozen=True)
class Interrupt(Node):
    """`<x, y : cond -> body>` (params empty: `<cond -> body>`), only inside `prioritized_interrupts`."""

    params: tuple[Param, ...]
    cond: Expr
    body: Prog


@dataclass(frozen=True)
class Interrupts(Node):
    """`prioritized_interrupts { i1; i2; ... }`: the interrupts, the first with the highest priority."""

    items: tuple[Interrupt, ...]


Prog = Test | If | While | Pi | Call | Nil | Seq | Choice | Star | Conc | PConc | ConcStar | Interrupts


# ---- declarations
@dataclass(frozen=True)
class Param(Node):
    name: str
    sort: str | None


@dataclass(frozen=True)
class SortElem(Node):
    name: str
    arg_sorts: tuple[str, ...] | None  # None: a constant; else a constructor over these sorts


@dataclass(frozen=True)
class SortDecl(Node):
    name: str
    elems: tuple[SortElem, ...]


@dataclass(frozen=True)
class RelationDecl(Node):
    name: str
    sorts: tuple[str, ...]


@dataclass(frozen=True)
class FunctionDecl(Node):
    name: str
    sorts: tuple[str, ...]
    result: str


@dataclass(frozen=True)
class Fact(Node):
    """`r(args);`, `f(args) = value;`, either with `if cond`: a table row or a rule."""

    name: str
    args: tuple[Expr, ...]
    value: Expr | None
    cond: Expr | None


@dataclass(frozen=True)
class Effect(Node):
    kind: str  # "true" | "false" | "value"
    value: Expr | None
    action: Call
    when: Expr | None


@dataclass(frozen=True)
class FluentDecl(Node):
    name: str
    params: tuple[Param, ...]
    sort: str | None  # None: a relational fluent
    initially: Expr | None
    effects: tuple[Effect, ...]


@dataclass(frozen=True)
class InitiallyDecl(Node):
    name: str
    args: tuple[Expr, ...]
    value: Expr | None


@dataclass(frozen=True)
class ActionDecl(Node):
    name: str
    params: tuple[Param, ...]
    poss: Expr | None
    exogenous: bool = False  # `exogenous action ...`: the world performs it, never the program


@dataclass(frozen=True)
class ProcDecl(Node):
    name: str
    params: tuple[Param, ...]
    body: Prog


@dataclass(frozen=True)
class MainDecl(Node):
    body: Prog


@dataclass(frozen=True)
class ObjectiveDecl(Node):
    sense: str  # "minimize" | "maximize"
    expr: Expr


@dataclass(frozen=True)
class Include(Node):
    path: str


Decl = SortDecl | RelationDecl | FunctionDecl | Fact | FluentDecl | InitiallyDecl | ActionDecl | ProcDecl | MainDecl | ObjectiveDecl | Include
