"""The exact linear constraint store of the reference semantics.

Scopes are pushed when a branch adds constraints and popped when the search backtracks over it,
the way a constraint logic programming system keeps its store. Times are fixed afterwards the way
the paper's chooseTimes does it (see `choose_times`).

In: constraints `lin op 0` (op in <= < = !=) over the store's unknowns, in exact rationals.
Out: feasibility after each push, and chosen times.

Most constraints of temporal GOLOG are *difference constraints* once the unknowns are named well:
in `pi wait [?(wait >= 0 and t1 <= t + wait + d <= t2); a(t + wait)]` the sum `t + wait` is one
point in time. The store therefore keeps a change of variables: each unknown is written, when it
is first constrained, as a new *node* minus (a multiple of) an existing one, chosen so that as
many of the constraints that introduce it as possible become bounds `n <= c` or differences
`n - m <= c` (`_Basis`). These go to `DifferenceGraph`: exact incremental shortest paths (Cotton
and Maler's potential repair) with weights `c - k*epsilon`, so strict inequalities are exact.
A push that keeps the current potential costs a comparison per constraint. Every other row (more
than two nodes, unequal coefficients, `!=`) is *general*: while one is in the store, feasibility
is also asked of z3 on all constraints, as the original unknowns state them.

chooseTimes runs on the graph when every constraint is a difference and every time one node
(the least solution is then the answer, or one shortest path per time when a bound is open); else
by one certified LP per time (`certified_choose`, runtime/lp.py); else on z3 (`z3_choose_times`).
All give the same exact answers.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.semantics.linear import Constraint, Lin, constraint, ground_truth

ZERO = -1  # the graph node that stands for the number 0 (bounds are edges to and from it)
Weight = tuple[Fraction, int]  # c - k*epsilon as (c, -k): compared lexicographically
_NO_WEIGHT: Weight = (0, 0)


@dataclass
class ChosenTime:
    value: Fraction
    attained: bool  # False: the infimum was not attained (a strict inequality); value lies just above it
    infimum: Fraction | None


@dataclass(frozen=True)
class Bound:
    """The least (greatest) value of an expression over the store. value None: unbounded;
    attained False: a strict inequality leaves it open."""

    value: Fraction | None
    attained: bool


# ---------------------------------------------------------------------------------------------
class DifferenceGraph:
    """Edges u -> v of weight w stand for x_v - x_u <= w. The potential `pi` satisfies every edge
    (pi[v] <= pi[u] + w), which proves the edges feasible; adding an edge that it violates repairs
    it by a Dijkstra search over reduced costs, which reaches u exactly when the edge closes a
    negative cycle. Edges are removed in the reverse order of their addition (scopes)."""

    def __init__(self) -> None:
        self.out: dict[int, list[tuple[int, Weight]]] = {}
        self.inn: dict[int, list[tuple[int, Weight]]] = {}
        self.pi: dict[int, Weight] = {}
        self.trail: list[tuple[int, int]] = []

    def add(self, u: int, v: int, w: Weight) -> bool:
        """Add the edge; False (and no change) if it makes the edges infeasible."""
        pi, out, inn = self.pi, self.out, self.inn
        pu, pv = pi.get(u, _NO_WEIGHT), pi.get(v, _NO_WEIGHT)
        cand = (pu[0] + w[0], pu[1] + w[1])
        if cand < pv:
            if not out.get(v) and not inn.get(v):  # v has no edge yet: move it alone
                pi[v] = cand
            elif not out.get(u) and not inn.get(u):
                pi[u] = (pv[0] - w[0], pv[1] - w[1])
            else:
                # lower v and what it reaches, or raise u and what reaches it (the same repair on the
                # reversed graph with negated potentials); not through the hub 0 when avoidable
                repaired = self._repair(v, u, cand, out, 1) if v != ZERO else \
                    self._repair(u, v, (-pv[0] + w[0], -pv[1] + w[1]), inn, -1)
                if repaired is None:
                    return False
                pi.update(repaired)
        out.setdefault(u, []).append((v, w))
        inn.setdefault(v, []).append((u, w))
        self.trail.append((u, v))
        return True

    def _repair(self, start: int, stop: int, cand: Weight, edges: dict, sign: int) -> dict[int, Weight] | None:
        """New potentials (sign * pi) for the nodes that the new edge stop -> start lowers, found
        by Dijkstra over reduced costs; None when the search reaches `stop`: a negative cycle."""
        pi = self.pi
        zero = _NO_WEIGHT

        def p(x: int) -> Weight:
            q = pi.get(x, zero)
            return q if sign == 1 else (-q[0], -q[1])

        ps = p(start)
        gamma = {start: (cand[0] - ps[0], cand[1] - ps[1])}  # how much each potential drops (negative)
        heap = [(gamma[start], start)]
        done: dict[int, Weight] = {}
        while heap:
            g, s = heapq.heappop(heap)
            if s in done or g != gamma[s]:
                continue
            ps = p(s)
            new = done[s] = (ps[0] + g[0], ps[1] + g[1])
            for t, w in edges.get(s, ()):
                if t in done:
                    continue
                pt = p(t)
                gt = (new[0] + w[0] - pt[0], new[1] + w[1] - pt[1])
                if gt < gamma.get(t, zero):
                    if t == stop:
                        return None
                    gamma[t] = gt
                    heapq.heappush(heap, (gt, t))
        return done if sign == 1 else {x: (-q[0], -q[1]) for x, q in done.items()}

    def undo_to(self, mark: int) -> None:
        """Remove the edges added after `len(trail)` was `mark` (the potential stays valid)."""
        while len(self.trail) > mark:
            u, v = self.trail.pop()
            self.out[u].pop()
            self.inn[v].pop()

    def forget(self, node: int) -> None:
        self.pi.pop(node, None)
        self.out.pop(node, None)
        self.inn.pop(node, None)

    def distance(self, source: int, target: int) -> Weight | None:
        """The shortest path weight from source to target (None: no path), i.e. the greatest
        x_target - x_source can be."""
        if source == target:
            return _NO_WEIGHT
        return self.distances(source, target).get(target)

    def distances(self, source: int, target: int | None = None, reverse: bool = False) -> dict[int, Weight]:
        """Shortest path weights from `source` (to it, with reverse), by Dijkstra on the reduced
        costs pi[u] + w - pi[v] >= 0; stops at `target` when one is given."""
        pi = self.pi
        zero = _NO_WEIGHT
        reduced: dict[int, Weight] = {source: zero}
        heap = [(zero, source)]
        done: dict[int, Weight] = {}
        edges = self.inn if reverse else self.out
        while heap:
            d, s = heapq.heappop(heap)
            if s in done:
                continue
            done[s] = d
            if s == target:
                break
            ps = pi.get(s, zero)
            for t, w in edges.get(s, ()):
                if t in done:
                    continue
                pt = pi.get(t, zero)
                r = (pt[0] + w[0] - ps[0], pt[1] + w[1] - ps[1]) if reverse else \
                    (ps[0] + w[0] - pt[0], ps[1] + w[1] - pt[1])
                dt = (d[0] + r[0], d[1] + r[1])
                if t not in reduced or dt < reduced[t]:
                    reduced[t] = dt
                    heapq.heappush(heap, (dt, t))
        ps = pi.get(source, zero)
        if reverse:  # done[t] = reduced d(t, source) = d(t, source) + pi[t] - pi[source]
            return {t: (d[0] - pi.get(t, zero)[0] + ps[0], d[1] - pi.get(t, zero)[1] + ps[1]) for t, d in done.items()}
        return {t: (d[0] + pi.get(t, zero)[0] - ps[0], d[1] + pi.get(t, zero)[1] - ps[1]) for t, d in done.items()}


def _num(x: Fraction) -> Fraction | int:
    """An integral rational as an int: the graph's arithmetic then stays in ints."""
    return x.numerator if x.denominator == 1 else x


