"""The control automaton: the IR between grounding (compiler/passes/ground.py) and the MILP encoders.

Nodes are program positions (continuation, object bindings, numeric registers in scope, the values
of the finite-sorted functional fluents); edges are
  - `Eps`: a move without an action, guarded by a residual formula,
  - `ActEdge`: a ground action (or, after `chains.compress`, a chain of them) at a linear time,
    guarded by the residual of its precondition,
  - final nodes (`Node.final`): the program may end there.
Residual formulas (`RLit`, `RLin`, `RAnd`, `ROr`) mention only relational-fluent literals and linear
constraints over the symbols below: `NOW` (the time of the last action), `TIME` (an action's own
time), `FluentSymbol` (a numeric fluent's value) and registers (`Register` and the copies the
passes make of them: any other symbol is a register).

Every edge has an id (`eid`), unique within its automaton and kept by the passes that reuse it;
readers key their tables by it. An automaton is complete when it is built: every pass builds a new one.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import InitVar, dataclass, field
from fractions import Fraction

from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.ir import GroundAction
from tgolc.compiler.semantics.linear import Lin, ground_truth, replace, whole_int


# ---- the symbols of linear expressions
class NowSymbol:
    """`now`: the time of the last action (the start time before the first). One object, NOW:
    compared by identity (the symbol every expression has), with a hash fixed across runs."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "now"

    def __hash__(self) -> int:
        return 1

    def __reduce__(self) -> str:
        return "NOW"


class TimeSymbol:
    """An action's own time, inside its precondition, its effects and its edge. One object, TIME."""

    __slots__ = ()

    def __repr__(self) -> str:
        return "time"

    def __hash__(self) -> int:
        return 2

    def __reduce__(self) -> str:
        return "TIME"


@dataclass(frozen=True)
class FluentSymbol:
    """The value of one instance of a numeric fluent (`after`: its value after the edge's action)."""

    fluent: str
    key: tuple
    after: bool = False

    def __repr__(self) -> str:
        shown = f"{self.fluent}({', '.join(map(str, self.key))})" if self.key else self.fluent
        return shown + ("'" if self.after else "")

    @property
    def instance(self) -> tuple[str, tuple]:
        return self.fluent, self.key


@dataclass(frozen=True)
class Register:
    """A numeric register: a real-valued pi variable or a numeric parameter, one per (variable, site).
    `site` numbers the program points that introduce registers in the order grounding meets them, so
    the register's name is the same in every run."""

    var: ir.Var
    site: int
    alternate: bool = False  # the other of two registers of one site (`count(n - 1)` from count itself)

    def __repr__(self) -> str:
        return f"{self.var.name}#{self.site}{'b' if self.alternate else ''}"

    def __hash__(self) -> int:
        """The dataclass's hash, computed once (a register keys the coefficients of every term over it)."""
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((self.var, self.site, self.alternate))
            object.__setattr__(self, "_hash", h)
        return h

    def __getstate__(self) -> dict:
        return {"var": self.var, "site": self.site, "alternate": self.alternate}  # a copy's variable hashes anew


def register_order(registers) -> tuple:
    """Registers in an order that is the same in every run (sets of them are not: their hashes are
    those of variables and strings)."""
    return tuple(sorted(registers, key=repr))


NOW = NowSymbol()
TIME = TimeSymbol()
_NOT_REGISTERS = (NowSymbol, TimeSymbol, FluentSymbol)


def is_register(sym) -> bool:
    """A register or a pass's copy of one (every symbol but now, time and numeric fluents)."""
    return not isinstance(sym, _NOT_REGISTERS)


def substitute(lin: Lin, lookup: Callable[[object], Lin | None]) -> Lin:
    """lin with every symbol s for which lookup(s) is a Lin replaced by it (the others kept)."""
    return replace(lin, lookup)


def substitute_values(lin: Lin, values: dict) -> Lin:
    """lin with the symbols in `values` (symbol -> Lin) replaced (lin itself when it has none of them)."""
    return lin if values.keys().isdisjoint(lin.coeffs) else replace(lin, values.get)


