"""Drop the ways that cannot end.

In: an Automaton (as grounded, its static literals decided: compiler/passes/simplify.py). Out: the
same nodes, without the edges into states from which no final state is reachable (in a product of
concurrent branches, the many places where a branch locked for a step, or ending without one, is
stuck; in a sequential program, tests that no state can pass further on). No execution takes such
an edge, so no schedule changes; node indices and edge ids are kept.
"""
from __future__ import annotations

from tgolc.compiler.semantics.automaton import Automaton, Node


def without_dead_ends(aut: Automaton) -> Automaton:
    """aut without the edges into states that cannot reach a final state."""
    into: dict[int, list[int]] = {}
    for n in aut.nodes:
        for e in (*n.eps, *n.acts):
            into.setdefault(e.dst, []).append(n.index)
    live = {n.index for n in aut.nodes if n.final}
    stack = list(live)
    while stack:
        for m in into.get(stack.pop(), ()):
            if m not in live:
                live.add(m)
                stack.append(m)
    nodes = []
    for n in aut.nodes:
        eps = [e for e in n.eps if e.dst in live]
        acts = [e for e in n.acts if e.dst in live]
        # a node whose edges all stay is kept as it is (no pass changes a node once built)
        same = len(eps) == len(n.eps) and len(acts) == len(n.acts)
        nodes.append(n if same else Node(n.index, n.registers, n.ostate, n.final, eps, acts, n.label))
    return Automaton(aut.model, nodes, aut.root, aut.effects, aut.registers, aut.constants, ids_kept=True)
