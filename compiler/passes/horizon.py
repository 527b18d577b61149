"""Bounds on the number of actions of an execution, read off the control automaton.

In: an Automaton. Out: (shortest, longest): the fewest actions on a path from the root to a final
state, and an upper bound on the actions of any execution, or None when executions may be
arbitrarily long. shortest is None when no final state is reachable at all.

The upper bound is sound for the semantics, not just for the graph: an edge whose guard requires
a relational-fluent instance g to be false, where no action ever makes g false again and every
cycle through the edge passes an action that makes g true, is taken at most once (a *once-edge*:
`deliverOneCoffee` serving person p requires `not hasCoffee(p)`, and `giveCoffee(p)` makes it
true for good). If the automaton without its once-edges has no cycle, every execution has at most
k + (k + 1) L actions, k once-edges and L the longest path of actions between them; tighter, the
heaviest walk that takes each instance's once-edges at most that often and none after the instance is
made true (`_longest_counted`: the branches of a concurrent product fill each other's gaps no more
than an execution can).

Read off the program instead (for grounding, which cuts return stacks by the horizon:
compiler/passes/ground.py): `fewest_actions`, the fewest actions a run of each procedure's body to its
end performs, and `actions_before_calls`, the fewest a procedure performs before each of its calls
that are not in tail position. Both are lower bounds over the program's structure (tests assumed to
pass), so a control state they show cannot end within H actions is on no execution of at most H.
"""
from __future__ import annotations

from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import Automaton, RAnd, RLit

INF = float("inf")


def analysis(aut: Automaton, name: object, compute):
    """compute(), once per automaton: the encoders, the length bounds and the encoding choice all read
    the same analyses of one compile (aut.analyses keeps them)."""
    if name not in aut.analyses:
        aut.analyses[name] = compute()
    return aut.analyses[name]


def action_bounds(aut: Automaton, count: str = "steps") -> tuple[int | None, int | None]:
    """(shortest, longest) in steps (one per action edge, a chain counting one) or in actions."""
    return analysis(aut, ("action_bounds", count), lambda: _action_bounds(aut, count))


def _action_bounds(aut: Automaton, count: str) -> tuple[int | None, int | None]:
    weight = (lambda e: 1) if count == "steps" else (lambda e: len(e.actions))
    shortest = _shortest(aut, weight)
    if shortest is None:
        return None, None
    groups = once_groups(aut)
    L = _longest_without(aut, set().union(*groups) if groups else set(), weight)
    if L is None:
        return shortest, None
    edges = {e.eid: e for n in aut.nodes for e in (*n.eps, *n.acts)}
    acts = {e.eid for n in aut.nodes for e in n.acts}
    w = lambda i: weight(edges[i]) if i in acts else 0
    taken, heaviest = 0, 0  # the most once-edges an execution takes, and the most weight they have
    limits: list[tuple[set[int], int, tuple]] = []  # per instance g: its once-edges, how many an execution takes, g
    for ids, after, g in analysis(aut, "once_edges", lambda: _once_edges(aut))[2]:
        if after is None:  # a group: one of its edges, once
            taken += 1
            heaviest += max(w(i) for i in ids)
            limits.append((ids, 1, g))
        else:
            most = _longest_chain(ids, after, lambda i: 1)
            taken += most
            heaviest += _longest_chain(ids, after, w)
            limits.append((ids, most, g))
    bound = heaviest + (taken + 1) * L
    counted = _longest_counted(aut, limits, weight, bound)
    return shortest, bound if counted is None else min(bound, counted)


MAX_COUNTED_STATES = 200_000  # (state, counts) pairs `_longest_counted` explores before it gives up


