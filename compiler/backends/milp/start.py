"""A starting schedule for the arc model (arcs.py): a depth-first search over the automaton that takes
each action edge as early as its own constraints allow.

In: an ArcEncoder that has built its rows (its edges, once-groups, time bounds and substitutions). Out:
the edges of one path from the root to a final state whose rows, read with the values the search
chose, hold: a hint for the solver (backend.py passes it to HiGHS as a MIP start), never an answer.
HiGHS checks the start against the model's rows itself and drops it if a row fails; whatever the
solver then reports is re-timed exactly and checked as every answer is (pipeline.py). So the search
may be incomplete and approximate (floating point, a bounded number of steps): it can only make a
solve faster or leave it as it was.

The search, for programs in arc form (every state visited at most once): at a state, every action
edge reachable through action-free edges is a move; its time is the least the edge's linear rows
allow once `now` and the registers known so far are put in (the edge's slack register, as the waiting
time `w` of the TSPTW program, is solved from the time: ArcEncoder.slack); moves are tried earliest
first, so the first path found is the as-soon-as-possible schedule of the nearest-in-time choices.
A path is cut as soon as a fluent that every way on from its state tests as true (the `visited(c)` of
the TSPTW program's final test: `required`) can no longer be made: every edge that makes it is in a
once-group already taken, or has a latest time (timebounds.edge_bounds) before `now`, and times never
decrease along an execution.

For the makespan objective the search then goes on as a branch and bound, for IMPROVE_STEPS times the
steps the first path took (IMPROVE_MOST at most): a move is not taken when no way on from it can end before the best path
found (times never decrease, and each fluent still required is made no earlier than its edges' earliest
time), and the path whose last action is earliest is the start. The solver's dual bound is often at the
optimum from its root on (Dumas n60w40.003: 675 at the root, then 49 s without a better tour than the
first path's 679); a start at the optimum ends such a solve at once.

Programs whose guards need choices of their own (a disjunction, `!=`), or whose registers the rows
leave undetermined, get no start (None). The programs the exact search serves (labels.py, whose
`required` this module shares) get its best path as their start instead of this search's.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass

from tgolc.compiler.semantics.automaton import NOW, TIME, ActEdge, RAnd, RLin, RLit, ROr
from tgolc.compiler.semantics.linear import Lin

_TOL = 1e-9
_STEPS = 2_000_000  # edges evaluated before the search gives up
_SECONDS = 10.0  # CPU seconds before the search gives up (CPU, not wall: on a loaded machine it still gets them)
# steps of the branch and bound after the first path, per step the first path took, and at most: counted,
# not timed, so that the start (and the solver's run from it) is the same at any load. The improvements
# found on Dumas came within 2500 steps (n40w20.001 526 -> 523 after 2421, n60w40.003 679 -> 675 after 948,
# n60w40.005 611 -> 608 after 197, n60w60.003 640 -> 619 after 34; Gendreau n20w120.001 345 -> 338 within
# 1017); a step costs 40-70 us, and rc_205.2's first path alone took 57816
IMPROVE_STEPS = 3
IMPROVE_MOST = 5_000
DFS_SHARE = 0.5  # of the budgets, for the depth-first search before the limited discrepancy search (search)


class _Found(Exception):
    """The first path is found and no better one is looked for."""


class _Unsupported(Exception):
    """The program's guards are outside what the search evaluates: no start."""


@dataclass(frozen=True)
class _Row:
    """const + sum(coef * symbol) op 0, with op one of <=, <, =."""

    const: float
    terms: tuple[tuple[object, float], ...]
    op: str


def _row(lin: Lin, op: str) -> _Row:
    return _Row(float(lin.const), tuple((s, float(c)) for s, c in lin.coeffs.items()), op)


def _floats(values: dict) -> dict:
    """symbol -> Lin as symbol -> (constant, {symbol: coefficient}) in floats."""
    return {s: (float(v.const), {x: float(c) for x, c in v.coeffs.items()}) for s, v in values.items()}