# ---- residual formulas
@dataclass(frozen=True)
class RLit:
    fluent: str
    key: tuple
    positive: bool


@dataclass(frozen=True)
class RLin:
    lin: Lin  # lin op 0
    op: str  # <= < = !=

    def __hash__(self) -> int:
        """The dataclass's hash, computed once (a conjunction hashes its parts to drop repeats)."""
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((self.lin, self.op))
            object.__setattr__(self, "_hash", h)
        return h

    def __getstate__(self) -> dict:
        return {"lin": self.lin, "op": self.op}  # a copy hashes anew


class _Cached:
    """A residual's hash, computed once (residuals are shared, deep, and used as dictionary keys).
    `_flat` (set by r_and and r_or on what they build): the conjunction or disjunction is its own
    normal form (no part of its own kind, no TRUE/FALSE part, no part twice, not one part), so
    rebuilding it from the same parts would give it back (substitute_residual keeps it)."""

    def __hash__(self) -> int:
        h = self.__dict__.get("_hash")
        if h is None:
            h = hash((type(self).__name__, self.args))
            object.__setattr__(self, "_hash", h)
        return h


@dataclass(frozen=True)
class RAnd(_Cached):
    args: tuple

    __hash__ = _Cached.__hash__


@dataclass(frozen=True)
class ROr(_Cached):
    args: tuple

    __hash__ = _Cached.__hash__


Residual = RLit | RLin | RAnd | ROr
TRUE = RAnd(())
FALSE = ROr(())


def r_and(parts) -> Residual:
    flat = []
    for p in parts:
        if type(p) is RAnd:  # TRUE among them: no part
            flat.extend(p.args)
        elif type(p) is ROr and not p.args:  # FALSE
            return FALSE
        else:
            flat.append(p)
    return flat[0] if len(flat) == 1 else _flat(RAnd(tuple(dict.fromkeys(flat))))


def r_or(parts) -> Residual:
    flat = []
    for p in parts:
        if type(p) is ROr:  # FALSE among them: no part
            flat.extend(p.args)
        elif type(p) is RAnd and not p.args:  # TRUE
            return TRUE
        else:
            flat.append(p)
    return flat[0] if len(flat) == 1 else _flat(ROr(tuple(dict.fromkeys(flat))))


def _flat(r: RAnd | ROr) -> RAnd | ROr:
    """r, marked as its own normal form (_Cached) unless duplicates left it one part."""
    if len(r.args) != 1:
        object.__setattr__(r, "_flat", True)
    return r


def is_true(r: Residual) -> bool:
    """r == TRUE, without the dataclass comparison (chain compression asks it of every edge)."""
    return type(r) is RAnd and not r.args


def is_false(r: Residual) -> bool:
    """r == FALSE, as is_true."""
    return type(r) is ROr and not r.args


def r_not(g: Residual) -> Residual:
    """The negation, pushed to the literals and constraints."""
    if g == TRUE:
        return FALSE
    if isinstance(g, RLit):
        return RLit(g.fluent, g.key, not g.positive)
    if isinstance(g, RLin):
        if g.op in ("=", "!="):
            return RLin(g.lin, "!=" if g.op == "=" else "=")
        return RLin(-g.lin, "<" if g.op == "<=" else "<=")
    if isinstance(g, RAnd):
        return r_or([r_not(a) for a in g.args])
    return r_and([r_not(a) for a in g.args])


def r_constraint(lin: Lin, op: str) -> Residual:
    """`lin op 0`, decided when it has no unknowns."""
    truth = ground_truth((lin, op))
    if truth is None:
        return RLin(lin, op)
    return TRUE if truth else FALSE


