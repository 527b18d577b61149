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
    NOW,
    TIME,
    ActEdge,
    Automaton,
    Effects,
    Eps,
    FluentSymbol,
    Node,
    RLin,
    is_false,
    is_true,
    r_and,
    substitute,
    substitute_residual,
)
from tgolc.compiler.semantics.linear import Lin, ground_truth

MAX_CHAIN = 64
_START_NOW = Lin.var(NOW)  # `now` where a chain starts: substituting it for itself changes nothing


def compress(aut: Automaton, deadline: Deadline = NO_DEADLINE) -> Automaton:
    compressor = _Compressor(aut, _anchors(aut), deadline)
    while True:
        try:
            return compressor.run()
        except _Split as s:
            compressor.split(s.node)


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
    own: dict = field(default_factory=dict)  # register -> Lin.var(Local(register)), made once per chain

    def value(self, sym) -> Lin | None:
        """What sym (not TIME) stands for over the chain's starting boundary (None: itself). Every
        expression of the chain is substituted through here, so this also notes the registers it reads."""
        if sym is NOW:
            return None if self.now is _START_NOW else self.now
        if isinstance(sym, FluentSymbol):
            return self.num.get(sym.instance)
        if sym is TIME:
            return None
        self.read.add(sym)
        if self.local and sym in self.bound:
            own = self.own.get(sym)
            if own is None:
                own = self.own[sym] = Lin.var(Local(sym))
            return own
        return None


@dataclass(frozen=True)
class Local:
    """A register as a chain of actions defines it: its own copy, so that the value the register holds
    where the chain starts (carried from earlier steps, read on other ways on) is not overwritten."""

    register: object

    def __repr__(self) -> str:
        return f"{self.register!r}'"


class _Compressor:
    """Walks the ways on from every anchor, in order; a walk that must be cut (`_Split`) makes its node an
    anchor and the run starts again. The ways from an anchor are kept across runs until a new anchor lies
    on one of them (a walk depends only on the anchors it passes), so a deep stack cut every 64 actions
    is walked about once, not once per cut, with the same result as walking everything again."""

    def __init__(self, aut: Automaton, anchors: set[int], deadline: Deadline = NO_DEADLINE):
        self.aut = aut
        self.anchors = anchors
        self.deadline = deadline
        self.ways: dict[int, tuple[list, set]] = {}  # anchor -> (per edge out: (end, walk) or None, nodes passed)

    def split(self, node: int) -> None:
        self.anchors.add(node)
        for a in [a for a, (_, passed) in self.ways.items() if node in passed]:
            del self.ways[a]

    def run(self) -> Automaton:
        old = self.aut.nodes
        order = sorted(self.anchors)
        for a in order:
            if a not in self.ways:
                self.deadline.check("grounding")  # per anchor walked: a time limit is kept within one walk's cost
                passed: set[int] = set()
                self.ways[a] = ([self.segment(first, passed) for first in [*old[a].eps, *old[a].acts]], passed)
        index = {n: i for i, n in enumerate(order)}
        nodes = [Node(index[n], old[n].registers, old[n].ostate, old[n].final, label=old[n].label) for n in order]
        for a in order:
            self.deadline.check("grounding")
            for way in self.ways[a][0]:
                if way is not None:
                    end, walk = way
                    self.emit(nodes, index[a], index[end], walk)
        return Automaton(self.aut.model, nodes, index[self.aut.root], self.aut.effects, self.aut.registers,
                         self.aut.constants, within=self.aut.within)

    def segment(self, first, passed: set[int], local: bool = True):
        """The walk from an anchor along `first` to the next anchor: (that anchor, the walk), None when a
        guard on the way is false; adds the nodes it reaches to `passed`."""
        walk = _Walk(_START_NOW, {}, {}, [], [], [], set(), set(), local)
        edge, steps = first, 0
        nodes, anchors = self.aut.nodes, self.anchors
        while True:
            if not self.step(walk, edge):
                return None
            steps += 1
            node = edge.dst
            passed.add(node)
            if node in anchors:
                if local and not walk.chain:  # an action-free path: its bindings are the boundary's own
                    return self.segment(first, passed, local=False)
                return node, walk
            if steps >= MAX_CHAIN:
                raise _Split(node)
            here = nodes[node]
            edge = here.eps[0] if here.eps else here.acts[0]
            fresh = getattr(edge, "fresh", ())
            if edge.binds or fresh:
                defs = [r for r, _ in edge.binds] + list(fresh)
                if any(r in walk.read or r in walk.bound for r in defs):
                    raise _Split(node)

    # ----------------------------------------------------------------- one edge of the chain
    def step(self, w: _Walk, e) -> bool:
        """Add an edge to the walk; False if its guard is already known to be false."""
        if not is_true(e.guard):  # (most edges of a chain have none: nothing to substitute, nothing to add)
            guard = substitute_residual(e.guard, w.value, lambda f, key: w.rel.get((f, key)))
            if is_false(guard):
                return False
            w.guards.append(guard)
        if isinstance(e, Eps):
            w.bound.update(e.fresh)
            for r, val in e.binds:
                value = substitute(val, w.value)
                w.bound.add(r)
                w.binds.append((Local(r) if w.local else r, value))
            return True
        time = substitute(e.time, w.value)
        if time != w.now:  # start(s) <= time(a), for every action of the chain (true when they are equal)
            monotone = RLin(w.now - time, "<=")
            c = ground_truth((monotone.lin, "<="))
            if c is False:
                return False
            if c is None:
                w.guards.append(monotone)
        eff = e.effects or self.aut.effects[e.action]  # an edge's own: one case of conditional effects
        if eff.numeric:  # an effect reads registers too (`fuel - d`, d a numeric argument)
            at_time = lambda sym: time if sym is TIME else w.value(sym)  # noqa: E731
            w.num.update({(f, key): substitute(val, at_time) for f, key, val in eff.numeric})
        for g in eff.dels:
            w.rel[g] = False
        for g in eff.adds:
            w.rel[g] = True
        w.now = time
        w.chain.append(e.action)
        w.scopes.append(e.scopes[0] if e.scopes else ())
        return True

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
        outs = tuple((r, w.own.get(r) or Lin.var(Local(r))) for r in sorted(w.bound, key=str))
        nodes[src].acts.append(ActEdge(src, dst, w.chain[0], w.now, guard, None, tuple(w.chain),
                                       Effects(adds, dels, numeric), tuple(w.binds), outs, scopes=tuple(w.scopes)))