def _longest_counted(aut: Automaton, limits: list[tuple[set[int], int, tuple]], weight, cap: int) -> int | None:
    """The most weight on a walk from the root to a final state that takes the once-edges of each
    instance g at most as often as an execution can (`limits`), and none after an edge that makes g
    true (a once-edge needs g false, and nothing makes g false again): a bound on every execution,
    tighter than k + (k + 1) L where the once-edges sit in different places (the branches of a
    concurrent program: the gaps between one branch's once-edges are not filled by the other's). The
    walks are the paths of the graph over (state, counts so far), acyclic because the automaton without
    its once-edges is and a once-edge raises a count; None if that graph has more than
    MAX_COUNTED_STATES nodes (or a walk would be heavier than `cap`, which then bounds it already).
    When the states times the count vectors that could occur exceed that number, it gives up before it
    starts: a tour over n customers (TSPTW) has 2^n count vectors, and exploring until the limit cost
    tens of seconds there (the bound it would give is only a tightening: None is always sound)."""
    if not counted_walk_fits(len(aut.nodes), limits):
        return None
    member: dict[int, list[int]] = {}
    for j, (ids, _, _) in enumerate(limits):
        for i in ids:
            member.setdefault(i, []).append(j)
    most = [m for _, m, _ in limits]
    by_instance = {g: j for j, (_, _, g) in enumerate(limits)}
    makes_true: dict[int, list[int]] = {}  # action edge -> the instances whose g it makes true (its own effects)
    for n in aut.nodes:
        for e in n.acts:
            js = [by_instance[g] for g in (e.effects or aut.effects[e.action]).adds if g in by_instance]
            if js:
                makes_true[e.eid] = js

    def moves(node: int, counts: tuple):
        n = aut.nodes[node]
        for e, w in [(e, 0) for e in n.eps] + [(e, weight(e)) for e in n.acts]:
            js, done = member.get(e.eid), makes_true.get(e.eid)
            if not js and not done:
                yield (e.dst, counts), w
                continue
            raised = list(counts)
            for j in js or ():
                raised[j] += 1
            if all(raised[j] <= most[j] for j in js or ()):
                for j in done or ():
                    raised[j] = most[j]  # g is true for good: no once-edge of g any more
                yield (e.dst, tuple(raised)), w

    order: list[tuple] = []  # the (state, counts) pairs reachable from the root, children first
    root = (aut.root, tuple(0 for _ in limits))
    state = {root: 1}  # 1: on the stack, 2: done
    stack = [(root, moves(*root))]
    while stack:
        key, it = stack[-1]
        nxt = next(it, None)
        if nxt is None:
            stack.pop()
            state[key] = 2
            order.append(key)
            continue
        child = nxt[0]
        seen = state.get(child)
        if seen == 1:
            return None  # a cycle without a once-edge: no bound (the caller has found none either)
        if seen is None:
            if len(state) >= MAX_COUNTED_STATES:
                return None
            state[child] = 1
            stack.append((child, moves(*child)))
    best: dict[tuple, int | None] = {}  # the most weight on to a final state; None: none reachable
    for key in order:
        ways = [best[child] + w for child, w in moves(*key) if best[child] is not None]
        if aut.nodes[key[0]].final:
            ways.append(0)
        best[key] = max(ways, default=None)
        if best[key] is not None and best[key] > cap:
            return None
    return best[root] if best[root] is not None else 0


def counted_walk_fits(states: int, limits: list[tuple[set[int], int, tuple]]) -> bool:
    """Whether `states` automaton states times the count vectors the `limits` allow stay within
    MAX_COUNTED_STATES (a bound on the (state, counts) pairs `_longest_counted` could meet)."""
    vectors = 1
    for _, most, _ in limits:
        vectors *= most + 1
        if states * vectors > MAX_COUNTED_STATES:
            return False
    return True


def _longest_chain(ids, after: dict, w) -> int:
    """The most weight on a sequence of the edges `ids` where each one's successor is in `after` of it
    (acyclic: an edge after itself would not be a once-edge)."""
    best: dict[int, int] = {}
    for start in ids:
        stack = [start]
        while stack:
            i = stack[-1]
            todo = [j for j in after[i] if j not in best]
            if todo:
                stack.extend(todo)
                continue
            stack.pop()
            best[i] = w(i) + max((best[j] for j in after[i]), default=0)
    return max(best.values(), default=0)


def once_groups(aut: Automaton) -> list[set[int]]:
    """Sets of action-edge ids of which an execution takes at most one edge, at most once (valid
    inequalities for the MILP, and the k of the length bound)."""
    return analysis(aut, "once_edges", lambda: _once_edges(aut))[1]


def _edges(aut: Automaton):
    for n in aut.nodes:
        for e in n.eps:
            yield e, 0
        for e in n.acts:
            yield e, 1


def _shortest(aut: Automaton, weight) -> int | None:
    """Least weight from the root to a final state (label-correcting search)."""
    from collections import deque
    dist = {aut.root: 0}
    queue = deque([aut.root])
    best = INF
    while queue:
        n = queue.popleft()
        d = dist[n]
        if aut.nodes[n].final:
            best = min(best, d)
        for e, w in [(e, 0) for e in aut.nodes[n].eps] + [(e, weight(e)) for e in aut.nodes[n].acts]:
            if dist.get(e.dst, INF) > d + w:
                dist[e.dst] = d + w
                queue.append(e.dst)
    return None if best == INF else int(best)


