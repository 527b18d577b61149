"""The arc encoding: one selector per edge, no step index, for programs that visit every control state
at most once.

In: a compressed Automaton and an objective. Out: a `MilpModel` whose decode follows the selected
edges from the root. `arc_form(aut)` (arcform.py, with the analysis the encoding reads) says whether
the encoding applies (None) or why not.

When it applies. Every edge's source must have one *time source*: the once-group (horizon.py) or
the single action edge whose taking leads there, or the start. A state whose every way in passes
one once-group G is visited at most once (G is taken at most once), a state entered through one
other edge only as often as that edge's source; with every cycle of the automaton passing a
once-edge (horizon.py's bound exists), induction gives: every state, hence every edge, is taken
at most once in an execution. The fluent literals of the guards must be decidable from which edges
are taken: `not g` where every edge that makes g true lies in the edge's own once-group (so no such
edge came before), and `g` where no edge after this one can make g true and none makes it false (so
g holds iff one of its makers was taken, necessarily before). Numeric fluents may only be
incremented by constants and read by the objective. The TSPTW program (benchmarks/tsptw) and
other "visit each once" programs qualify; the coffee robot, whose coffee machine is visited again
and again, does not.

The model. X_e binary for every edge with a satisfiable guard (edge_times), F_n for final states;
flow conservation at every state (in = out, the root's in is 1), sum F = 1; sum over a once-group of
X <= 1. One time column per time source: T_G for a group (the time of its edge), tau_e for another
action edge (its last action's time); `now` on an edge is its source's time source. Registers get
one column per (state, register): each state is visited once, so its registers have one value.
Guards, the time equation and register bindings are big-M rows on X_e with M from the columns'
bounds, as in the step encoding (encode.py); registers not rebound on an edge are carried. Cycles
with a positive duration are cut by the time rows (summing them around a cycle gives
0 >= its duration); the other edges by MTZ order rows u_dst >= u_src + 1 - K (1 - X_e), left out only
for an edge whose wait is proven exactly and far above the solver's tolerances (`ArcEncoder.order`).
This is the hand-written arc-and-time TSPTW model (benchmarks/tsptw/reference_milp.py), derived
from the program.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
from tgolc.compiler.backends.milp.arcform import ArcForm, _initially, _literals
from tgolc.compiler.backends.milp.encode import (
    EPS,
    PRUNE_ALLOWANCE,
    Builder,
    MilpModel,
    add_coeffs,
    exact_times,
    exclusive_groups,
    has_strict,
    objective_expression,
    proven_box,
    reachable,
    too_late,
)
from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.passes.horizon import action_bounds, once_groups
from tgolc.compiler.passes.timebounds import conjuncts, edge_bounds, time_bound
from tgolc.compiler.semantics import linear
from tgolc.compiler.semantics.automaton import (
    NOW,
    TIME,
    ActEdge,
    Automaton,
    Decoded,
    RAnd,
    RLin,
    RLit,
    ROr,
    substitute_values,
)
from tgolc.compiler.semantics.linear import Lin

_ZERO, _ONE = linear.ZERO, linear.ONE
_START = object()  # `now` before any action in a column form (ArcEncoder.forms): a value, not a column

# An action edge whose exactly proven wait (time - now) exceeds WAIT_MARGIN times its scale (ArcEncoder.scale:
# 1 + the magnitudes of its time rows' columns, which bound their big-Ms) needs no MTZ row: the solvers'
# tolerances (1e-6 on a row, 1e-6 on a binary, which times such a big-M lets a time row slip by about
# 1e-6 of the scale) cannot close a cycle of such edges, a hundred times over
WAIT_MARGIN = 1e-4


class ArcModel(MilpModel):
    """A MilpModel decoded by following the selected edges from the root; `start`: a MIP start for the
    solver (column -> value, the others left to it), or None."""

    start: dict[int, float] | None = None

    def selectors(self) -> list[int]:
        return [col for cols in self.edge_cols.values() for _, col in cols]

    def decode(self, values: np.ndarray):
        out, n, seen = [], self.root, set()
        while n not in seen:
            seen.add(n)
            taken = [(e, col) for e, col in self.edge_cols.get(n, []) if values[col] > 0.5]
            if not taken:
                break
            e, _ = taken[0]
            if isinstance(e, ActEdge):
                out.append(e)
            n = e.dst
        return Decoded(out)  # the actions, with the pi bindings of their edges


class ArcEncoder(ArcForm):
    """The arc MILP of one automaton (module docstring), built on its arc form."""

    def __init__(self, aut: Automaton, objective, max_actions: int | None = None, margin: float = EPS,
                 deadline: Deadline = NO_DEADLINE, exact: bool = False, pruning: bool = True,
                 start_path=None):
        """`start_path`: the exact search's outcome (labels.Outcome) when it ran, whose path (if any) is the
        MIP start instead of the float search's (the search itself reads only the ArcForm)."""
        self.args = (aut, objective, max_actions, margin, deadline)
        self.start_path = start_path
        self.pruning = pruning  # False: the exact path's model, no arc dropped on a float bound (encode.exact_times)
        self.eps = margin  # of strict inequalities; 0: their relaxation to <=
        self.deadline = deadline
        super().__init__(aut, objective)  # the analysis; ValueError where the encoding does not apply
        self.max_actions = max_actions
        self.b = Builder(exact)
        model = aut.model
        self.start = float(model.start)
        self.start_value = Fraction(model.start) if exact else self.start  # `now` before any action, in rows
        self.bound_times()
        self.R: dict[tuple[int, object], int] = {}
        self.T: dict[object, int] = {}
        self._slack: dict[int, dict] = {}
        self._bound: dict[int, dict] = {}
        self._at_start: dict[tuple[int, int], tuple[Lin, Lin]] = {}  # (edge, id(lin)) -> (lin, lin bound)
        self._forms: dict[int, dict | None] = {}  # edge -> its symbols' column forms (`forms`)

    def bound_times(self) -> None:
        """The time bound and each edge's time bounds (passes/timebounds.py), which the model's columns need."""
        aut, objective, _, _, deadline = self.args
        self.time_bound, self.bound = proven_box(time_bound(aut, action_bounds(aut)[1] or 0, deadline), aut, objective)
        self.b.box = (-Fraction(self.bound), Fraction(self.bound))
        self.times, self.ranges = edge_bounds(aut, self.start, self.bound, deadline)
        if not self.pruning:
            self.times = exact_times(self.times, self.bound)

    # ----------------------------------------------------------------- columns
    def time_of(self, source) -> int | float:
        return self.start_value if source == "start" else self.T[source]

    def reg(self, n: int, r) -> int:
        if (n, r) not in self.R:
            lo, hi = self.ranges.get(r, (-self.bound, self.bound))
            self.R[(n, r)] = self.b.col(f"R[n{n},{self.aut.registers.get(r, r)}]", lo, hi)
        return self.R[(n, r)]

    def bindings(self, e) -> dict:
        """An action chain's bindings as substitutions: each of its own register copies is the value it
        was bound to (over the symbols where the chain starts), so they need no columns."""
        if not isinstance(e, ActEdge):
            return {}
        if e.eid not in self._bound:
            values: dict = {}
            for r, v in e.binds:
                values[r] = substitute_values(v, values)
            self._bound[e.eid] = values
        return self._bound[e.eid]

    def at_start(self, lin: Lin, e) -> Lin:
        """lin over the symbols where the edge's chain starts (its bindings substituted), once per edge and
        expression: the guard's rows (`lin`), `slack`, `scale` and `proven_wait` read the same ones. Keyed
        by the expression's identity (hashing a Lin builds a frozenset); the entry keeps the expression,
        so its id is not reused while the entry lives."""
        if not isinstance(e, ActEdge):
            return lin
        key = (e.eid, id(lin))
        found = self._at_start.get(key)
        if found is None or found[0] is not lin:
            found = self._at_start[key] = (lin, _substituted(lin, self.bindings(e)))
        return found[1]

    def slack(self, e) -> dict:
        """A register of the edge's own (every way into its source gives it a fresh value, no later state
        reads it: ArcForm.slack_register) that its time expression contains is the edge's slack, as the
        waiting time `w` in `visit(loc, c, now + dist(loc, c) + w)`: solved from `time = e.time` and
        substituted, so that the edge's rows read `time - now - dist >= 0` with the tight big-M of the
        hand-written model."""
        if not isinstance(e, ActEdge) or e.eid in self._slack:
            return self._slack.get(e.eid, {})
        time, found = self.at_start(e.time, e), {}
        registers = self.aut.nodes[e.dst].registers
        chosen = self.slack_register(e, time.coeffs, lambda: [self.at_start(v, e).coeffs for r, v in e.outs if r in registers])
        if chosen is not None:
            r, c = chosen
            solved = Lin.var(TIME) - (time - Lin.var(r).scale(c))  # r = (time - the rest of e.time) / c
            found = {r: solved if c == 1 else solved.scale(1 / c)}
        self._slack[e.eid] = found
        return found

    def lin(self, lin: Lin, e) -> tuple[dict[int, float], float]:
        """Columns and constant of an edge's linear expression: `now` its source's time, `time` its own.
        The bindings are substituted first (at_start), then the slack and the columns in one pass over the
        result, by the symbols' column forms (`forms`): the same sums, in the same order, as substituting
        the slack (linear.replace) and mapping each symbol of the result to its column, since distinct
        symbols have distinct columns (an edge whose `now` and `time` share one, a once-group's edge
        back into its own group, takes those two steps)."""
        lin = self.at_start(lin, e)
        forms = self.forms(e)
        if forms is None:
            return self.columns(_substituted(lin, self.slack(e)), e)
        acc: dict = {}  # column (or an unresolved register, or _START) -> exact coefficient
        get, plus, times = acc.get, linear.plus, linear.times
        const = lin.const
        for sym, c in lin.coeffs.items():
            form = forms.get(sym)
            if form is None:
                form = forms[sym] = ((sym, _ONE),), _ZERO  # a register: resolved below, as `columns` would
            pairs, k = form
            for key, v in pairs:
                x = times(c, v)
                old = get(key)
                if old is None:
                    acc[key] = x
                elif (x := plus(old, x)):
                    acc[key] = x
                else:
                    del acc[key]
            if k:
                const = plus(const, times(k, c))
        exact = self.b.exact  # Fractions in exact mode, else floats
        coeffs: dict[int, float] = {}
        const = const if exact else _float(const)
        for key, c in acc.items():
            c = c if exact else _float(c)
            if key is _START:
                const += c * self.start_value
            else:
                coeffs[key if isinstance(key, int) else self.column(key, e)] = c
        return coeffs, const

    def columns(self, lin: Lin, e) -> tuple[dict[int, float], float]:
        """The columns and constant of a substituted expression of the edge (its symbols mapped by `column`)."""
        exact = self.b.exact
        coeffs: dict[int, float] = {}
        const = lin.const if exact else _float(lin.const)
        for sym, c in lin.coeffs.items():
            t = self.column(sym, e)
            c = c if exact else _float(c)
            if not isinstance(t, int):  # a value, not a column
                const += c * t
            else:
                coeffs[t] = coeffs.get(t, 0) + c
        return coeffs, const

    def forms(self, e) -> dict | None:
        """Per edge, once: `now`, `time` and the slack as (pairs of a column, or _START for `now` before any
        action, and its coefficient), constant); None for an edge whose `now` and `time` are one column (or
        have none: `columns` then says which is missing, if the edge's expressions read it)."""
        if e.eid in self._forms:
            return self._forms[e.eid]
        source = self.a.source.get(e.src)
        now = _START if source == "start" else self.T.get(source)
        time = self.T.get(self.key(e)) if isinstance(e, ActEdge) else None
        forms: dict | None = None
        if now is not None and (time is None) == (not isinstance(e, ActEdge)) and time != now:
            forms = {NOW: (((now, _ONE),), _ZERO)}
            if time is not None:
                forms[TIME] = (((time, _ONE),), _ZERO)
                for r, value in self.slack(e).items():
                    pairs = tuple(((time if s is TIME else now if s is NOW else s), c) for s, c in value.coeffs.items())
                    forms[r] = (pairs, value.const)
        self._forms[e.eid] = forms
        return forms

    def column(self, sym, e) -> int | float:
        """The column (or, for `now` before any action, the value) a symbol of the edge's substituted
        expressions stands for."""
        if sym is NOW:
            return self.time_of(self.a.source[e.src])
        if sym is TIME:
            return self.T[self.key(e)]
        if not isinstance(e, ActEdge) and (sym in e.fresh or any(sym == r for r, _ in e.binds)):
            return self.reg(e.dst, sym)  # an action-free path reads what it binds as bound (chains.py)
        return self.reg(e.src, sym)

    # ----------------------------------------------------------------- rows (big-M from the builder: encode.Builder.implies_le)
    def equal_if(self, sel: int, left: dict[int, float], coeffs: dict[int, float], const: float) -> None:
        diff = add_coeffs(left, coeffs, -1)
        self.b.implies_le(sel, diff, -const)
        self.b.implies_le(sel, {c: -v for c, v in diff.items()}, const)

    def guard(self, sel: int, r, e) -> None:
        match r:
            case RLit():
                return  # decided by which edges are taken (rows in build)
            case RLin(lin=lin, op=op):
                coeffs, const = self.lin(lin, e)
                neg = {c: -v for c, v in coeffs.items()}
                if op in ("<=", "="):
                    self.b.implies_le(sel, coeffs, const)
                if op == "=":
                    self.b.implies_le(sel, neg, -const)
                strict = self.eps > 0  # else strict rows are relaxed to <=
                if op == "<":
                    self.b.implies_le(sel, coeffs, const, self.eps, strict)
                if op == "!=":
                    z1, z2 = self.b.binary("neq"), self.b.binary("neq")
                    self.b.le({z1: -1.0, z2: -1.0, sel: 1.0}, 0.0)
                    self.b.implies_le(z1, coeffs, const, self.eps, strict)
                    self.b.implies_le(z2, neg, -const, self.eps, strict)
            case RAnd(args=args):
                strongest: dict[frozenset, tuple[float, dict, float]] = {}
                for a in args:  # of `lin <= 0` rows over the same columns only the strongest matters
                    if isinstance(a, RLin) and a.op == "<=":
                        coeffs, const = self.lin(a.lin, e)
                        key = frozenset(coeffs.items())
                        if key not in strongest or const > strongest[key][0]:
                            strongest[key] = (const, coeffs, const)
                    else:
                        self.guard(sel, a, e)
                for _, coeffs, const in strongest.values():
                    self.b.implies_le(sel, coeffs, const)
            case ROr(args=args):
                if not args:
                    self.b.le({sel: 1.0}, 0.0)
                    return
                zs = [self.b.binary("or") for _ in args]
                self.b.le({**{z: -1.0 for z in zs}, sel: 1.0}, 0.0)
                for z, a in zip(zs, args):
                    self.guard(z, a, e)

    # ----------------------------------------------------------------- the model
    def build(self) -> ArcModel:
        aut, b, a = self.aut, self.b, self.a
        nodes = aut.nodes
        edges = [e for n in nodes for e in (*n.eps, *n.acts)
                 if e.src in a.source and (not isinstance(e, ActEdge) or self.times[e.eid] is not None)]
        for e in edges:  # time columns: one per time source
            if isinstance(e, ActEdge):
                tb, k = self.times[e.eid], self.key(e)
                lo, hi = (tb.lo, tb.hi) if k not in self.T else (min(b.lower[self.T[k]], tb.lo), max(b.upper[self.T[k]], tb.hi))
                if k in self.T:
                    b.lower[self.T[k]], b.upper[self.T[k]] = lo, hi
                else:
                    self.T[k] = b.col(f"T[{_shown(e) if k[0] == 'edge' else f'group{k[1]}'}]", lo, hi)
        edges = [e for e in edges if a.source[e.src] == "start" or a.source[e.src] in self.T]
        edges = self.prune(edges)
        X: dict[int, int] = {}
        edge_cols: dict[int, list] = {}
        into: dict[int, list] = {}
        for e in edges:
            X[e.eid] = b.binary(f"X[{_shown(e)}@n{e.src}->n{e.dst}]")
            edge_cols.setdefault(e.src, []).append((e, X[e.eid]))
            into.setdefault(e.dst, []).append(X[e.eid])
        finals = {n.index: b.binary(f"F[n{n.index}]") for n in nodes
                  if n.final and (n.index in a.source or n.index in a.sinks)}
        for n in nodes:  # flow: in = out, the root's in is 1
            row = {X[e.eid]: 1.0 for e, _ in edge_cols.get(n.index, [])}
            if n.index in finals:
                row[finals[n.index]] = 1.0
            for col in into.get(n.index, []):
                row[col] = row.get(col, 0.0) - 1.0
            if row:
                b.eq(row, 1.0 if n.index == aut.root else 0.0)
        b.eq({f: 1.0 for f in finals.values()}, 1.0)
        for ids in once_groups(aut):
            cols = [X[i] for i in ids if i in X]
            if len(cols) > 1:
                b.le({c: 1.0 for c in cols}, 1.0)
        makers: dict[tuple, list[int]] = {}
        for e in edges:
            if isinstance(e, ActEdge):
                for g in (e.effects or aut.effects[e.action]).adds:
                    makers.setdefault(g, []).append(X[e.eid])
        needs: dict[tuple, list] = {}
        for e in edges:
            for lit in _literals(e.guard):
                if _initially(aut, (lit.fluent, lit.key)):  # constant (arc_form): `g` holds, `not g` never does
                    if not lit.positive:
                        b.le({X[e.eid]: 1.0}, 0.0)
                elif lit.positive:
                    needs.setdefault((lit.fluent, lit.key), []).append((e, [X[e.eid]]))
        after = {}
        for uses in needs.values():
            for e, _ in uses:
                if e.dst not in after:
                    after[e.dst] = reachable(nodes, e.dst)
        for g, uses in needs.items():  # g holds at such an edge iff one of its makers was taken (all before it),
            for group in exclusive_groups(uses, after):  # summed over edges of which no execution takes two
                b.le({**{cols[0]: 1.0 for _, cols in group}, **{m: -1.0 for m in makers.get(g, [])}}, 0.0)
        for e in edges:
            self.deadline.check("encoding")
            x = X[e.eid]
            self.guard(x, e.guard, e)
            if isinstance(e, ActEdge) and not self.slack(e):  # with a slack, time = e.time is what defines it
                coeffs, const = self.lin(e.time, e)
                self.equal_if(x, {self.T[self.key(e)]: 1.0}, coeffs, const)
            for r, val in ([] if isinstance(e, ActEdge) else e.binds):  # eps: the destination's registers
                coeffs, const = self.lin(val, e)  # (a chain's own copies are substituted: ArcEncoder.bindings)
                self.equal_if(x, {self.reg(e.dst, r): 1.0}, coeffs, const)
            defined = dict(e.outs) if isinstance(e, ActEdge) else {r: None for r, _ in e.binds}
            if not isinstance(e, ActEdge):
                defined.update({r: None for r in e.fresh})
            for r in nodes[e.dst].registers:
                if r in defined and defined[r] is None:
                    continue
                value = defined.get(r, Lin.var(r))
                coeffs, const = self.lin(value, e)
                self.equal_if(x, {self.reg(e.dst, r): 1.0}, coeffs, const)
        self.order(edges, X)
        if self.max_actions is not None:
            b.le({X[e.eid]: float(len(e.actions)) for e in edges if isinstance(e, ActEdge)}, float(self.max_actions))
        c = self.objective_row(edges, X)
        n = len(b.names)
        A_ub, A_eq = Builder.matrix(b.ub_rows, n), Builder.matrix(b.eq_rows, n)
        integer = np.array(b.integer, dtype=bool)
        stats = {"encoding": "arcs", "variables": n, "binaries": int(integer.sum()),
                 "rows": A_ub.shape[0] + A_eq.shape[0], "nonzeros": int(A_ub.nnz + A_eq.nnz),
                 "control_states": len(nodes), "time_bound": self.bound}
        model = ArcModel(0, self.bound, b.names, np.array(b.lower), np.array(b.upper), integer, A_ub, np.array(b.ub_rhs),
                         A_eq, np.array(b.eq_rhs), c, self.sense, [], list(self.T.values()), list(self.T.values()), stats,
                         self.time_bound.proven, self.time_bound.why, self.eps <= self.time_bound.margin or not has_strict(aut))
        model.edge_cols, model.root = edge_cols, aut.root
        if not b.exact:
            model.start = self.start_values(edges, X, finals)
        if b.exact:
            model.exact = b.exact_model(self.terms, self.sense)
        args = self.args
        model.rebuild_exact = lambda: ArcEncoder(*args, exact=True, pruning=self.pruning).build()
        return model

    def start_values(self, edges: list, X: dict[int, int], finals: dict[int, int]) -> dict[int, float] | None:
        """A MIP start: the selectors of the first as-soon-as-possible path (start.py) at 1, every other
        selector and final at 0 (the solver completes the continuous columns); None when none is found."""
        from tgolc.compiler.backends.milp.start import first_path

        if self.start_path is not None:  # the exact search ran (and ran out of budget): its best path, if any
            found = None if self.start_path.path is None else (self.start_path.path, self.start_path.final)
        else:
            left = self.deadline.left()  # a quarter of what is left of the command's time limit, at most
            found = first_path(self, edges, self.aut.root, self.start, self.max_actions,
                               None if left is None else left / 4)
        if found is None:
            return None
        path, end = found
        if end not in finals:
            return None
        values = dict.fromkeys(X.values(), 0.0) | dict.fromkeys(finals.values(), 0.0)
        values.update({X[e.eid]: 1.0 for e in path})
        values[finals[end]] = 1.0
        return values

    def prune(self, edges: list) -> list:
        """Drop the action edges that start too late for their own window: the earliest time of their
        source's time source plus their least duration passes their latest time (the hand-written
        model's arc test a_i + d_ij > b_j). The time sources' lower bounds rise with the edges left,
        to a fixed point."""
        b = self.b
        acts = {e.eid: (self.a.source[e.src], self.key(e), self.times[e.eid]) for e in edges if isinstance(e, ActEdge)}
        while True:
            low = {k: b.lower[c] for k, c in self.T.items()}
            low["start"] = self.start
            kept = [e for e in edges if e.eid not in acts or
                    not too_late(low[(f := acts[e.eid])[0]] + f[2].wait, f[2].hi)]
            best: dict[object, float] = {}
            for e in kept:
                if e.eid in acts:
                    source, k, tb = acts[e.eid]
                    best[k] = min(best.get(k, float("inf")), max(tb.lo, low[source] + tb.wait))
            raised = False
            for k, c in self.T.items():
                # raised to a float sum less its allowance (encode.too_late), so as to cut off no exact time
                if k in best and best[k] - PRUNE_ALLOWANCE * max(1.0, abs(best[k])) > b.lower[c] + 1e-9:
                    b.lower[c] = min(best[k] - PRUNE_ALLOWANCE * max(1.0, abs(best[k])), b.upper[c])
                    raised = True
            if len(kept) == len(edges) and not raised:
                return kept
            edges = kept

    def order(self, edges: list, X: dict[int, int]) -> None:
        """MTZ rows on the action edges that may take no time: no cycle of them without a positive duration.
        An edge goes without its row only if its wait is proven exactly (`proven_wait`, from the edge's own
        data in rationals, not the time-bound LP's floats) and far above what the solver's tolerances let
        its time rows slip: then the time rows alone cut every cycle through it."""
        still = [e for e in edges if isinstance(e, ActEdge) and self.a.source.get(e.src) not in (None, "start")
                 and not (self.proven_wait(e) > WAIT_MARGIN * self.scale(e))]
        if not still:
            return
        K = float(len(self.T) + 1)
        u = {k: self.b.col(f"u[{k[0]}{k[1]}]", 0.0, K, exact=(Fraction(0), Fraction(K))) for k in self.T}
        for e in still:
            src, dst = self.a.source[e.src], self.key(e)
            if src == dst:
                self.b.le({X[e.eid]: 1.0}, 0.0)
                continue
            self.b.le({u[src]: 1.0, u[dst]: -1.0, X[e.eid]: K + 1.0}, K)

    def scale(self, e: ActEdge) -> float:
        """1 + the magnitudes the columns of the edge's time rows can have, summed (its source's and its own
        time, the registers its time reads): a big-M of those rows is at most a few times this."""
        cols = [self.T[self.key(e)], self.time_of(self.a.source[e.src])]
        ends = [abs(float(x)) for c in cols if isinstance(c, int) for x in (self.b.lower[c], self.b.upper[c])]
        time = self.at_start(e.time, e)
        for sym, k in time.coeffs.items():
            if sym is not NOW and sym is not TIME:
                lo, hi = self.ranges.get(sym, (-self.bound, self.bound))
                ends.append(abs(_float(k)) * max(abs(lo), abs(hi)))
        return 1.0 + sum(ends)

    def proven_wait(self, e: ActEdge) -> Fraction:
        """An exact lower bound (0 if none is found) on time - now over the edge's executions: its time is
        `now + d` with d's symbols each bounded by a conjunct of the guard over that symbol alone (TSPTW's
        `now + dist + w` with `w >= 0`: dist), or a conjunct bounds `time - now` itself (`t >= now + 1`)."""
        time = self.at_start(e.time, e)
        parts = [(self.at_start(c.lin, e), c.op) for c in conjuncts(e.guard)]
        found = [_ZERO]
        if time.coeffs.get(NOW) == 1:  # time = now + d, d without now: d's least value from single-symbol
            # bounds (a relaxation of the guard); d is time's other terms (read off, not built)
            alone: dict[object, list] = {}  # symbol -> the conjuncts a * sym + c op 0 over it alone, over `time`
            at_time = {TIME: time}
            for lin, op in parts:
                if TIME in lin.coeffs:
                    lin = substitute_values(lin, at_time)
                if len(lin.coeffs) == 1:
                    (sym, a), = lin.coeffs.items()
                    alone.setdefault(sym, []).append((a, lin.const, op))
            least = time.const
            for sym, k in time.coeffs.items():
                if sym is NOW:
                    continue
                up = k.numerator > 0  # the least d needs sym's lower end: a conjunct a * sym + c <= 0 with a < 0 gives it, -c/a
                ends = [_quotient(linear.neg(c), a) for a, c, op in alone.get(sym, ()) if op == "=" or (a.numerator < 0) == up]
                if not ends:
                    least = None
                    break
                least = linear.plus(least, linear.times(k, max(ends) if up else min(ends)))
            if least is not None:
                found.append(least)
        for lin, _ in parts:  # k (now - time) + c <= 0 with k > 0: time - now >= c / k
            if len(lin.coeffs) == 2:
                k, t = lin.coeffs.get(NOW), lin.coeffs.get(TIME)
                if k is not None and t is not None and k.numerator > 0 and not linear.plus(t, k):
                    found.append(_quotient(lin.const, k))
        return max(found)

    def objective_row(self, edges: list, X: dict[int, int]) -> np.ndarray:
        b = self.b
        kind, obj = self.objective
        self.sense = "min"
        acts = [e for e in edges if isinstance(e, ActEdge)]
        terms: dict[int, float] = {}
        if kind in ("makespan", "expr"):
            last = None
            if kind == "makespan" or self._now_weight(obj) != 0:
                last = b.col("makespan", self.start, self.bound)
                for e in acts:  # the last action's time is the largest taken; only an edge that can end the program holds it
                    if not self.can_end(e):
                        continue
                    t = self.T[self.key(e)]
                    M = b.upper[t] - self.start
                    b.if_any_le([X[e.eid]], {t: 1.0, last: -1.0}, 0.0, M)
                self.T[("end",)] = last
            if kind == "makespan":
                terms[last] = 1.0
            else:
                self.sense = "min" if obj.sense == "minimize" else "max"
                lin = objective_expression(self.aut, obj)
                for sym, coef in lin.coeffs.items():
                    if sym is NOW:
                        terms[last] = terms.get(last, 0) + (coef if b.exact else float(coef))
                        continue
                    for e in acts:
                        inc = self.a.increments[e.eid].get(sym.instance, 0)
                        if inc:
                            w = coef * inc if b.exact else float(coef) * float(inc)
                            terms[X[e.eid]] = terms.get(X[e.eid], 0) + w
        elif kind == "actions":
            terms = {X[e.eid]: float(len(e.actions)) for e in acts}
        self.terms = terms
        c = np.zeros(len(b.names))
        for col, v in terms.items():
            c[col] += float(v)
        return c

    def can_end(self, e) -> bool:
        """Can the program finish after this edge without another action?"""
        seen, stack = {e.dst}, [e.dst]
        while stack:
            n = self.aut.nodes[stack.pop()]
            if n.final:
                return True
            for f in n.eps:
                if f.dst not in seen:
                    seen.add(f.dst)
                    stack.append(f.dst)
        return False

    def _now_weight(self, obj) -> float:
        return float(objective_expression(self.aut, obj).coeffs.get(NOW, 0))