def substitute_residual(r: Residual, lookup: Callable[[object], Lin | None],
                        literal: Callable[[str, tuple], bool | None] | None = None) -> Residual:
    """The residual with the symbols substituted (`substitute`), the constraints that became ground
    decided, and the literals whose instance `literal` knows (True/False) decided."""
    kind = type(r)
    if kind is RLit:
        known = literal(r.fluent, r.key) if literal is not None else None
        return r if known is None else (TRUE if known == r.positive else FALSE)
    if kind is RLin:
        lin = replace(r.lin, lookup)
        return r if lin is r.lin and lin.coeffs else r_constraint(lin, r.op)
    if kind is RAnd or kind is ROr:
        if not r.args:  # TRUE, FALSE
            return r
        parts = [substitute_residual(a, lookup, literal) for a in r.args]
        if r.__dict__.get("_flat") and all(p is a for p, a in zip(parts, r.args)):
            return r  # nothing changed: r_and/r_or would rebuild r itself
        return r_and(parts) if kind is RAnd else r_or(parts)
    raise AssertionError(r)  # pragma: no cover


def residual_symbols(r: Residual) -> set:
    """The symbols a residual's constraints mention."""
    kind = type(r)
    if kind is RLin:
        return set(r.lin.coeffs)
    out: set = set()
    if kind is RAnd or kind is ROr:
        for a in r.args:  # mostly literals and constraints: those without a call
            if type(a) is RLin:
                out.update(a.lin.coeffs)
            elif type(a) is not RLit:
                out |= residual_symbols(a)
    return out


# ---- the automaton
@dataclass
class Eps:
    src: int
    dst: int
    guard: Residual
    binds: tuple[tuple[object, Lin], ...]  # register := value, evaluated at the source
    span: object = None
    fresh: tuple = ()  # registers given a new, unconstrained value here (real-valued pi variables)
    where: tuple = ()  # a test's edge: (variable name, object or number) of its own variables (explanations)
    eid: int = -1  # the edge's id in its automaton (given by Automaton)


@dataclass
class ActEdge:
    """One action (as grounded) or, after `chains.compress`, a chain of actions taken in one step."""

    src: int
    dst: int
    action: GroundAction  # the first action
    time: Lin  # the time of the last action
    guard: Residual
    span: object = None
    chain: tuple = ()  # all actions, in order (compressed edges)
    # the edge's own effects: a chain's net effects (compressed edges), one case of an action's conditional
    # effects (the guard holds that case's conditions), or the action's effects in this edge's object state
    # when they are not Automaton.effects[action] (a value, pattern or condition reads an object-valued
    # fluent); None only when they are exactly Automaton.effects[action]
    effects: Effects | None = None
    binds: tuple = ()  # register bindings made along the chain (compressed edges), to the chain's own copies
    outs: tuple = ()  # (register, value): what the registers the chain defines hold at its end (compressed edges)
    eid: int = -1  # the edge's id in its automaton (given by Automaton)
    # per action of `actions`, the objects the typed pi variables in scope there are bound to: ((pi_site(v),
    # object text), ...); plain data for the re-timing's hints (runtime/search.py), empty when not recorded
    scopes: tuple = ()

    @property
    def actions(self) -> tuple:
        return self.chain or (self.action,)


def pi_site(var: ir.Var) -> tuple:
    """A typed pi variable as plain data, the same in every pass and in the runtime: (name, line, column)."""
    span = var.span
    return (var.name, span.line, span.column) if span is not None else (var.name, 0, 0)


class Decoded(list):
    """The ground actions of a decoded solver answer, in order, with `scopes`: per action, the objects
    of the typed pi variables in scope on the edge that performs it (ActEdge.scopes; () when unknown)."""

    def __init__(self, edges=()) -> None:
        edges = list(edges)
        super().__init__(a for e in edges for a in e.actions)
        self.scopes = tuple(s for e in edges for s in (e.scopes if len(e.scopes) == len(e.actions)
                                                        else ((),) * len(e.actions)))


Edge = Eps | ActEdge


@dataclass
class Node:
    index: int
    registers: tuple  # registers in scope (kept across an action into this node), in a fixed order (register_order)
    ostate: tuple  # values of the finite-sorted functional fluents
    final: bool = False
    eps: list[Eps] = field(default_factory=list)
    acts: list[ActEdge] = field(default_factory=list)
    label: str = ""