def _expanded(const: float, terms: dict, values: dict) -> tuple[float, dict]:
    """const + terms with the symbols of `values` replaced by their values."""
    out: dict = {}
    for s, c in terms.items():
        v = values.get(s)
        if v is None:
            out[s] = out.get(s, 0.0) + c
            continue
        const += c * v[0]
        for x, k in v[1].items():
            out[x] = out.get(x, 0.0) + c * k
    return const, {s: c for s, c in out.items() if c != 0.0}


def _conjuncts(guard) -> list[tuple[Lin, str]]:
    match guard:
        case RLin(lin=lin, op=op):
            if op not in ("<=", "<", "="):
                raise _Unsupported
            return [(lin, op)]
        case RAnd(args=args):
            return [c for a in args for c in _conjuncts(a)]
        case ROr():
            raise _Unsupported
        case RLit():
            return []
    return []


def _literals(guard) -> list[RLit]:
    match guard:
        case RLit():
            return [guard]
        case RAnd(args=args):
            return [x for a in args for x in _literals(a)]
    return []


def required(nodes, out: dict[int, list], positive: dict[int, list]) -> dict[int, frozenset | None]:
    """For every state, the fluents that every way from it to a final state tests as true (the greatest
    solution of req(s) = {} at a final state, else the intersection over its edges e (`out`) of e's
    positive literals (`positive`, by edge id) and req(e.dst)); None: no way on reaches a final state.
    Exact (no time is read): the exact search (labels.py) prunes by it too."""
    req: dict[int, frozenset | None] = {n.index: (frozenset() if n.final else None) for n in nodes}
    changed = True
    while changed:
        changed = False
        for n in reversed(nodes):  # the fixed point in any order; edges mostly lead to later states
            if n.final:
                continue
            acc: frozenset | None = None
            for e in out.get(n.index, []):
                below = req[e.dst]
                if below is None:
                    continue
                mine = below | frozenset(positive[e.eid])
                acc = mine if acc is None else acc & mine
            if acc != req[n.index]:
                req[n.index] = acc
                changed = True
    return req


@dataclass
class _Compiled:
    rows: list[_Row]  # the guard's (and, without a slack, the time equation's) rows
    writes: list[tuple[object, object]]  # (register of the destination, _Row of its value or None: fresh)
    reads_dst: frozenset  # eps: symbols of the rows that are the destination's (bound or fresh here)
    positive: frozenset  # fluent literals the guard tests true
    negative: frozenset  # ... and false
    never: bool  # the guard tests false a fluent that always holds
    adds: tuple  # what taking it makes true
    checked: list[_Row]  # eps: the rows over known values only (those over reads_dst are the solver's)