def _substituted(lin: Lin, values: dict) -> Lin:
    """substitute_values(lin, values), answering the common cases without building anything: no symbol
    of lin among the values (lin itself), and lin one of them alone (its value: an action's time `t`, a
    register's copy `r = t`)."""
    if not values or values.keys().isdisjoint(lin.coeffs):
        return lin
    if len(lin.coeffs) == 1 and not lin.const:
        (sym, c), = lin.coeffs.items()
        if c == 1:
            return values[sym]
    return substitute_values(lin, values)


def _quotient(a: Fraction, b: Fraction) -> Fraction:
    """a / b, without Fraction's generic division when b is 1 or -1 (the common coefficients)."""
    return a if b == 1 else -a if b == -1 else a / b


def _float(x: Fraction) -> float:
    """float(x), for a whole number without Fraction.__float__'s generic division (the same float: both
    round the integer once)."""
    return float(x.numerator) if x.denominator == 1 else float(x)


def _shown(e) -> str:
    return ";".join(map(str, e.actions)) if isinstance(e, ActEdge) else "eps"


def encode_arcs(aut: Automaton, objective, max_actions: int | None = None, margin: float = EPS,
                deadline: Deadline = NO_DEADLINE, pruning: bool = True, start_path=None) -> ArcModel:
    """The arc MILP of the program's executions (supports(aut, objective) must be None); `margin` 0: strict
    inequalities relaxed to <= (a relaxation: if it is infeasible, so is the program); `start_path`: the
    exact search's outcome, whose best path is the MIP start (ArcEncoder)."""
    return ArcEncoder(aut, objective, max_actions, margin, deadline, pruning=pruning, start_path=start_path).build()