@dataclass
class Effects:
    """The successor state axioms instantiated for one ground action."""

    adds: list[tuple[str, tuple]]
    dels: list[tuple[str, tuple]]
    numeric: list[tuple[str, tuple, Lin]]  # fluent, key, new value over pre-state symbols and TIME


@dataclass
class Automaton:
    model: ir.Model
    nodes: list[Node]
    root: int
    effects: dict[GroundAction, Effects]
    registers: dict[object, str]  # register -> readable name
    constants: list[Fraction]  # every number of the program and its data (for bounds)
    # None: the automaton holds every execution of the program; N: every execution of at most N actions,
    # and maybe not longer ones (grounding left out return stacks too deep to end within N: passes/ground.py)
    within: int | None = None
    # the analyses of this automaton (compiler/passes/horizon.py), each computed once: an automaton is
    # complete when it is built (every pass builds a new one), so what is read off it never changes
    analyses: dict = field(default_factory=dict, compare=False, repr=False)
    # a pass whose edges are all those of another automaton (kept, dropped or copied with their ids) says so:
    # no edge to give an id then
    ids_kept: InitVar[bool] = False

    def __post_init__(self, ids_kept: bool) -> None:
        """Give the edges without an id one: after the greatest id already given (edges a pass
        keeps from the automaton before keep theirs)."""
        if ids_kept:
            return
        for n in self.nodes:  # (a plain loop: most automata are built by passes that keep every edge's id)
            for e in n.eps:
                if e.eid < 0:
                    return self._number_edges()
            for e in n.acts:
                if e.eid < 0:
                    return self._number_edges()

    def _number_edges(self) -> None:
        edges = [e for n in self.nodes for e in (*n.eps, *n.acts)]
        nxt = max(e.eid for e in edges) + 1
        for e in edges:
            if e.eid < 0:
                e.eid = nxt
                nxt += 1

    def all_effects(self) -> list[Effects]:
        """Every ground action's effects and every edge's own (a chain's net effects, or one case of
        conditional effects): what some execution may make."""
        return [*self.effects.values(), *(e.effects for n in self.nodes for e in n.acts if e.effects is not None)]


def edge_constants(nodes: list[Node]) -> set:
    """The sizes of the linear expressions the MILP will see (`a(1 + 1 + ... + 1)` has time 10, though
    its largest literal is 1): each one's constant plus its coefficients, so the model's time bound
    covers every time a program can state."""
    whole: set[int] = set()  # the whole sizes as ints (Fraction arithmetic and hashing cost microseconds)
    out: set[Fraction] = set()
    seen: set[int] = set()  # ids of the Lins and residuals done (edges share them; the nodes keep them alive)

    def add(lin: Lin) -> None:
        if id(lin) in seen:
            return
        seen.add(id(lin))
        size = whole_int(lin.const)
        if size is not None:
            size = abs(size)
            for c in lin.coeffs.values():
                n = whole_int(c)
                if n is None:
                    break
                size += abs(n)
            else:
                whole.add(size)
                return
        out.add(abs(lin.const) + sum(abs(c) for c in lin.coeffs.values()))

    def walk(r) -> None:
        if isinstance(r, RLin):
            add(r.lin)
        elif isinstance(r, (RAnd, ROr)) and id(r) not in seen:
            seen.add(id(r))
            for a in r.args:
                walk(a)

    for n in nodes:
        for e in (*n.eps, *n.acts):
            walk(e.guard)
            for _, v in e.binds:
                add(v)
            if isinstance(e, ActEdge):
                add(e.time)
    return out | {Fraction(n) for n in whole}


def closed_over_eps(nodes: list[Node], sets: dict[int, set]) -> dict[int, set]:
    """`sets` (state -> a set) made closed along action-free edges, in place: every state's set takes in
    the sets of the states with an action-free edge into it, to a fixed point (what reaches a state
    through its action edges, or the start, carried on through the tests after it)."""
    changed = True
    while changed:
        changed = False
        for n in nodes:
            for e in n.eps:
                if not sets[n.index] <= sets[e.dst]:
                    sets[e.dst] |= sets[n.index]
                    changed = True
    return sets
