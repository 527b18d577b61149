"""Compress the control automaton: every path between two choice points becomes one edge.

In: an Automaton from `ground` (one action per action edge, effects per ground action, times
over `now` and the action's own time). Out: an Automaton whose action edges are *chains*: one or
more actions between two choice points (states with several ways on, final states, the root),
with one guard, one time expression, register bindings and net effects, all over the variables of
the boundary where the chain starts (`now` is the time of the last action before it, numeric
fluents their values there). Action-free paths become single action-free edges.

Inside a chain every intermediate `now` is the time of the previous action, substituted; an
intermediate test on a relational fluent that an earlier action of the chain changed is decided
now; numeric effects compose linearly. So the MILP needs one step per chain, not per action:
coffee delivery becomes two steps per person (fetch and serve; return) instead of seven, with
the same executions. A chain is cut where a register would be bound after being read in it (its
one value per step could not serve both) and after MAX_CHAIN edges.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.semantics.automaton import (
    FALSE,
    NOW,
    TIME,
    ActEdge,
    Automaton,
    Effects,
    Eps,
    FluentSymbol,
    Node,
    RAnd,
    RLin,
    ROr,
    is_register,
    r_and,
    substitute,
    substitute_residual,
)
from tgolc.compiler.semantics.linear import Lin, ground_truth

MAX_CHAIN = 64
_START_NOW = Lin.var(NOW)  # `now` where a chain starts: substituting it for itself changes nothing


def compress(aut: Automaton, deadline: Deadline = NO_DEADLINE) -> Automaton:
    anchors = _anchors(aut)
    while True:
        deadline.check("grounding")
        try:
            return _Compressor(aut, anchors).run()
        except _Split as s:
            anchors.add(s.node)


class _Split(Exception):
    def __init__(self, node: int):
        self.node = node


def _anchors(aut: Automaton) -> set[int]:
    return {aut.root} | {n.index for n in aut.nodes if n.final or len(n.eps) + len(n.acts) != 1}


@dataclass
class _Walk:
    now: Lin
    rel: dict  # (fluent, key) -> bool, set by an earlier action of the chain
    num: dict  # (fluent, key) -> Lin, composed numeric values
    guards: list
    binds: list
    chain: list
    bound: set
    read: set
    local: bool = True  # registers the chain defines become its own copies (`Local`); off for action-free paths
    scopes: list = field(default_factory=list)  # per action of `chain`, its edge's ActEdge.scopes entry


@dataclass(frozen=True)
class Local:
    """A register as a chain of actions defines it: its own copy, so that the value the register holds
    where the chain starts (carried from earlier steps, read on other ways on) is not overwritten."""

    register: object

    def __repr__(self) -> str:
        return f"{self.register!r}'"


class _Compressor:
    def __init__(self, aut: Automaton, anchors: set[int]):
        self.aut = aut
        self.anchors = anchors

    def run(self) -> Automaton:
        old = self.aut.nodes
        index = {n: i for i, n in enumerate(sorted(self.anchors))}
        nodes = [Node(index[n], old[n].registers, old[n].ostate, old[n].final, label=old[n].label)
                 for n in sorted(self.anchors)]
        for a in sorted(self.anchors):
            for first in [*old[a].eps, *old[a].acts]:
                edge = self.segment(a, first)
                if edge is None:
                    continue
                end, walk = edge
                self.emit(nodes, index[a], index[end], walk)
        return Automaton(self.aut.model, nodes, index[self.aut.root], self.aut.effects, self.aut.registers,
                         self.aut.constants, within=self.aut.within)

    def segment(self, start: int, first, local: bool = True):
        walk = _Walk(_START_NOW, {}, {}, [], [], [], set(), set(), local)
        edge, steps = first, 0
        while True:
            if not self.step(walk, edge):
                return None
            steps += 1
            node = edge.dst
            if node in self.anchors:
                if local and not walk.chain:  # an action-free path: its bindings are the boundary's own
                    return self.segment(start, first, local=False)
                return node, walk
            if steps >= MAX_CHAIN:
                raise _Split(node)
            nxt = [*self.aut.nodes[node].eps, *self.aut.nodes[node].acts]
            edge = nxt[0]
            defs = [r for r, _ in getattr(edge, "binds", ())] + list(getattr(edge, "fresh", ()))
            if any(r in walk.read or r in walk.bound for r in defs):
                raise _Split(node)

    # ----------------------------------------------------------------- one edge of the chain
    def step(self, w: _Walk, e) -> bool:
        """Add an edge to the walk; False if its guard is already known to be false."""
        guard = self.residual(e.guard, w)
        if guard == FALSE:
            return False
        w.guards.append(guard)
        self.note_reads(e.guard, w)
        if isinstance(e, Eps):
            w.bound.update(e.fresh)
            for r, val in e.binds:
                self.note_lin(val, w)
                value = self.lin(val, w)
                w.bound.add(r)
                w.binds.append((Local(r) if w.local else r, value))
            return True
        time = self.lin(e.time, w)
        self.note_lin(e.time, w)
        if time != w.now:  # start(s) <= time(a), for every action of the chain (true when they are equal)
            monotone = RLin(w.now - time, "<=")
            c = ground_truth((monotone.lin, "<="))
            if c is False:
                return False
            if c is None:
                w.guards.append(monotone)
        eff = e.effects or self.aut.effects[e.action]  # an edge's own: one case of conditional effects
        for _, _, val in eff.numeric:  # an effect reads registers too (`fuel - d`, d a numeric argument)
            self.note_lin(val, w)
        new_num = {(f, key): self.lin(val, w, time) for f, key, val in eff.numeric}
        for g in eff.dels:
            w.rel[g] = False
        for g in eff.adds:
            w.rel[g] = True
        w.num.update(new_num)
        w.now = time
        w.chain.append(e.action)
        w.scopes.append(e.scopes[0] if e.scopes else ())
        return True

    def note_reads(self, r, w: _Walk) -> None:
        if isinstance(r, RLin):
            self.note_lin(r.lin, w)
        elif isinstance(r, (RAnd, ROr)):
            for a in r.args:
                self.note_reads(a, w)

    def note_lin(self, lin: Lin, w: _Walk) -> None:
        for sym in lin.coeffs:
            if is_register(sym):
                w.read.add(sym)

    def lin(self, lin: Lin, w: _Walk, time: Lin | None = None) -> Lin:
        """The expression over the chain's starting boundary."""
        return substitute(lin, lambda sym: self.lookup(sym, w, time))

    @staticmethod
    def lookup(sym, w: _Walk, time: Lin | None) -> Lin | None:
        if sym is NOW:
            return None if w.now is _START_NOW else w.now
        if sym is TIME:
            return time
        if isinstance(sym, FluentSymbol):
            return w.num.get(sym.instance)
        if w.local and sym in w.bound:
            return Lin.var(Local(sym))
        return None

    def residual(self, r, w: _Walk):
        return substitute_residual(r, lambda sym: self.lookup(sym, w, None), lambda f, key: w.rel.get((f, key)))

    # ----------------------------------------------------------------- the compressed edge
    def emit(self, nodes: list[Node], src: int, dst: int, w: _Walk) -> None:
        guard = r_and(w.guards)
        if not w.chain:
            bound = {r for r, _ in w.binds}
            fresh = tuple(sorted((r for r in w.bound if r not in bound), key=str))
            nodes[src].eps.append(Eps(src, dst, guard, tuple(w.binds), fresh=fresh))
            return
        adds = [g for g, v in w.rel.items() if v]
        dels = [g for g, v in w.rel.items() if not v]
        numeric = [(f, key, val) for (f, key), val in w.num.items()]
        outs = tuple((r, Lin.var(Local(r))) for r in sorted(w.bound, key=str))
        nodes[src].acts.append(ActEdge(src, dst, w.chain[0], w.now, guard, None, tuple(w.chain),
                                       Effects(adds, dels, numeric), tuple(w.binds), outs, scopes=tuple(w.scopes)))