# ---------------------------------------------------------------------------------------------
@dataclass
class _Scope:
    ident: int
    constraints: tuple  # the scope's symbolic constraints, over the original unknowns
    edges: int  # the graph's trail length when the scope opened
    nodes: int  # the node count when the scope opened
    assigned: list = field(default_factory=list)  # unknowns given a node form in this scope
    general: int = 0  # general rows among the constraints
    feasible: bool = True


class _Basis:
    """The change of variables: unknown -> ((node, coefficient), ...)."""

    def __init__(self) -> None:
        self.form: dict[int, tuple[tuple[int, Fraction], ...]] = {}
        self.nodes = 0

    def nodes_of(self, lin: Lin, skip: int | None = None) -> dict[int, Fraction]:
        out: dict[int, Fraction] = {}
        form = self.form
        for k, a in lin.coeffs.items():
            if k == skip:
                continue
            if a.denominator == 1:
                a = a.numerator
            for n, b in form[k]:
                c = out.get(n, 0) + (a if b == 1 else a * b)
                if c:
                    out[n] = c
                else:
                    del out[n]
        return out

    def introduce(self, cs: list[Constraint], scope: _Scope) -> None:
        """Give every unknown of cs that has no form yet one (see the module docstring)."""
        for lin, _ in cs:
            for w in lin.coeffs:
                if w not in self.form:
                    self.form[w] = self._best_form(w, cs)
                    scope.assigned.append(w)

    def _best_form(self, w: int, cs: list[Constraint]) -> tuple[tuple[int, Fraction], ...]:
        """w = N - r*n for a new node N: the r and n (from a constraint a*w + b*n + c) that make the
        most of cs bounds or differences; w = N when no candidate does better."""
        rests = []
        for lin, _ in cs:
            a = lin.coeffs.get(w)
            if a is not None and all(k == w or k in self.form for k in lin.coeffs):
                rests.append((_num(a), self.nodes_of(lin, skip=w)))
        candidates: list[tuple[int, Fraction | int] | None] = [None]
        for a, rest in rests:
            if len(rest) == 1:
                (n, b), = rest.items()
                r = _ratio(b, a)
                if r != -1 and (n, r) not in candidates:
                    candidates.append((n, r))
        node = self.nodes
        self.nodes += 1
        best, best_score = None, -1
        for cand in candidates:
            score = sum(_difference_with(rest, a, cand) for a, rest in rests)
            if score > best_score:
                best, best_score = cand, score
        return ((node, 1),) if best is None else ((node, 1), (best[0], _num(-best[1])))


