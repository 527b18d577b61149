"""The one evaluator of terms and formulas over the IR: every semantic rule written once.

In: a term or formula of `ir`, variable bindings (`Env`: ir.Var -> value) and a *state*. Out: the
term's value (an `ir.Obj`, or a `Lin` for a number), or every way the formula holds: the bindings it
makes and a *residual*, what must still hold of the unknowns (times, real-valued variables).

Two kinds of state drive it (subclasses of `Evaluator`):
  - the interpreter's (runtime/semantics.py): a situation, fluents known, numbers exact `Lin`s over
    the constraint store's unknowns; a residual is a tuple of linear constraints (a conjunction),
    and a disjunction is several answers, in the paper's search order;
  - grounding's (compiler/passes/ground.py): the object part of the state known, numeric fluents,
    `now` and registers symbols; a residual is a formula over relational-fluent literals and linear
    constraints (compiler/semantics/automaton.py).
A subclass says what a state gives (`now`, a fluent's value, a fluent atom, a fresh unknown) and
how residuals combine; the rules below (Lloyd-Topor, negation as failure under the closed world,
negation pushed to the atoms, a function outside its table making its atom false) are shared.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from itertools import product

from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin, constraint, ground_truth
from tgolc.compiler.semantics.normal import COMPLEMENT, nnf
from tgolc.compiler.semantics.tables import Undefined

Env = dict  # ir.Var -> value


class Evaluator(ABC):
    """The rules; the state and the residuals are the subclass's (the methods marked `state` and `residuals`)."""

    error_class: type[Exception]  # the error raised for a program the evaluation cannot serve
    merge_disjuncts = True  # a disjunction yields each (bindings, residual) once

    def __init__(self, model: ir.Model):
        self.model = model
        self._memo: dict[tuple[str, int], tuple[object, object]] = {}
        self._numbers: dict = {}
        self._values: dict[ir.Function, dict] = {}  # per function: its table's values as term values
        self._variables: dict[int, tuple] = {}  # id(node) -> (node, `variables`), the node kept alive
        self._last_term: tuple | None = None  # (term, bindings, state, value) of the last comparison side (`term`)

    # ----------------------------------------------------------------- state (subclass)
    @abstractmethod
    def now(self, state) -> Lin:
        """The time of the last action in the state."""

    @abstractmethod
    def fluent_value(self, fluent: ir.Fluent, key: tuple, state):
        """The value of a functional fluent's instance in the state."""

    @abstractmethod
    def fluent_atom(self, a: ir.Atom, env: Env, state) -> Iterator[tuple[Env, object]]:
        """A relational-fluent atom: every way it holds in the state."""

    @abstractmethod
    def fresh(self, var: ir.Var, site) -> object:
        """A new unknown for a real-valued variable introduced at `site` (a pi or a quantifier)."""

    def bound_value(self, val, state):
        """A variable's binding as a term value."""
        return val

    def binding(self, val):
        """How a value a match gives a variable is bound."""
        return self.as_value(val) if not isinstance(val, Lin) else val

    def guard_atom(self, atom: ir.Atom) -> bool:
        """Does a positive atom of `not some vs (body)` enumerate the quantified bindings?"""
        return True

    # ----------------------------------------------------------------- residuals (subclass)
    TRUE: object  # the residual that always holds

    @abstractmethod
    def constrained(self, c) -> object:
        """The residual of one linear constraint (not ground)."""

    @abstractmethod
    def constraints(self, cs: tuple) -> object:
        """The residual of a conjunction of linear constraints (those of a match)."""

    @abstractmethod
    def both(self, a, b) -> object:
        """The residual of a conjunction of two residuals."""

    def conjunction(self, acc, parts: list) -> object:
        """The residual of acc and the parts, in order (a subclass may build it at once)."""
        for r in parts:
            acc = self.both(acc, r)
        return acc

    def is_true(self, r) -> bool:
        return r == self.TRUE

    @abstractmethod
    def negation(self, alternatives: list, span) -> object | None:
        """The residual of `not atom` given the atom's residuals (one per way it holds), None when it is false."""

    @abstractmethod
    def every(self, cases: list[Env], f: ir.Formula, env0: Env, state) -> Iterator[tuple[Env, object]]:
        """f holds in every case (`not some`): the answers, with the bindings env0."""

    # ----------------------------------------------------------------- helpers
    def error(self, message: str, span, hint: str | None = None) -> Exception:
        return self.error_class(message, span, hint=hint)

    def memo(self, kind: str, node, compute):
        """Per-node derived forms (NNF, free variables, ...). The node is kept alive with its entry,
        so its id cannot be reused by another object."""
        key = (kind, id(node))
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = (node, compute())
        return hit[1]

    def num(self, v) -> Lin:
        """The constant term for a number (one per number: terms are immutable)."""
        lin = self._numbers.get(v)
        if lin is None:
            lin = self._numbers[v] = Lin.num(v)
        return lin

    def as_value(self, v):
        return v if isinstance(v, ir.Obj) else self.num(v)

    def table(self, f: ir.Function) -> dict:
        """A function's table with its values as term values, built once (tables are fixed once the
        model is resolved): a lookup then hashes the arguments only, not the number found."""
        values = self._values.get(f)
        if values is None:
            values = self._values[f] = {k: self.as_value(v) for k, v in f.table.items()}
        return values

    def free_vars(self, node) -> frozenset:
        return self.variables(node)[0]

    def variables(self, node) -> tuple[frozenset, list]:
        """(node's free variables, those of object sorts by name), once per node: asked for at every
        evaluation of the node, so kept in a table of their own (no key or closure made per call)."""
        hit = self._variables.get(id(node))
        if hit is None:
            free = frozenset(free_vars(node))
            hit = self._variables[id(node)] = (node, (free, _by_name(v for v in free if v.sort != ir.NUMBER)))
        return hit[1]

    def ground(self, node, env: Env) -> Iterable[Env]:
        """Env extended, in sort order, with values for the unbound object variables of `node`."""
        names = self.variables(node)[1]
        unbound = [v for v in names if v not in env] if names else None
        return self._assignments(unbound, env) if unbound else (env,)

    def ground_vars(self, variables: Iterable[ir.Var], env: Env) -> Iterable[Env]:
        """Env extended with every value of the given variables that it does not bind (object sorts;
        variables by name, each over its sort in declaration order)."""
        unbound = [v for v in variables if v not in env and v.sort != ir.NUMBER]
        return self._assignments(_by_name(unbound), env) if unbound else (env,)

    def _assignments(self, unbound: list, env: Env) -> Iterator[Env]:
        for vals in product(*(self.model.domain(v.sort) for v in unbound)):
            yield {**env, **dict(zip(unbound, vals))}

    def bind_fresh(self, vs, env: Env, site) -> Env:
        env = {k: v for k, v in env.items() if k not in vs}
        for v in vs:
            if v.role == "real":
                env[v] = self.fresh(v, site)
        return env

    # ----------------------------------------------------------------- terms
    def value(self, t: ir.Term, env: Env, state):
        kind = type(t)  # the common terms first, by their class (no pattern matching); the rules as below
        if kind is ir.VarRef:
            val = env.get(t.var)
            if type(val) is ir.Obj:  # an object is its own value
                return val
            if val is not None:
                return self.bound_value(val, state)
        elif kind is ir.Num:
            return self.num(t.value)
        elif kind is ir.Add:
            return self.value(t.left, env, state) + self.value(t.right, env, state)
        elif kind is ir.FunApp:
            val = self.table(t.function).get(tuple([self.value(a, env, state) for a in t.args]))
            if val is None:
                raise Undefined()
            return val
        elif kind is ir.Now:
            return self.now(state)
        elif kind is ir.FluentVal:  # (`loc`: no arguments, no comprehension)
            key = tuple([self.value(a, env, state) for a in t.args]) if t.args else ()
            return self.fluent_value(t.fluent, key, state)
        return self._value(t, env, state)

    def _value(self, t: ir.Term, env: Env, state):
        match t:
            case ir.Const(value=v):
                return v
            case ir.Num(value=v):
                return self.num(v)
            case ir.VarRef(var=v):
                if v not in env:
                    raise self.error(f"`{v.name}` is used before anything binds it", t.span,
                                     hint="bind it first with a relation atom earlier in the same test, or give it a sort")
                return self.bound_value(env[v], state)
            case ir.Now():
                return self.now(state)
            case ir.Ctor(name=n, args=args):
                return ir.Obj(n, tuple(self.value(a, env, state) for a in args))
            case ir.FunApp(function=f, args=args):
                val = self.table(f).get(tuple(self.value(a, env, state) for a in args))
                if val is None:
                    raise Undefined()
                return val
            case ir.FluentVal(fluent=f, args=args):
                return self.fluent_value(f, tuple(self.value(a, env, state) for a in args), state)
            case ir.Add(left=l, right=r):
                return self.value(l, env, state) + self.value(r, env, state)
            case ir.Neg(arg=a):
                return -self.value(a, env, state)
            case ir.Mul(left=l, right=r):
                a, b = self.value(l, env, state), self.value(r, env, state)
                if a.is_const:
                    return b.scale(a.const)
                if b.is_const:
                    return a.scale(b.const)
                raise self.error("non-linear product: both factors are unknown here", t.span)
            case ir.Div(left=l, right=r):
                a, b = self.value(l, env, state), self.value(r, env, state)
                if not b.is_const or b.const == 0:
                    raise self.error("division by zero or by an unknown", t.span)
                return a.scale(1 / b.const)
        raise AssertionError(t)  # pragma: no cover

    def term(self, t: ir.Term, env: Env, state):
        """A comparison's side: its value, the last one remembered (a chain `a <= x <= b` compares the
        same term x, in the same bindings and state, twice). Bindings are never changed once made,
        and the entry keeps the term, the bindings and the state alive, so identity is a sound key."""
        last = self._last_term
        if last is not None and last[0] is t and last[1] is env and last[2] is state:
            return last[3]
        val = self.value(t, env, state)
        self._last_term = (t, env, state, val)
        return val

    def match(self, t: ir.Term, val, env: Env, state) -> tuple[Env, tuple] | None:
        """Unify a term with a ground value: binds unbound variables; a number against an unknown
        gives an equality constraint. None: no match."""
        if isinstance(t, ir.VarRef) and t.var not in env:
            return {**env, t.var: self.binding(val)}, ()
        if isinstance(t, ir.Ctor):
            if not isinstance(val, ir.Obj) or val.name != t.name or len(val.args) != len(t.args):
                return None
            cs: tuple = ()
            for a, v in zip(t.args, val.args):
                m = self.match(a, v, env, state)
                if m is None:
                    return None
                env, cs = m[0], cs + m[1]
            return env, cs
        mine = self.value(t, env, state)
        if isinstance(mine, ir.Obj) or isinstance(val, ir.Obj):
            return (env, ()) if mine == val else None
        c = constraint(mine, "=", val if isinstance(val, Lin) else self.num(val))
        truth = ground_truth(c)
        if truth is None:
            return env, (c,)
        return (env, ()) if truth else None

    def match_row(self, args, row, env: Env, state) -> tuple[Env, tuple] | None:
        cs: tuple = ()
        for t, v in zip(args, row):
            m = self.match(t, v, env, state)
            if m is None:
                return None
            env, cs = m[0], cs + m[1]
        return env, cs

    # ----------------------------------------------------------------- formulas
    def holds(self, f: ir.Formula, env: Env, state) -> Iterator[tuple[Env, object]]:
        """Every way the formula holds: bindings and the residual that must hold with them."""
        return self._holds(self.memo("nnf", f, lambda: nnf(f, True)), env, state)

    def _holds(self, f: ir.Formula, env: Env, state) -> Iterator[tuple[Env, object]]:
        """f in negation normal form. The common formulas by their class first (the rules' own
        generators, without one more around them), the others as in `_holds_other`."""
        kind = type(f)
        if kind is ir.Cmp:
            return self.compare(f, f.op, f.left, f.right, env, state, undefined=False)
        if kind is ir.AndF:
            return self.conj(f.args, 0, env, state, self.TRUE)
        if kind is ir.Atom:
            return self.atom(f, env, state)
        if kind is ir.Eq:
            return self.eq(f, env, state)
        if kind is ir.NotF and isinstance(f.arg, ir.Eq):  # `i != j`
            return self.not_eq(f.arg, env, state)
        return self._holds_other(f, env, state)

    def _holds_other(self, f: ir.Formula, env: Env, state) -> Iterator[tuple[Env, object]]:
        match f:
            case ir.TrueF():
                yield env, self.TRUE
            case ir.FalseF():
                return
            case ir.NotF(arg=ir.Atom() as a):
                yield from self.not_atom(a, env, state)
            case ir.NotF(arg=ir.Exists() as q):
                yield from self.none_of(q, env, state)
            case ir.NotF(arg=ir.Cmp(op=op, left=l, right=r) as c):
                yield from self.compare(c, COMPLEMENT[op], l, r, env, state, undefined=True)
            case ir.OrF(args=args) if not self.merge_disjuncts:
                for a in args:
                    yield from self._holds(a, env, state)
            case ir.OrF(args=args):
                seen = set()
                for a in args:
                    for env2, r in self._holds(a, env, state):
                        key = (frozenset(env2.items()), r)
                        if key not in seen:
                            seen.add(key)
                            yield env2, r
            case ir.Exists(vars=vs, body=b):
                for env2, r in self._holds(b, self.bind_fresh(vs, env, f), state):
                    if all(self.model.domain(v.sort) for v in vs if v.sort != ir.NUMBER and v not in env2):
                        yield env2, r
            case _:
                raise AssertionError(f)  # pragma: no cover

    def compare(self, node, op, l, r, env: Env, state, undefined: bool):
        """l op r; `undefined` is the truth value when a function in it has no entry."""
        for env2 in self.ground(node, env):
            try:
                c = constraint(self.term(l, env2, state), op, self.term(r, env2, state))
            except Undefined:
                if undefined:
                    yield env2, self.TRUE
                continue
            truth = ground_truth(c)
            if truth is None:
                yield env2, self.constrained(c)
            elif truth:
                yield env2, self.TRUE

    def conj(self, args, i: int, env: Env, state, acc) -> Iterator[tuple[Env, object]]:
        """args[i:] in turn, depth first (each answer of a conjunct extends every answer before it):
        one generator per conjunct on a stack rather than nested ones, the residuals of an answer
        combined once at its end (`conjunction`)."""
        n = len(args)
        if i == n:
            yield env, acc
            return
        parts: list = []  # the residual of the answer each running conjunct is at
        running = [self._holds(args[i], env, state)]
        while running:
            k = len(running) - 1  # the conjunct args[i + k]
            answer = next(running[k], None)
            del parts[k:]
            if answer is None:
                running.pop()
                continue
            env2, r = answer
            parts.append(r)
            if i + k + 1 == n:
                yield env2, self.conjunction(acc, parts)
            else:
                running.append(self._holds(args[i + k + 1], env2, state))

    def atom(self, a: ir.Atom, env: Env, state) -> Iterator[tuple[Env, object]]:
        sym = a.symbol
        if isinstance(sym, ir.Fluent):
            yield from self.fluent_atom(a, env, state)
            return
        yield from self.table_atom(a, env, state, lambda: self.memo("rowset", sym, lambda: set(sym.rows)),
                                   lambda: sym.rows)

    def table_atom(self, a: ir.Atom, env: Env, state, members: Callable[[], set], rows: Callable[[], Iterable]):
        """An atom over a table of tuples: a membership test when its arguments are known, else
        every tuple it matches, in the table's order."""
        try:
            if self.free_vars(a) <= env.keys():
                key = tuple(self.value(t, env, state) for t in a.args)
                if all(isinstance(k, ir.Obj) or k.is_const for k in key):
                    key = tuple(k if isinstance(k, ir.Obj) else k.const for k in key)
                    if key in members():
                        yield env, self.TRUE
                    return
            for row in rows():
                m = self.match_row(a.args, row, env, state)
                if m is not None:
                    yield m[0], self.constraints(m[1])
        except Undefined:
            return

    def not_atom(self, a: ir.Atom, env: Env, state) -> Iterator[tuple[Env, object]]:
        free = self.free_vars(a)
        for env2 in self.ground(a, env):
            if not free <= env2.keys():
                numbers = [v for v in free if v not in env2]
                raise self.error(f"`{numbers[0].name}` must be bound before this negated atom", a.span)
            r = self.negation([r for _, r in self.atom(a, env2, state)], a.span)
            if r is not None:
                yield env2, r

    def eq(self, f: ir.Eq, env: Env, state) -> Iterator[tuple[Env, object]]:
        if self.free_vars(f) <= env.keys():  # both sides known (a precondition's `loc = i`): compared at once
            try:
                same = self.value(f.left, env, state) == self.value(f.right, env, state)
            except Undefined:
                return
            if same != f.negated:
                yield env, self.TRUE
            return
        l_free = not (self.free_vars(f.left) <= env.keys())
        r_free = not (self.free_vars(f.right) <= env.keys())
        try:
            if not f.negated and l_free != r_free:
                pattern, other = (f.left, f.right) if l_free else (f.right, f.left)
                m = self.match(pattern, self.value(other, env, state), env, state)
                if m is not None:
                    yield m[0], self.constraints(m[1])
                return
            for env2 in self.ground(f, env):
                same = self.value(f.left, env2, state) == self.value(f.right, env2, state)
                if same != f.negated:
                    yield env2, self.TRUE
        except Undefined:
            return

    def not_eq(self, e: ir.Eq, env: Env, state) -> Iterator[tuple[Env, object]]:
        """not (e), in every grounding of its object variables."""
        for env2 in self.ground(e, env):
            try:
                same = self.value(e.left, env2, state) == self.value(e.right, env2, state)
            except Undefined:
                yield env2, self.TRUE  # the atom fails, so its negation holds
                continue
            if same == e.negated:
                yield env2, self.TRUE

    def none_of(self, q: ir.Exists, env: Env, state) -> Iterator[tuple[Env, object]]:
        """not (some vs (body)): for every binding of vs that the body's enumerating atoms allow, the
        rest of the body must fail. Exact under the closed world: atoms are ground-valued."""
        real = [v for v in q.vars if v.role == "real"]
        if real:
            raise self.error(f"`{real[0].name}` is real-valued: a universal quantifier (or `not some`) over the reals "
                             "is not supported", q.span, hint="quantify over a sort or a relation's tuples")
        guard, rest, negated_rest = self.memo("none_of", q, lambda: self.split_guard(q))
        for env0 in self.ground(q, env):
            inner = self.bind_fresh(q.vars, env0, q)
            cases = []
            for env1, r in self.conj(guard, 0, inner, state, self.TRUE):
                if not self.is_true(r):
                    raise self.error("a universally quantified atom over unknown numbers is not supported", q.span)
                for env2 in self.ground(rest, env1):
                    if self.some_binding(q.vars, env2, q.span):
                        cases.append(env2)
            yield from self.every(cases, negated_rest, env0, state)

    def split_guard(self, q: ir.Exists):
        """The enumerating atoms of an existential's body, the rest, and the rest negated."""
        parts = list(q.body.args) if isinstance(q.body, ir.AndF) else [q.body]
        guard = tuple(p for p in parts if isinstance(p, ir.Atom) and self.guard_atom(p))
        rest = ir.AndF(tuple(p for p in parts if p not in guard), q.span)
        return guard, rest, nnf(rest, False)

    def some_binding(self, vs, env: Env, span) -> bool:
        """Can the quantified variables that are still unbound take a value? They occur nowhere in the
        body (every variable the body mentions is bound by its atoms or enumerated over its sort), so
        the body's truth does not depend on them: one case stands for every value, and an empty sort
        gives none (`all v: S (...)` true, `some v: S (...)` false)."""
        unbound = [v for v in vs if v not in env]
        numbers = [v for v in unbound if v.sort == ir.NUMBER]
        if numbers:
            raise self.error(
                f"`{numbers[0].name}` ranges over numbers: a universal quantifier over it needs a relation "
                "atom that binds it", span, hint="write `all x (r(x) implies ...)`")
        return all(self.model.domain(v.sort) for v in unbound)