def _required_false(guard) -> list:
    if isinstance(guard, RLit) and not guard.positive:
        return [(guard.fluent, guard.key)]
    if isinstance(guard, RAnd):
        return [g for a in guard.args for g in _required_false(a)]
    return []


def _once_edges(aut: Automaton) -> tuple[set[int], list[set[int]], list[tuple]]:
    """The once-edges; the groups of which an execution takes at most one edge, once: the once-edges
    that require the same instance g false, none reaching another without making g true; and per
    instance g, how an execution can take its once-edges: (ids, None, g) for a group, else (ids, after, g)
    with after[e] the ones it can take after e (e does not make g true, and their source is
    reachable from e's destination without making g true: g stays false until then). An execution
    takes g's once-edges in a sequence along `after` (each edge once), so the longest such sequence
    bounds how many it takes: in a product of concurrent branches, one per place of the branches."""
    deleted = {g for eff in aut.all_effects() for g in eff.dels}  # the conditional ones too
    adders: dict[tuple, set] = {}  # instance -> ids of the action edges (chains) with an action making it true
    for n in aut.nodes:
        for e in n.acts:  # the edge's own effects (a chain's net ones: g is never made false, so every add is in them)
            for g in (e.effects or aut.effects[e.action]).adds:
                adders.setdefault(g, set()).add(e.eid)
    by_instance: dict[tuple, list] = {}
    for e, _ in _edges(aut):
        for g in _required_false(e.guard):
            if g not in deleted and g in adders:
                by_instance.setdefault(g, []).append(e)
    once: set[int] = set()
    groups: list[set[int]] = []
    shapes: list[tuple] = []
    for g, edges in by_instance.items():
        sources = {e.src for e in edges}
        # after an edge that itself makes g true, or whose every way back makes it true, g stays true (so
        # only the ways on from the edges that do not make it true need looking at)
        if not _reaches(aut, {e.dst for e in edges if e.eid not in adders[g]}, sources, adders[g]):
            once.update(e.eid for e in edges)
            groups.append({e.eid for e in edges})
            shapes.append(({e.eid for e in edges}, None, g))
            continue
        # not as a group: each edge on its own; then those as a group (a product of concurrent branches
        # has one copy of such an edge per position of the other branches)
        # (e's destination reaches its source without g's adders iff both are in one strongly connected
        # component of the automaton without them, e itself being in it: one pass for all of g's edges)
        component = _components(aut, adders[g])
        alone = [e for e in edges if e.eid in adders[g] or component[e.dst] != component[e.src]]
        if not alone:
            continue
        by_src: dict[int, list[int]] = {}
        for e in alone:
            by_src.setdefault(e.src, []).append(e.eid)
        reached: dict[int, set] = {}  # destination -> the nodes it reaches without g's adders
        after = {e.eid: ([] if e.eid in adders[g] else
                         [j for n in reached.setdefault(e.dst, _reached(aut, {e.dst}, adders[g]))
                          for j in by_src.get(n, ())]) for e in alone}
        shapes.append(({e.eid for e in alone}, after, g))
        for e in alone:
            if e.eid not in once:
                once.add(e.eid)
                groups.append({e.eid})
    return once, groups, shapes


def _reached(aut: Automaton, starts: set, blocked: set) -> set:
    """The nodes reachable from `starts` (themselves included) without the edges `blocked`."""
    seen, stack = set(starts), list(starts)
    while stack:
        node = aut.nodes[stack.pop()]
        for e in (*node.eps, *node.acts):
            if e.eid not in blocked and e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return seen


def _components(aut: Automaton, blocked: set) -> list[int]:
    """Each node's strongly connected component (a number) in the automaton without the action edges
    `blocked`: Tarjan's algorithm, iterative (automata have thousands of nodes)."""
    n = len(aut.nodes)
    index, low, comp = [-1] * n, [0] * n, [-1] * n
    on_stack, stack, counter, comps = [False] * n, [], 0, 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, iter(_successors(aut, root, blocked)))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work.append((w, iter(_successors(aut, w, blocked))))
                elif on_stack[w]:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = comps
                    if w == v:
                        break
                comps += 1
    return comp


def _successors(aut: Automaton, n: int, blocked: set):
    node = aut.nodes[n]
    return [e.dst for e in node.eps] + [e.dst for e in node.acts if e.eid not in blocked]