def _ratio(b: Fraction | int, a: Fraction | int) -> Fraction | int:
    """b / a exactly, an int when it is whole (the common case: coefficients +-1)."""
    if type(a) is int and type(b) is int and b % a == 0:
        return b // a
    return _num(Fraction(b) / a)


def _difference_with(rest: dict, a: Fraction | int, cand: tuple[int, Fraction | int] | None) -> bool:
    """Is a*w + rest a bound or a difference once w = N - r*n (cand = (n, r); None: w = N)?"""
    if cand is None:
        return not rest or (len(rest) == 1 and next(iter(rest.values())) == -a)
    n, r = cand
    if len(rest) - (n in rest):  # another node stays: neither (decided before any arithmetic)
        return False
    c = rest.get(n, 0) - a * r
    return c == 0 or c == -a


def _is_difference(nodes: dict) -> bool:
    if len(nodes) == 1:
        return True
    if len(nodes) == 2:
        a, b = nodes.values()
        return a == -b
    return False


def _edges(nodes: dict[int, Fraction], const: Fraction, op: str) -> list[tuple[int, int, Weight]] | None:
    """The graph edges of `sum nodes + const op 0`; None when it is not a bound or a difference."""
    if op == "!=" or not _is_difference(nodes):
        return None
    if len(nodes) == 1:
        (n, a), = nodes.items()
        p, q = (n, ZERO) if a > 0 else (ZERO, n)  # a*(x_p - x_q) + const, with a > 0
        a = abs(a)
    else:
        (n, a), (m, _) = nodes.items()
        p, q = (n, m) if a > 0 else (m, n)
        a = abs(a)
    w = _num(-const / a if a != 1 else -const)
    strict = -1 if op == "<" else 0
    if op == "=":
        return [(q, p, (w, 0)), (p, q, (-w, 0))]
    return [(q, p, (w, strict))]


