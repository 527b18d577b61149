"""The arc form: which programs the arc encoding (arcs.py) and the exact search (labels.py) serve, and the
reading of the automaton both rest on: once-groups, each state's time source, the fluents' makers, and
each action edge's slack register.

In: a compressed Automaton (and an objective). Out: `supports`/`arc_form` (None, or why not), and an
`ArcForm`, the analysis of one automaton with the substitutions the rows of its edges read.

This module imports no numeric library: the exact search proves its answers from it alone, with no
MILP built (pipeline._Run.exact_search); arcs.py builds the MILP on top of it (ArcEncoder is an
ArcForm). When the encoding applies is said in arcs.py's module docstring.
"""
from __future__ import annotations

from dataclasses import dataclass

from tgolc.compiler.passes.horizon import action_bounds, analysis, once_groups
from tgolc.compiler.semantics.automaton import (
    NOW,
    ActEdge,
    Automaton,
    FluentSymbol,
    RAnd,
    RLin,
    RLit,
    ROr,
    closed_over_eps,
    is_register,
)
from tgolc.compiler.semantics.linear import Lin


@dataclass
class _Analysis:
    group_of: dict[int, int]
    source: dict[int, object]  # state -> its time source: "start", ("group", g) or ("edge", id)
    increments: dict[int, dict]  # action edge id -> {(fluent, key): constant added}
    sinks: set[int]  # states without a way on that are reached through several time sources


def supports(aut: Automaton, objective) -> str | None:
    """None when the arc encoding can serve the program and the objective, else why not (capabilities
    as data: compiler/pipeline.py's choose_encoding asks every encoding before it picks one)."""
    why = arc_form(aut)
    if why is None and objective[0] == "expr" and _rewards_later_end(aut, objective[1]):
        why = (f"the objective `{objective[1].sense} ...` rewards a later end, and the arc encoding's end time "
               "is only bounded from below (by the last action)")
    return why


def _rewards_later_end(aut: Automaton, obj) -> bool:
    from tgolc.compiler.backends.milp.encode import objective_expression  # numpy: only for an `expr` objective
    w = float(objective_expression(aut, obj).coeffs.get(NOW, 0))
    return (obj.sense == "minimize" and w < 0) or (obj.sense == "maximize" and w > 0)


def arc_form(aut: Automaton) -> str | None:
    """None when the arc encoding applies to the automaton, else the reason it does not."""
    found = _analyse(aut)
    return found if isinstance(found, str) else None


def _analyse(aut: Automaton) -> _Analysis | str:
    """The arc encoding's reading of the automaton (or why it does not apply), once per automaton."""
    return analysis(aut, "arcs", lambda: _arc_analysis(aut))


def _arc_analysis(aut: Automaton) -> _Analysis | str:
    if action_bounds(aut)[1] is None:
        return "some cycle of the program passes no once-edge: a state may be visited more than once"
    groups = once_groups(aut)
    group_of = {i: g for g, ids in enumerate(groups) for i in ids}
    found = _time_sources(aut, group_of)
    if isinstance(found, str):
        return found
    source, sinks = found
    effects = _effects(aut)
    if isinstance(effects, str):
        return effects
    makers, breakers, increments = effects
    why = _undecidable_test(aut, groups, group_of, makers, breakers)
    return why if why is not None else _Analysis(group_of, source, increments, sinks)


def _time_sources(aut: Automaton, group_of: dict[int, int]) -> tuple[dict, set[int]] | str:
    """Each state's time source (the start, the once-group or the single other action edge that leads
    there), and the ends reached through several; or why some other state has several."""
    nodes = aut.nodes

    def key(e) -> object:
        return ("group", group_of[e.eid]) if e.eid in group_of else ("edge", e.eid)

    sources: dict[int, set] = {n.index: set() for n in nodes}
    sources[aut.root].add("start")
    for n in nodes:
        for e in n.acts:
            sources[e.dst].add(key(e))
    closed_over_eps(nodes, sources)
    source, sinks = {}, set()
    for n in nodes:
        if len(sources[n.index]) > 1:
            if n.eps or n.acts:
                return f"control state {n.label or n.index} is reached through several once-groups or edges"
            sinks.add(n.index)  # an end with several ways in: entered once, as nothing leaves it
        elif sources[n.index]:
            source[n.index] = next(iter(sources[n.index]))
    return source, sinks


def _effects(aut: Automaton) -> tuple[dict, dict, dict] | str:
    """The action edges that make each fluent instance true (makers) and false (breakers), and the
    constant each adds to each numeric fluent instance it changes; or why a change is not a constant."""
    makers: dict[tuple, set[int]] = {}
    breakers: dict[tuple, set[int]] = {}
    increments: dict[int, dict] = {}
    for n in aut.nodes:
        for e in n.acts:
            eff = e.effects or aut.effects[e.action]
            for g in eff.adds:
                makers.setdefault(g, set()).add(e.eid)
            for g in eff.dels:
                breakers.setdefault(g, set()).add(e.eid)
            inc = {}
            for f, k, val in eff.numeric:
                if not _plus_constant(val, f, k):
                    return f"the numeric fluent {f} changes by more than a constant"
                inc[(f, k)] = val.const
            increments[e.eid] = inc
    return makers, breakers, increments