def _reaches(aut: Automaton, starts: set, goals: set, blocked: set) -> bool:
    seen, stack = set(starts), list(starts)
    while stack:
        n = stack.pop()
        if n in goals:
            return True
        node = aut.nodes[n]
        for e in node.eps:
            if e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
        for e in node.acts:
            if e.eid not in blocked and e.dst not in seen:
                seen.add(e.dst)
                stack.append(e.dst)
    return False


def _longest_without(aut: Automaton, once: set[int], weight) -> int | None:
    """The most weight on any path avoiding the once-edges, or None if such a path can cycle."""
    succ = {n.index: [(e.dst, w) for e, w in
                      [(e, 0) for e in n.eps] + [(e, weight(e)) for e in n.acts] if e.eid not in once]
            for n in aut.nodes}
    longest: dict[int, int] = {}
    state: dict[int, int] = {}
    for root in succ:
        if root in state:
            continue
        stack = [(root, iter(succ[root]))]
        state[root] = 1
        while stack:
            n, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                longest[n] = max([longest[m] + w for m, w in succ[n]], default=0)
                state[n] = 2
                stack.pop()
                continue
            m, _ = nxt
            if state.get(m) == 1:
                return None
            if m not in state:
                state[m] = 1
                stack.append((m, iter(succ[m])))
    return max(longest.values(), default=0)


# ---------------------------------------------------------------------------------------------
# lower bounds read off the program (for grounding's return stacks)
def fewest_actions(model: ir.Model) -> dict[str, float]:
    """Per procedure, the fewest actions of a run of its body to its end (INF: no run ends). The
    greatest fixpoint of `fewest_in` from INF down: each round is the fewest over derivations one
    call deeper, and a round that changes nothing has reached the fewest over every derivation."""
    fewest = {name: INF for name in model.procs}
    changed = True
    while changed:
        changed = False
        for name, proc in model.procs.items():
            value = fewest_in(proc.body, fewest)
            if value < fewest[name]:
                fewest[name], changed = value, True
    return fewest


def fewest_in(prog, fewest: dict[str, float]) -> float:
    """The fewest actions a run of `prog` to its end performs, the procedures' own given by `fewest`.
    A loop, a test, `||*` and interrupts may perform none (a test is assumed to pass)."""
    match prog:
        case ir.Act():
            return 1
        case ir.Call(proc=p):
            return fewest[p.name]
        case ir.Seq(items=items) | ir.Conc(items=items) | ir.PConc(items=items):  # every branch of `||` ends
            return sum((fewest_in(x, fewest) for x in items), 0)
        case ir.Choice(items=items):
            return min(fewest_in(x, fewest) for x in items)
        case ir.If(then=t, orelse=e):
            return min(fewest_in(t, fewest), fewest_in(e, fewest))
        case ir.Pi(body=b):
            return fewest_in(b, fewest)
    return 0


def actions_before_calls(model: ir.Model, fewest: dict[str, float]) -> dict[int, float]:
    """id(the statement that follows a call not in tail position) -> the fewest actions the procedure
    (or main) performs before such a call: a return frame whose caller goes on with that statement
    stands for that many actions already performed. A statement follows the call when it is the next
    of a sequence, or the loop a loop's body ends in. Inside a concurrent program none are counted
    (the branches share what came before them), nor for the frame a concurrent program's end pushes."""
    out: dict[int, float] = {}

    def visit(prog, before: float, after, counting: bool) -> None:
        match prog:
            case ir.Call():
                if after is not None:
                    out[id(after)] = min(out.get(id(after), INF), before if counting else 0)
            case ir.Seq(items=items):
                for i, item in enumerate(items):
                    visit(item, before, items[i + 1] if i + 1 < len(items) else after, counting)
                    before += fewest_in(item, fewest)
            case ir.Choice(items=items):
                for item in items:
                    visit(item, before, after, counting)
            case ir.If(then=t, orelse=e):
                visit(t, before, after, counting)
                visit(e, before, after, counting)
            case ir.Pi(body=b):
                visit(b, before, after, counting)
            case ir.While(body=b) | ir.Star(body=b):
                visit(b, before, prog, counting)
            case ir.Conc() | ir.PConc() | ir.ConcStar() | ir.Interrupts():
                if after is not None:  # the frame that restores the bindings when it ends stands for none
                    out[id(after)] = 0
                bodies = [i.body for i in prog.items] if isinstance(prog, ir.Interrupts) else \
                    [prog.body] if isinstance(prog, ir.ConcStar) else list(prog.items)
                for body in bodies:
                    visit(body, 0, None, False)

    visit(model.main, 0, None, True)
    for proc in model.procs.values():
        visit(proc.body, 0, None, True)
    return out