# ---------------------------------------------------------------------------------------------
class Store:
    def __init__(self) -> None:
        self.names: list[str] = []
        self.level = 0
        self._scopes: list[_Scope] = []
        self._graph = DifferenceGraph()
        self._basis = _Basis()
        self._general = 0  # general rows in the open scopes
        self._opened = 0
        self._z3: _Z3Mirror | None = None

    def new_var(self, name: str) -> Lin:
        self.names.append(name)
        return Lin.var(len(self.names) - 1)

    # ----------------------------------------------------------------- scopes
    def push(self, constraints) -> bool:
        """Open a scope with these constraints; False if the store became infeasible (pop it anyway)."""
        self.level += 1
        self._opened += 1
        symbolic = []
        ok = True
        for c in constraints:
            truth = ground_truth(c)
            if truth is False:
                ok = False
                break
            if truth is None:
                symbolic.append(c)
        scope = _Scope(self._opened, tuple(symbolic), len(self._graph.trail), self._basis.nodes)
        self._scopes.append(scope)
        if ok and symbolic:
            ok = self._add(symbolic, scope)
        scope.feasible = ok and (not self._scopes[-2:-1] or self._scopes[-2].feasible)
        return scope.feasible

    def _add(self, symbolic: list[Constraint], scope: _Scope) -> bool:
        basis, graph = self._basis, self._graph
        basis.introduce(symbolic, scope)
        rows = [_edges(basis.nodes_of(lin), lin.const, op) for lin, op in symbolic]
        scope.general = sum(edges is None for edges in rows)
        self._general += scope.general
        for edges in rows:
            for u, v, w in edges or ():
                if not graph.add(u, v, w):
                    return False
        return self._mirror().check() if self._general else True

    def pop_to(self, level: int) -> None:
        while self.level > level:
            scope = self._scopes.pop()
            self.level -= 1
            self._general -= scope.general
            self._graph.undo_to(scope.edges)
            for w in scope.assigned:
                del self._basis.form[w]
            for n in range(scope.nodes, self._basis.nodes):
                self._graph.forget(n)
            self._basis.nodes = scope.nodes

    def feasible_with(self, constraints) -> bool:
        ok = self.push(constraints)
        self.pop_to(self.level - 1)
        return ok

    def rows(self) -> list[Constraint]:
        """The symbolic constraints of the open scopes, over the original unknowns."""
        return [c for s in self._scopes for c in s.constraints]

    # ----------------------------------------------------------------- bounds and chooseTimes
    def node_form(self, lin: Lin) -> tuple[dict[int, Fraction], Fraction] | None:
        """lin over the graph's nodes, or None when the graph alone does not decide it (a general
        row in the store, an unknown no constraint mentions)."""
        if self._general or any(k not in self._basis.form for k in lin.coeffs):
            return None
        return self._basis.nodes_of(lin), lin.const

    def bound(self, lin: Lin, maximise: bool = False) -> Bound | None:
        """The least (greatest) value of lin over the store, exactly; None: the graph cannot say
        (see `node_form`), ask z3."""
        form = self.node_form(lin)
        if form is None or len(form[0]) > 1:
            return None
        nodes, const = form
        if not nodes:
            return Bound(const, True)
        (n, a), = nodes.items()
        b = self._node_bound(n, maximise == (a > 0))
        if b is None:
            return Bound(None, False)
        return Bound(const + a * b[0], b[1] == 0)

    def _node_bound(self, n: int, upper: bool) -> Weight | None:
        """The greatest (least) value of node n as a weight; None: unbounded."""
        if upper:
            return self._graph.distance(ZERO, n)
        d = self._graph.distance(n, ZERO)
        return None if d is None else (-d[0], -d[1])

    def choose_times(self, times: list[Lin]) -> list[ChosenTime]:
        """chooseTimes: minimise the first time, fix it, then the next, ... (exact)."""
        return self.choose_times_with(times, [])

    def choose_times_with(self, times: list[Lin], extra: list[Constraint]) -> list[ChosenTime]:
        """chooseTimes under extra constraints (e.g. the objective fixed at its optimum)."""
        level = self.level
        try:
            if self.push(extra):
                chosen = self._graph_choose(times)
                if chosen is None:
                    chosen = certified_choose(self.rows(), times)
                if chosen is not None:
                    return chosen
            return z3_choose_times(self._mirror().solver.assertions(), times, self.z3)
        finally:
            self.pop_to(level)

    def _graph_choose(self, times: list[Lin]) -> list[ChosenTime] | None:
        forms = [self.node_form(t) for t in times]
        if any(f is None or len(f[0]) > 1 for f in forms):
            return None
        least = self._least(forms)
        if least is not None:
            return least
        level = self.level
        out = []
        for t in times:
            b = self.bound(t)
            if b is None or b.value is None:
                self.pop_to(level)
                return None  # unbounded below: z3 says what the model gives
            value = b.value if b.attained else self._near(t, b.value)
            if value is None:
                self.pop_to(level)
                return None
            self.push([constraint(t, "=", Lin.num(value))])
            out.append(ChosenTime(value, b.attained, b.value))
        self.pop_to(level)
        return out

    def _least(self, forms) -> list[ChosenTime] | None:
        """When every time is a node with a positive coefficient and an attained lower bound, the
        least solution of the differences minimises all of them at once: that is chooseTimes."""
        if any(f[0] and next(iter(f[0].values())) < 0 for f in forms):
            return None
        to_zero = self._graph.distances(ZERO, reverse=True)  # d(n, 0): n >= -d(n, 0)
        out = []
        for nodes, const in forms:
            if not nodes:
                out.append(ChosenTime(const, True, const))
                continue
            (n, a), = nodes.items()
            d = to_zero.get(n)
            if d is None or d[1] != 0:
                return None
            value = const - a * d[0]
            out.append(ChosenTime(value, True, value))
        return out

    def _near(self, t: Lin, infimum: Fraction) -> Fraction | None:
        """The first of infimum + 1, + 1/2, + 1/4, ... that the store allows (as z3's path does)."""
        delta = Fraction(1)
        for _ in range(200):
            if self.feasible_with([constraint(t, "=", Lin.num(infimum + delta))]):
                return infimum + delta
            delta /= 2
        return None

    # ----------------------------------------------------------------- z3 views of the store
    @property
    def solver(self):
        """A z3 solver holding the store's constraints over the original unknowns."""
        return self._mirror().solver

    @property
    def vars(self) -> list:
        """z3's names of the unknowns (`name#index`), made when first asked for."""
        return self._mirror(sync=False).vars()

    def z3(self, lin: Lin):
        return self._mirror(sync=False).expr(lin)

    def z3_constraint(self, c: Constraint):
        return self._mirror(sync=False).constraint(c)

    def _mirror(self, sync: bool = True) -> _Z3Mirror:
        if self._z3 is None:
            self._z3 = _Z3Mirror(self)
        if sync:
            self._z3.sync()
        return self._z3


