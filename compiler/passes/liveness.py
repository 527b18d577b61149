"""The registers live at each control state.

In: an Automaton. Out: the same automaton (nodes, edges and their ids) with `Node.registers` the
registers live there (in `register_order`): read on some way on before anything rebinds them. Only live registers are
carried from one step to the next. An action edge reads the registers of its guard, its time, its
numeric arguments (`burn(d, now)` with `d` a real-valued `pi`) and its numeric effects (`fuel - d`):
a register that only an effect reads must be carried to the step that has it, or the MILP would
leave it free there.
"""
from __future__ import annotations

from tgolc.compiler.semantics.automaton import ActEdge, Automaton, Node, is_register, register_order, residual_symbols
from tgolc.compiler.semantics.linear import Lin


def live_registers(aut: Automaton) -> Automaton:
    guarded: dict[int, tuple] = {}  # id(guard) -> (guard, the registers it reads): most edges share TRUE
    none = frozenset()

    def guard_registers(guard) -> frozenset:
        hit = guarded.get(id(guard))
        if hit is None:
            hit = guarded[id(guard)] = (guard, frozenset(s for s in residual_symbols(guard) if is_register(s)))
        return hit[1]

    # per node, per edge: (the registers it reads, those it (re)defines, its destination)
    out: dict[int, list] = {}
    preds: dict[int, list[int]] = {n.index: [] for n in aut.nodes}
    for n in aut.nodes:
        mine = out[n.index] = []
        for e in n.eps:
            read = guard_registers(e.guard)
            if e.binds:
                read = read.union(s for _, v in e.binds for s in v.coeffs if is_register(s))
            mine.append((read, frozenset((*(r for r, _ in e.binds), *e.fresh)) if e.binds or e.fresh else none, e.dst))
            preds[e.dst].append(n.index)
        for e in n.acts:
            more = {s for s in (*e.time.coeffs, *_action_reads(aut, e)) if is_register(s)}
            mine.append((guard_registers(e.guard).union(more) if more else guard_registers(e.guard), none, e.dst))
            preds[e.dst].append(n.index)
    # the least fixpoint of live(n) = union over n's edges e of uses(e) | (live(e.dst) - defs(e)), by a
    # worklist: a node is recomputed only when a successor's set grew (a whole pass per change costs
    # (nodes x passes) on a long loop such as a tour's)
    live: dict[int, set] = {n.index: set() for n in aut.nodes}
    work = [n.index for n in aut.nodes]  # popped from the end: the last nodes first, as the passes went
    queued = set(work)
    while work:
        i = work.pop()
        queued.discard(i)
        new = set()
        for used, defined, dst in out[i]:
            new.update(used)
            new.update(live[dst] - defined if defined else live[dst])
        if new != live[i]:
            live[i] = new
            for p in preds[i]:
                if p not in queued:
                    queued.add(p)
                    work.append(p)
    orders: dict[frozenset, tuple] = {frozenset(): ()}  # a live set -> its register_order (many nodes share one)

    def ordered(registers: set) -> tuple:
        key = frozenset(registers)
        hit = orders.get(key)
        if hit is None:
            hit = orders[key] = register_order(key)
        return hit

    nodes = [Node(n.index, ordered(live[n.index]), n.ostate, n.final, n.eps, n.acts, n.label) for n in aut.nodes]
    return Automaton(aut.model, nodes, aut.root, aut.effects, aut.registers, aut.constants, ids_kept=True)


def _action_reads(aut: Automaton, e: ActEdge) -> set:
    """The symbols an action edge's numeric arguments and numeric effects mention."""
    out = {s for a in e.actions for x in a.args if isinstance(x, Lin) for s in x.coeffs}
    effects = e.effects or aut.effects[e.action]
    return out | {s for _, _, value in effects.numeric for s in value.coeffs}