def _plus_constant(val: Lin, f: str, k: tuple) -> bool:
    """Is val the fluent instance f(k) plus a constant (val - f(k) a constant)? Read off val's one
    coefficient, without building the difference (or the symbol: this runs once per action edge)."""
    if len(val.coeffs) != 1:
        return False
    (s, c), = val.coeffs.items()
    return c == 1 and type(s) is FluentSymbol and s.fluent == f and s.key == k and not s.after


def _undecidable_test(aut: Automaton, groups: list[set[int]], group_of: dict[int, int], makers: dict,
                      breakers: dict) -> str | None:
    """Why some guard's fluent literal is not decided by which edges are taken, or why a test or time
    reads a numeric fluent; None if neither."""
    nodes, after, facts = aut.nodes, {}, {}
    for n in nodes:
        for e in (*n.eps, *n.acts):
            lits, lins = _guard_parts(e.guard)
            for lit in lits:
                if lit is None:
                    return "a guard mixes fluent literals into a disjunction"
                g = (lit.fluent, lit.key)
                known = facts.get(g)  # (one look-up per literal: hashing g is most of the work here)
                if known is None:
                    known = facts[g] = (_initially(aut, g), makers.get(g, set()), bool(breakers.get(g)))
                initially, made, broken = known
                if initially:  # true from the start: the literal is constant unless something makes g false
                    if broken:
                        return f"the test `{lit.fluent}` needs the order of the edges, not just which are taken"
                    continue
                if not lit.positive:
                    if not (e.eid in group_of and made <= groups[group_of[e.eid]]):
                        return f"the test `not {lit.fluent}` needs the order of the edges, not just which are taken"
                    continue
                if broken or e.eid in made:
                    return f"the test `{lit.fluent}` needs the order of the edges, not just which are taken"
                if e.dst not in after:
                    after[e.dst] = _reachable_edges(nodes, e.dst)
                if made & after[e.dst]:
                    return f"the test `{lit.fluent}` needs the order of the edges, not just which are taken"
            if isinstance(e, ActEdge):
                lins.append(e.time)
            for c in lins:
                for s in c.coeffs:
                    if isinstance(s, FluentSymbol):
                        return "a test or time reads a numeric fluent"
    return None


def _initially(aut: Automaton, g) -> bool:
    fl = aut.model.fluents[g[0]]
    return bool(fl.initial.get(g[1], fl.default))


def _literals(guard) -> list:
    """The fluent literals of a guard that every way through it requires; None marks one inside a disjunction."""
    return _guard_parts(guard)[0]


def _guard_parts(guard, lits: list | None = None, lins: list | None = None, inside: bool = False
                 ) -> tuple[list, list[Lin]]:
    """The guard's fluent literals in order (None for each inside a disjunction) and its linear
    expressions, in one walk."""
    lits = [] if lits is None else lits
    lins = [] if lins is None else lins
    if isinstance(guard, RLit):
        lits.append(None if inside else guard)
    elif isinstance(guard, RLin):
        lins.append(guard.lin)
    elif isinstance(guard, (RAnd, ROr)):
        inside = inside or isinstance(guard, ROr)
        for a in guard.args:
            _guard_parts(a, lits, lins, inside)
    return lits, lins


def _reachable_edges(nodes, start: int) -> set[int]:
    seen, stack, edges = {start}, [start], set()
    while stack:
        n = nodes[stack.pop()]
        for e in (*n.eps, *n.acts):
            edges.add(e.eid)
            if e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return edges


class ArcForm:
    """The arc form's reading of one automaton (`a`: its _Analysis) and the edges' slack registers; raises
    ValueError when the encoding does not apply (callers ask `supports` first)."""

    def __init__(self, aut: Automaton, objective):
        found = _analyse(aut)
        if isinstance(found, str) or supports(aut, objective) is not None:
            raise ValueError(supports(aut, objective))
        self.a = found
        self.aut = aut
        self.objective = objective
        self._fresh: dict[int, frozenset] = {}
        self.ways_in: dict[int, list] = {}
        for n in aut.nodes:
            for e in (*n.eps, *n.acts):
                self.ways_in.setdefault(e.dst, []).append(e)

    def key(self, e) -> object:
        """The edge's time source: its once-group, or itself."""
        return ("group", self.a.group_of[e.eid]) if e.eid in self.a.group_of else ("edge", e.eid)

    def slack_register(self, e: ActEdge, time: dict, kept) -> tuple[object, object] | None:
        """The edge's slack (ArcEncoder.slack): the first register of its time's coefficients `time` (the time
        over the symbols where its chain starts) that every way into its source gives a fresh value, that
        its destination does not keep, and that no value the destination keeps reads (`kept()`: those
        values' coefficients, asked only when needed); (register, its coefficient) or None."""
        fresh = self.fresh_on_entry(e.src)
        if not fresh:
            return None
        registers, later = self.aut.nodes[e.dst].registers, None
        for r, c in time.items():
            if r not in fresh or r in registers:
                continue
            if later is None:
                later = kept()
            if any(r in v for v in later):
                continue
            return r, c
        return None

    def fresh_on_entry(self, n: int) -> frozenset:
        """The registers that every way into state n gives a fresh value (none when a way in is an action
        edge, or there is none), once per state: `slack` asks it of every edge that leaves n."""
        if n not in self._fresh:
            ways = self.ways_in.get(n, [])
            if not ways or any(isinstance(f, ActEdge) for f in ways):
                self._fresh[n] = frozenset()
            else:
                self._fresh[n] = frozenset(r for r in ways[0].fresh if is_register(r) and all(r in f.fresh for f in ways))
        return self._fresh[n]
