"""Bounds on the number of actions of an execution, read off the control automaton.

In: an Automaton. Out: (shortest, longest) numbers of actions on a path from the root to a final
node; longest is None when a cycle through actions makes executions unbounded, shortest is None
when no final node is reachable at all.
"""
from __future__ import annotations

from compiler.passes.ground import Automaton


def action_bounds(aut: Automaton) -> tuple[int | None, int | None]:
    nodes = aut.nodes
    succ = {n.index: [(e.dst, 0) for e in n.eps] + [(e.dst, 1) for e in n.acts] for n in nodes}
    order, state = [], {}
    cyclic = False
    for start in [aut.root]:
        stack = [(start, iter(succ[start]))]
        state[start] = 1
        while stack:
            n, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                state[n] = 2
                order.append(n)
                stack.pop()
                continue
            m, _ = nxt
            if state.get(m) == 1:
                cyclic = True
            elif m not in state:
                state[m] = 1
                stack.append((m, iter(succ[m])))
    INF = float("inf")
    shortest = {n: (0 if nodes[n].final else INF) for n in order}
    longest = {n: (0 if nodes[n].final else -INF) for n in order}
    # Bellman-Ford style relaxation for shortest (handles cycles); longest only when acyclic
    changed = True
    while changed:
        changed = False
        for n in order:
            for m, w in succ[n]:
                if shortest.get(m, INF) + w < shortest[n]:
                    shortest[n] = shortest[m] + w
                    changed = True
    if not cyclic:
        for n in order:  # reverse topological order: successors first
            for m, w in succ[n]:
                longest[n] = max(longest[n], longest.get(m, -INF) + w)
    s = shortest[aut.root]
    if s == INF:
        return None, None
    return int(s), (int(longest[aut.root]) if not cyclic else None)