def _by_name(variables) -> list:
    """Variables sorted by name (a stable sort: filtering before or after it gives the same order)."""
    return sorted(variables, key=lambda v: v.name)


def free_vars(node, bound=frozenset()):
    """The variables a term, formula or program mentions outside the quantifiers and pis that bind them."""
    if isinstance(node, ir.VarRef):
        if node.var not in bound:
            yield node.var
        return
    if isinstance(node, (ir.Exists, ir.Forall, ir.Pi)):
        bound = bound | set(node.vars)
    if isinstance(node, (ir.Relation, ir.Function, ir.Fluent, ir.Action, ir.Proc, ir.Var, ir.Obj)):
        return
    if isinstance(node, tuple):
        for x in node:
            yield from free_vars(x, bound)
        return
    if not hasattr(node, "__dataclass_fields__"):
        return
    for name in node.__dataclass_fields__:
        if name == "span":
            continue
        yield from free_vars(getattr(node, name), bound)


def walk(node):
    """Every IR node under `node` (symbols not entered)."""
    yield node
    if isinstance(node, (ir.Relation, ir.Function, ir.Fluent, ir.Action, ir.Proc, ir.Var, ir.Obj)):
        return
    if isinstance(node, tuple):
        for x in node:
            yield from walk(x)
        return
    if hasattr(node, "__dataclass_fields__"):
        for name in node.__dataclass_fields__:
            if name != "span":
                yield from walk(getattr(node, name))
