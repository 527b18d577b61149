"""The registers live at each control state.

In: an Automaton. Out: the same automaton (nodes, edges and their ids) with `Node.registers` the
registers live there (in `register_order`): read on some way on before anything rebinds them. Only live registers are
carried from one step to the next.
"""
from __future__ import annotations

from tgolc.compiler.semantics.automaton import ActEdge, Automaton, Node, is_register, register_order, residual_symbols


def live_registers(aut: Automaton) -> Automaton:
    uses: dict[int, set] = {}  # edge id -> registers it reads
    defs: dict[int, set] = {}  # edge id -> registers it (re)defines
    for n in aut.nodes:
        for e in (*n.eps, *n.acts):
            read = residual_symbols(e.guard)
            if isinstance(e, ActEdge):
                read |= set(e.time.coeffs)
                defs[e.eid] = set()
            else:
                for _, v in e.binds:
                    read |= set(v.coeffs)
                defs[e.eid] = {r for r, _ in e.binds} | set(e.fresh)
            uses[e.eid] = {s for s in read if is_register(s)}
    live: dict[int, set] = {n.index: set() for n in aut.nodes}
    changed = True
    while changed:
        changed = False
        for n in reversed(aut.nodes):
            new = set()
            for e in (*n.eps, *n.acts):
                new |= uses[e.eid] | (live[e.dst] - defs[e.eid])
            if new != live[n.index]:
                live[n.index] = new
                changed = True
    nodes = [Node(n.index, register_order(live[n.index]), n.ostate, n.final, n.eps, n.acts, n.label) for n in aut.nodes]
    return Automaton(aut.model, nodes, aut.root, aut.effects, aut.registers, aut.constants)