class _Z3Mirror:
    """z3's copy of the open scopes, brought up to date only when someone asks z3."""

    def __init__(self, store: Store) -> None:
        import z3

        self.z3 = z3
        self.store = store
        self.solver = z3.Solver()
        self.solver.set("arith.solver", 2)
        self._vars: list = []
        self._scopes: list[int] = []

    def vars(self) -> list:
        z3 = self.z3
        names = self.store.names
        while len(self._vars) < len(names):
            self._vars.append(z3.Real(f"{names[len(self._vars)]}#{len(self._vars)}"))
        return self._vars

    def expr(self, lin: Lin):
        z3 = self.z3
        vs = self.vars()
        terms = [_real(z3, v) * vs[k] for k, v in lin.coeffs.items()]
        return z3.Sum(_real(z3, lin.const), *terms) if terms else _real(z3, lin.const)

    def constraint(self, c: Constraint):
        lin, op = c
        e = self.expr(lin)
        return {"<=": e <= 0, "<": e < 0, "=": e == 0, "!=": e != 0}[op]

    def sync(self) -> None:
        scopes = self.store._scopes
        keep = 0
        while keep < len(self._scopes) and keep < len(scopes) and self._scopes[keep] == scopes[keep].ident:
            keep += 1
        if len(self._scopes) > keep:
            self.solver.pop(len(self._scopes) - keep)
            del self._scopes[keep:]
        for s in scopes[keep:]:
            self.solver.push()
            if s.constraints:
                self.solver.add(*[self.constraint(c) for c in s.constraints])
            self._scopes.append(s.ident)

    def check(self) -> bool:
        return self.solver.check() == self.z3.sat


