"""The control automaton of what a program can still do after an executed prefix.

In: a ground Automaton (compiler.passes.ground, not yet compressed) and the actions that happened,
with their observed times. Out: an Automaton whose root stands for "everything has happened": its
action-free edges lead to every state in which the program can be after performing exactly those
actions, each edge carrying the values the prefix gave the registers live there and the
constraints it left on the values it did not fix; the model's start time becomes the time of the
last observed action and the fluents' initial values their values after the prefix. Compiling it
(compiler.api.continue_model) is "the MILP with the executed prefix fixed": every continuation,
optimised over in one solve.

The walk mirrors the reference semantics' timeline (runtime/timeline.py) symbolically: `now`
after an observed action is its observed time; a register bound to a value is that value (a
linear expression over the pi variables still unknown); an action's program time that is a
constant different from the observation is a *deviation* (the world took longer than the model
says): accepted, and the program continues from what happened, exactly as the timeline does;
otherwise its time must equal the observation (a constraint on the unknowns). Re-entering a pi
renames the earlier unknown, which stays an existential variable of the constraints it is in.

`None` when the walk meets something it does not model (a numeric fluent whose value after the
prefix is not a constant, end states with different fluent values, too many branches): the
caller then uses the interpreter's search.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction

from tgolc.compiler.passes.numargs import unknown_arguments
from tgolc.compiler.semantics.automaton import (
    FALSE,
    NOW,
    TIME,
    TRUE,
    ActEdge,
    Automaton,
    Eps,
    FluentSymbol,
    Node,
    RAnd,
    RLin,
    ROr,
    r_and,
    substitute,
    substitute_residual,
    substitute_values,
)
from tgolc.compiler.semantics.linear import Lin

MAX_TRANSITIONS = 200_000


@dataclass(frozen=True)
class Done:
    """One way the program can have performed the prefix (runtime.trace.TimedAction-like items)."""

    node: int
    values: dict  # register -> Lin over unknowns
    pending: tuple  # residual constraints on the unknowns
    rel: dict  # (fluent, key) -> bool, for instances the prefix changed
    num: dict  # (fluent, key) -> Fraction


class _GiveUp(Exception):
    pass


@dataclass(frozen=True)
class Before:
    """The value an unknown had before its pi was entered again (an existential variable)."""

    n: int
    register: object

    def __repr__(self) -> str:
        return f"{self.register!r}'{self.n}"


def after_prefix(aut: Automaton, executed: list, world: dict | None = None) -> Automaton | None:
    """The automaton of the continuations of `executed` (objects with .name, .args (str), .time).
    `world`: its exogenous actions (compiler.passes.ground.world_actions): the world performed them,
    where they are, before the program's next step, as the reference semantics has it.
    None also for a program with numeric action arguments over unknowns (compiler/passes/numargs.py):
    a continuation's steps must name their arguments' values, which the re-timing of a compile solves
    but the monitor's timeline does not; the monitor then uses the interpreter's search."""
    if unknown_arguments(aut):
        return None
    if not executed:
        return aut
    walker = _Walker(aut, executed, world or {})
    try:
        ends = walker.run()
    except _GiveUp:
        return None
    if not ends:
        return _empty(aut, executed)
    first = ends[0]
    if any(e.rel != first.rel or e.num != first.num for e in ends):
        return None
    nodes = list(aut.nodes)
    root = Node(len(nodes), (), aut.nodes[first.node].ostate, label="after the executed prefix")
    for d in ends:
        binds = tuple((r, d.values[r]) for r in sorted(aut.nodes[d.node].registers, key=str) if r in d.values)
        root.eps.append(Eps(root.index, d.node, r_and(list(d.pending)), binds))
    nodes.append(root)
    return Automaton(_model_after(aut, executed, first), nodes, root.index, aut.effects, {**aut.registers, **walker.names},
                     sorted(set(aut.constants) | {abs(Fraction(a.time)) for a in executed}))


def _empty(aut: Automaton, executed: list) -> Automaton:
    """No way to perform the prefix: an automaton without a final state."""
    root = Node(len(aut.nodes), (), (), label="the prefix cannot be performed")
    return Automaton(replace(aut.model, start=Fraction(executed[-1].time)), list(aut.nodes) + [root], root.index,
                     aut.effects, aut.registers, aut.constants)


def _model_after(aut: Automaton, executed: list, done: Done):
    model = aut.model
    fluents = dict(model.fluents)
    for (name, key), value in [*done.rel.items(), *done.num.items()]:
        fl = fluents[name]
        fluents[name] = replace(fl, initial={**fl.initial, key: value})
    return replace(model, start=Fraction(executed[-1].time), fluents=fluents)


class _Walker:
    def __init__(self, aut: Automaton, executed: list, world: dict):
        self.aut = aut
        self.executed = executed
        self.world = {(ga.name, tuple(map(str, ga.args))): (ga, guard) for ga, (guard, _) in world.items()}
        self.transitions = 0
        self.renamed = 0
        self.names: dict = {}  # readable names of the renamed unknowns

    def run(self) -> list[Done]:
        ends: list[Done] = []
        start = _State(self.aut.root, 0, {}, (), {}, {}, self.aut.model.start)
        stack = [start]
        while stack:
            s = stack.pop()
            self.transitions += 1
            if self.transitions > MAX_TRANSITIONS:
                raise _GiveUp
            if s.i == len(self.executed):
                ends.append(Done(s.node, s.values, s.pending, s.rel, s.num))
                continue
            node = self.aut.nodes[s.node]
            want = self.executed[s.i]
            exogenous = self.world.get((want.name, tuple(want.args)))
            if exogenous is not None:  # the world acted here: the program stays where it is
                nxt = self.world_acts(s, *exogenous, Fraction(want.time))
                if nxt is not None:
                    stack.append(nxt)
                continue
            for e in reversed(node.acts):
                if e.action.name == want.name and tuple(map(str, e.action.args)) == tuple(want.args):
                    nxt = self.act(s, e, Fraction(want.time))
                    if nxt is not None:
                        stack.append(nxt)
            for e in reversed(node.eps):
                nxt = self.eps(s, e)
                if nxt is not None:
                    stack.append(nxt)
        return ends

    # ------------------------------------------------------------------ transitions
    def eps(self, s: _State, e: Eps) -> _State | None:
        values, pending = dict(s.values), list(s.pending)
        guard = self.residual(e.guard, s, None)
        if guard == FALSE:
            return None
        for r in e.fresh:
            values.pop(r, None)
            self.rename(r, values, pending)
        for r, val in e.binds:
            new = self.lin(val, s, None, values)
            self.rename(r, values, pending)
            values[r] = new
        if guard != TRUE:
            pending.append(guard)
        return _State(e.dst, s.i, values, tuple(pending), s.rel, s.num, s.now)

    def act(self, s: _State, e: ActEdge, observed: Fraction) -> _State | None:
        guard = self.residual(e.guard, s, observed)
        if guard == FALSE or observed < s.now:
            return None
        pending = list(s.pending) + ([guard] if guard != TRUE else [])
        time = self.lin(e.time, s, observed, s.values)
        if time.is_const:
            pass  # equal: on time; different: a deviation, accepted as the timeline does
        else:
            pending.append(RLin(time - Lin.num(observed), "="))
        eff = e.effects or self.aut.effects[e.action]  # an edge's own: one case of conditional effects
        rel = dict(s.rel)
        for g in eff.dels:
            rel[g] = False
        for g in eff.adds:
            rel[g] = True
        num = dict(s.num)
        for f, key, val in eff.numeric:
            v = self.lin(val, s, observed, s.values)
            if not v.is_const:
                raise _GiveUp
            num[(f, key)] = v.const
        return _State(e.dst, s.i + 1, s.values, tuple(pending), rel, num, observed)

    def world_acts(self, s: _State, ga, guard, observed: Fraction) -> _State | None:
        """An exogenous action at its observed time: its precondition and the time order must hold
        (residuals over the unknowns are kept), its effects apply; the control state is unchanged."""
        edge = ActEdge(s.node, s.node, ga, Lin.num(observed), guard)
        done = self.act(s, edge, observed)
        return None if done is None else replace(done, node=s.node)

    def rename(self, r, values: dict, pending: list) -> None:
        """r gets a new value: the old unknown r, where constraints or values still use it, becomes a copy."""
        if not any(_mentions(p, r) for p in pending) and not any(r in v.coeffs for v in values.values()):
            return
        self.renamed += 1
        old = Before(self.renamed, r)
        renamed = {r: Lin.var(old)}
        for k, v in values.items():
            values[k] = substitute_values(v, renamed)
        pending[:] = [substitute_residual(p, renamed.get) for p in pending]
        self.names[old] = f"{self.aut.registers.get(r, r)}'{self.renamed}"

    # ------------------------------------------------------------------ evaluation
    def lin(self, lin: Lin, s: _State, time: Fraction | None, values: dict) -> Lin:
        def lookup(sym) -> Lin | None:
            if sym is NOW:
                return Lin.num(s.now)
            if sym is TIME:
                return None if time is None else Lin.num(time)
            if isinstance(sym, FluentSymbol):
                return Lin.num(self.numeric(s, sym.instance))
            return values.get(sym)

        return substitute(lin, lookup)

    def numeric(self, s: _State, g) -> Fraction:
        if g in s.num:
            return s.num[g]
        fl = self.aut.model.fluents[g[0]]
        return Fraction(fl.initial.get(g[1], fl.default))

    def relational(self, s: _State, g) -> bool:
        if g in s.rel:
            return s.rel[g]
        fl = self.aut.model.fluents[g[0]]
        return bool(fl.initial.get(g[1], fl.default))

    def residual(self, r, s: _State, time: Fraction | None):
        return substitute_residual(r, lambda sym: self.lin(Lin.var(sym), s, time, s.values),
                                   lambda f, key: self.relational(s, (f, key)))


@dataclass(frozen=True)
class _State:
    node: int
    i: int  # actions of the prefix performed
    values: dict
    pending: tuple
    rel: dict
    num: dict
    now: Fraction


def _mentions(r, sym) -> bool:
    match r:
        case RLin(lin=lin):
            return sym in lin.coeffs
        case RAnd(args=args) | ROr(args=args):
            return any(_mentions(a, sym) for a in args)
    return False
