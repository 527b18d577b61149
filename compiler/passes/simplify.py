"""Decide the literals of fluent instances that no ground action changes.

In: an Automaton (as grounded: compiler/passes/ground.py). Out: an Automaton with the same nodes
and effects whose guards have every literal of such an instance replaced by its initial value (it
keeps that value in every execution: `not some l, l' (going(l, l'))` leaves only the pairs the
robot can travel between), and without the edges whose guard became false. Edges keep their ids.
"""
from __future__ import annotations

from dataclasses import replace

from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.semantics.automaton import (
    FALSE,
    TRUE,
    Automaton,
    Node,
    RAnd,
    RLin,
    RLit,
    ROr,
    is_false,
    r_and,
    r_or,
)


def static_literals(aut: Automaton, deadline: Deadline = NO_DEADLINE) -> Automaton:
    changed = {g for eff in aut.all_effects() for g in (*eff.adds, *eff.dels)}
    model = aut.model
    memo: dict[int, tuple] = {}  # id(residual) -> (residual, simplified): guards are shared between edges

    def simplify(r):
        hit = memo.get(id(r))
        if hit is not None and hit[0] is r:
            return hit[1]
        match r:
            case RLit(fluent=f, key=key, positive=pos) if (f, key) not in changed:
                fl = model.fluents[f]
                out = TRUE if bool(fl.initial.get(key, fl.default)) == pos else FALSE
            case RAnd(args=args):
                out = _rebuilt(r, args, _simplified(args, simplify), r_and)
            case ROr(args=args):
                out = _rebuilt(r, args, _simplified(args, simplify), r_or)
            case _:
                out = r
        memo[id(r)] = (r, out)
        return out

    def kept(edges):
        """The edges with their guards simplified, the false ones dropped; `edges` itself when none changes."""
        out = []
        same = True
        for e in edges:
            guard = simplify(e.guard)
            if is_false(guard):
                same = False
            elif guard is e.guard:
                out.append(e)
            else:
                same = False
                out.append(replace(e, guard=guard))
        return edges if same else out

    nodes = []
    for n in aut.nodes:
        deadline.check("grounding")
        eps, acts = kept(n.eps), kept(n.acts)
        # a node none of whose edges changes is kept as it is (no pass changes a node once built)
        nodes.append(n if eps is n.eps and acts is n.acts else Node(n.index, n.registers, n.ostate, n.final, eps, acts,
                                                                   n.label))
    return Automaton(aut.model, nodes, aut.root, aut.effects, aut.registers, aut.constants, ids_kept=True)


def _simplified(args: tuple, simplify) -> list:
    """The arguments simplified; a constraint is its own (no call, no memo entry: a guard has many)."""
    return [a if type(a) is RLin else simplify(a) for a in args]


def _rebuilt(r, args: tuple, new: list, build):
    """r with its arguments simplified: r itself when none changed (building it again would give an
    equal residual, except for one of a single argument, which r_and/r_or unwrap), so that its edges
    are kept as they are rather than copied."""
    if len(args) != 1 and all(a is b for a, b in zip(args, new)):
        return r
    return build(new)