def _real(z3, v: Fraction):
    return z3.RealVal(v.numerator) if v.denominator == 1 else z3.RealVal(f"{v.numerator}/{v.denominator}")


# ---------------------------------------------------------------------------------------------
def certified_choose(rows: list[Constraint], times: list[Lin]) -> list[ChosenTime] | None:
    """chooseTimes by one certified LP per time (runtime/lp.py): its least value, proved, then
    fixed; None as soon as one is not proved (an open bound, an unbounded time, a `!=`)."""
    from tgolc.runtime.lp import certified_minimum

    rows = list(rows)
    out = []
    for t in times:
        if t.is_const:
            out.append(ChosenTime(t.const, True, t.const))
            continue
        least = certified_minimum(rows, t)
        if least is None:
            return None
        out.append(ChosenTime(least.value, True, least.value))
        rows.append(constraint(t, "=", Lin.num(least.value)))
    return out


def z3_choose_times(assertions, times: list[Lin], to_z3) -> list[ChosenTime]:
    """chooseTimes by z3's Optimize over these assertions (exact; handles strict inequalities)."""
    import z3

    opt = z3.Optimize()
    opt.add(*assertions)
    out = []
    for t in times:
        if t.is_const:
            out.append(ChosenTime(t.const, True, t.const))
            continue
        expr = to_z3(t)
        opt.push()
        handle = opt.minimize(expr)
        opt.check()
        lower = handle.lower()
        opt.pop()
        value, attained, infimum = _infimum(opt, expr, lower)
        opt.add(expr == _real(z3, value))
        out.append(ChosenTime(value, attained, infimum))
    return out


def _fraction(v) -> Fraction:
    import z3

    v = z3.simplify(v)
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())
    if z3.is_int_value(v):
        return Fraction(v.as_long())
    raise ValueError(str(v))


def _infimum(opt, expr, lower) -> tuple[Fraction, bool, Fraction | None]:
    import z3

    text = str(lower)
    if "oo" in text:
        # unbounded below: cannot happen for action times (start(S0) bounds the first one); take the model's value
        opt.check()
        return _fraction(opt.model().eval(expr, model_completion=True)), False, None
    if "epsilon" not in text:
        return _fraction(lower), True, _fraction(lower)
    inf = _fraction(z3.substitute(lower, *[(c, z3.RealVal(0)) for c in _epsilons(lower)]))
    delta = Fraction(1)
    for _ in range(200):
        opt.push()
        opt.add(expr == _real(z3, inf + delta))
        ok = opt.check() == z3.sat
        opt.pop()
        if ok:
            return inf + delta, False, inf
        delta /= 2
    opt.check()
    return _fraction(opt.model().eval(expr, model_completion=True)), False, inf


def _epsilons(e):
    import z3

    out = []
    stack = [e]
    while stack:
        x = stack.pop()
        if z3.is_const(x) and not z3.is_rational_value(x) and not z3.is_int_value(x) and "epsilon" in str(x):
            out.append(x)
        stack.extend(x.children())
    return out