class StartSearch:
    """The search over one ArcEncoder's edges (module docstring)."""

    def __init__(self, enc, edges: list):
        self.enc, self.aut = enc, enc.aut
        self.nodes = enc.aut.nodes
        self.out: dict[int, list] = {}
        for e in edges:
            self.out.setdefault(e.src, []).append(e)
        self.conjuncts = {e.eid: _conjuncts(e.guard) for e in edges}  # raises _Unsupported before any search
        self.compiled: dict[int, _Compiled] = {}  # by edge id, as the search reaches the edges
        self.literals = {e.eid: self._literals(e) for e in edges}  # (positive, negative)
        self.positive = {eid: lits[0] for eid, lits in self.literals.items()}
        self.required = required(self.nodes, self.out, self.positive)
        self.makers: dict[tuple, list[tuple[object, float]]] = {}
        self.earliest: dict[tuple, float] = {}  # fluent -> the earliest time (timebounds) of an edge that makes it
        for e in edges:
            if isinstance(e, ActEdge):
                for g in (e.effects or self.aut.effects[e.action]).adds:
                    self.makers.setdefault(g, []).append((enc.a.group_of.get(e.eid), enc.times[e.eid].hi))
                    self.earliest[g] = min(self.earliest.get(g, float("inf")), enc.times[e.eid].lo)
        for found in self.makers.values():
            found.sort(key=lambda m: -m[1])
        self.steps = 0  # edges evaluated (search)
        self.stop_at = (0.0, 0.0)  # time.process_time() and time.monotonic() at which the search gives up

    def _get(self, e) -> _Compiled:
        c = self.compiled.get(e.eid)
        if c is None:
            c = self.compiled[e.eid] = self._compile(e)
        return c

    def _literals(self, e) -> tuple[list, list]:
        """The fluents the guard tests true and those it tests false (None: a test that never holds)."""
        from tgolc.compiler.backends.milp.arcs import _initially
        positive, negative = [], []
        for lit in _literals(e.guard):
            g = (lit.fluent, lit.key)
            if _initially(self.aut, g):  # constant (arc_form): `g` holds, `not g` never does
                if not lit.positive:
                    negative.append(None)
                continue
            (positive if lit.positive else negative).append(g)
        return positive, negative

    def _compile(self, e) -> _Compiled:
        enc, nodes = self.enc, self.nodes

        steps = [_floats(enc.bindings(e)), _floats(enc.slack(e))]  # ArcEncoder.lin's substitutions, in floats

        def sub(lin: Lin, op: str) -> _Row:
            const, terms = float(lin.const), {s: float(c) for s, c in lin.coeffs.items()}
            for values in steps:
                if values and any(x in values for x in terms):
                    const, terms = _expanded(const, terms, values)
            return _Row(const, tuple(terms.items()), op)

        rows = [sub(lin, op) for lin, op in self.conjuncts[e.eid]]
        writes: list = []
        if isinstance(e, ActEdge):
            if not enc.slack(e):
                rows.append(sub(Lin.var(TIME) - e.time, "="))
            defined = dict(e.outs)
            for r in nodes[e.dst].registers:
                writes.append((r, sub(defined.get(r, Lin.var(r)), "=")))
            reads_dst: frozenset = frozenset()
            eff = e.effects or self.aut.effects[e.action]
            adds = tuple(eff.adds)
        else:
            bound = dict(e.binds)
            reads_dst = frozenset(e.fresh) | frozenset(bound)
            for r in nodes[e.dst].registers:
                if r in e.fresh and r not in bound:
                    writes.append((r, None))
                else:
                    writes.append((r, _row(bound.get(r, Lin.var(r)), "=")))
            adds = ()
        positive, negative = self.literals[e.eid]
        checked = [r for r in rows if not any(s in reads_dst for s, _ in r.terms)]
        return _Compiled(rows, writes, reads_dst, frozenset(positive), frozenset(negative) - {None}, None in negative,
                         adds, checked)

    # ------------------------------------------------------------------ evaluation
    def _solve(self, rows: list[_Row], given: dict) -> dict | None:
        """Values for the unknown symbols of rows (those not in `given`, symbol -> float) that satisfy
        them, each unknown as small as the rows allow (TIME first); None if none is found."""
        eps = self.enc.eps
        known: dict = {}
        pending = []
        for r in rows:
            const, unknown = r.const, []
            for s, c in r.terms:
                v = given.get(s)
                if v is None:
                    unknown.append((s, c))
                else:
                    const += c * v
            pending.append((const, unknown, r.op))
        while True:
            progress, left = False, []
            lo: dict = {}
            hi: dict = {}
            for const, unknown, op in pending:
                if unknown and known:  # what the last round found, put in (summed first, as sum() would)
                    rest, found = [], 0
                    for s, c in unknown:
                        v = known.get(s)
                        if v is None:
                            rest.append((s, c))
                        else:
                            found += c * v
                    const += found
                    unknown = rest
                if not unknown:
                    margin = eps if op == "<" else 0.0
                    if (op == "=" and abs(const) > 1e-7) or (op != "=" and const + margin > 1e-7):
                        return None
                    continue
                if len(unknown) == 1:
                    s, c = unknown[0]
                    if op == "=":
                        known[s] = -const / c
                        progress = True
                        continue
                    bound = -(const + (eps if op == "<" else 0.0)) / c
                    if c > 0:
                        hi[s] = min(hi.get(s, float("inf")), bound)
                    else:
                        lo[s] = max(lo.get(s, -float("inf")), bound)
                left.append((const, unknown, op))
            if progress:
                pending = left
                continue
            if not left:
                return known
            single = lo.keys() | hi.keys()  # an unknown a row of `left` bounds on its own (no progress: no single `=`)
            if not single:
                return None
            pick = TIME if TIME in single else min(single, key=str)  # TIME first, the rest in a fixed order
            a, b = lo.get(pick, -float("inf")), hi.get(pick, float("inf"))
            if a > b + 1e-7:
                return None
            known[pick] = a if a > -float("inf") else (b if b < float("inf") else 0.0)
            pending = left

    def _moves(self, state: int, env: dict, now: float, made: frozenset, taken: frozenset, seen: frozenset):
        """(time, eps edges then the action edge, the destination's registers, the destination) for every
        action edge reachable from `state` through action-free edges, and (now, eps edges, None, the
        state) for every final state so reached; earliest first, a final state before an action at
        the same time."""
        found, stack = [], [(state, env, (), seen)]
        while stack:
            s, regs, path, visited = stack.pop()
            given = {**regs, NOW: now}  # what the edges' rows read (registers are never NOW or TIME)
            if self.nodes[s].final and self.required[s] is not None:
                found.append((now, path, None, s))
            for e in self.out.get(s, []):
                self.steps += 1
                if e.dst in visited or e.dst == state:
                    continue
                c = self._get(e)
                if c.never or not c.negative.isdisjoint(made) or not c.positive <= made:
                    continue
                if e.eid in self.enc.a.group_of and self.enc.a.group_of[e.eid] in taken:
                    continue
                if self.required.get(e.dst) is None:
                    continue
                if isinstance(e, ActEdge):
                    move = self._act(c, regs, given, now)
                    if move is not None:
                        found.append((move[0], (*path, e), move[1], e.dst))
                else:
                    after = self._eps(c, regs, given, now)
                    if after is not None:
                        stack.append((e.dst, after, (*path, e), visited | {e.dst}))
        found.sort(key=lambda m: (m[0], m[2] is not None))
        return found

    def _act(self, c: _Compiled, regs: dict, given: dict, now: float) -> tuple[float, dict] | None:
        """An action edge taken as early as its rows allow: (its time, the destination's registers);
        `given`: regs and NOW's value."""
        solved = self._solve(c.rows, given)
        t = None if solved is None else solved.get(TIME)
        if t is None or t < now - _TOL:
            return None

        def value(sym):
            return now if sym is NOW else t if sym is TIME else solved.get(sym, regs.get(sym))
        return t, self._writes(c, value)

    def _eps(self, c: _Compiled, regs: dict, given: dict, now: float) -> dict | None:
        """An action-free edge's destination registers, if its rows over known values hold (rows over what
        it binds or makes fresh are left to the solver)."""
        if self._solve(c.checked, given) is None:
            return None

        def value(sym):
            return now if sym is NOW else None if sym in c.reads_dst else regs.get(sym)
        return self._writes(c, value)

    @staticmethod
    def _writes(c: _Compiled, value) -> dict | None:
        after = {}
        for r, row in c.writes:
            if row is None:
                continue
            v = row.const
            for s, k in row.terms:
                x = value(s)
                if x is None:
                    v = None
                    break
                v += k * x
            if v is not None:
                after[r] = v
        return after

    def _dead(self, state: int, now: float, made: frozenset, taken: frozenset) -> bool:
        need = self.required[state]
        if need is None:
            return True
        for g in need - made:
            for grp, hi in self.makers.get(g, ()):  # latest first
                if hi < now - _TOL:
                    return True
                if grp is None or grp not in taken:
                    break
            else:
                return True
        return False

    def _least_end(self, state: int, now: float, made: frozenset) -> float:
        """A lower bound on the time of the last action of every way on from `state` at `now`: times never
        decrease, and each fluent still required is made by an edge no earlier than its earliest time."""
        need = self.required[state] or frozenset()
        return max([now, *(self.earliest.get(g, now) for g in need - made)])

    def search(self, root: int, start: float, max_actions: int | None, cpu: float = _SECONDS,
               wall: float | None = None, improve: int = 0) -> tuple[list, int] | None:
        """The first path found, or with `improve` > 0 the path of the earliest last action found within
        `improve` times as many steps more as the first took, IMPROVE_MOST at most (a branch and bound over
        the same search, for the makespan objective: a move whose least end (_least_end) is not earlier than
        the best path's is not taken). `cpu`: CPU seconds at most; `wall`: wall-clock seconds at most (the
        command's time limit). The depth-first search gets DFS_SHARE of these budgets; if it finds no path
        in them, a limited discrepancy search (Harvey and Ginsberg, IJCAI 1995) gets the rest: the paths
        that leave the earliest-first order at most k times, for k = 0, 1, 2, ... (Dumas n40w60.002: the
        depth-first search finds no path within 10 CPU seconds, that with 2 discrepancies one in 0.35 s)."""
        wall_end = _time.monotonic() + (wall if wall is not None else float("inf"))
        cpu_end = _time.process_time() + cpu
        self.steps, self.stop_steps = 0, int(_STEPS * DFS_SHARE)
        self.stop_at = (_time.process_time() + cpu * DFS_SHARE,
                        _time.monotonic() + (wall * DFS_SHARE if wall is not None else float("inf")))
        group_of = self.enc.a.group_of
        trail: list = []  # the edges of the path to the current state
        best: list = []  # [end time, edges, final state] of the best path found
        cut = [False]  # did the discrepancy limit pass over a move (else the search was complete)?

        def dfs(state, env, now, made, taken, seen, count, left=None):
            if self.steps > self.stop_steps or _time.process_time() > self.stop_at[0] or _time.monotonic() > self.stop_at[1]:
                raise TimeoutError
            for i, (t, path, after, dst) in enumerate(self._moves(state, env, now, made, taken, seen)):
                if left is not None and i > left:  # the i-th move in earliest-first order costs i discrepancies
                    cut[0] = True
                    return
                if best and t >= best[0] - _TOL:  # moves come earliest first: none of the rest ends earlier
                    return
                if after is None:  # a final state at `now`: no way on from here ends earlier
                    if not best:
                        self.stop_steps = self.steps + min(improve * self.steps, IMPROVE_MOST)
                    best[:] = [t, trail + list(path), dst]
                    if improve <= 0:
                        raise _Found
                    return
                e = path[-1]
                n_count = count + len(e.actions)
                if max_actions is not None and n_count > max_actions:
                    continue
                n_made = made | frozenset(self._get(e).adds)
                n_taken = taken | {group_of[x.eid] for x in path if x.eid in group_of}
                if self._dead(dst, t, n_made, n_taken):
                    continue
                if best and self._least_end(dst, t, n_made) >= best[0] - _TOL:
                    continue
                trail.extend(path)
                dfs(dst, after, t, n_made, n_taken, seen | {x.dst for x in path}, n_count,
                    None if left is None else left - i)
                del trail[len(trail) - len(path):]

        def run(left: int | None = None) -> bool:
            """The search from the root (with at most `left` discrepancies); False when a budget ran out."""
            del trail[:]
            cut[0] = False
            try:
                dfs(root, {}, start, frozenset(), frozenset(), frozenset({root}), 0, left)
            except TimeoutError:
                return False
            except (_Found, RecursionError):
                pass
            return True

        if not run() and not best:  # no path within the depth-first search's share: the discrepancy search
            self.stop_steps, self.stop_at = self.steps + int(_STEPS * (1 - DFS_SHARE)), (cpu_end, wall_end)
            for k in range(len(self.nodes)):
                if not run(k) or best or not cut[0]:  # out of budget, found, or nothing passed over (all searched)
                    break
        return (best[1], best[2]) if best else None


def first_path(enc, edges: list, root: int, start: float, max_actions: int | None, seconds: float | None = None):
    """(edges of the path, its final state) of the first as-soon-as-possible path found, or None;
    `seconds`: wall-clock seconds at most (and _SECONDS of CPU). For the makespan objective the search
    then goes on for IMPROVE_STEPS times the steps the first path took (IMPROVE_MOST at most), keeping
    the path that ends earliest: the solver proves an optimum faster from a start at it (module docstring)."""
    if seconds is not None and seconds <= 0:
        return None
    try:
        search = StartSearch(enc, edges)
    except _Unsupported:
        return None
    improve = IMPROVE_STEPS if enc.objective[0] == "makespan" else 0
    return search.search(root, start, max_actions, _SECONDS, seconds, improve)
