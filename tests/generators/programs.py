"""Random domains and GOLOG programs, drawn as surface syntax trees and printed as .gol text.

A `Domain` is drawn first (sorts and objects, static relations and a time-window table, a total
numeric function, relational fluents, a counter, a clock and an object-valued fluent, actions with
random preconditions and effects); then procedures and `main` over it. Everything is well sorted
by construction, so every case resolves; the generator also keeps to what both the interpreter and
the compiler can run:

* every loop acts: `while count < K do BODY; tick(...) endwhile` (tick counts up), `*` and
  recursive calls only around programs that perform an action on every path (`acting`), so no
  cycle is action-free and the interpreter's search is finite within a horizon;
* recursion is in tail position, or else bounded by a constant argument; `deep_cases` draws
  non-tail recursion deeper than 64 return frames with no bound but the horizon (which the compiler
  cuts the return stack by); a numeric parameter may change along a tail recursion
  (`p(T + k)`, the actions timed by T), which the compiler must keep as a register;
* strict inequalities on the counter after it is counted up (`poss count < K`), the shape in which a
  solver's tolerance once passed count = 2.9999 as `count < 3`; real-valued windows narrower than the
  MILP's margin for strict inequalities (`x > now + k and x < now + k + 1/20000`), in which the margin
  once hid the optimum behind a false `optimal`;
* function tables are total, numeric relation columns are bound by their atom before any other
  use, and `all`/negation never range over real-valued variables;
* `object_state_cases`: one action done in two object states (`A; move(o); A; ?(...)`), its effects
  reading the object-valued fluent `loc` (`score + dist(loc)`, `seen(loc)`, and in these domains also
  as a pattern argument `true after act(loc, t)`, in a `when` (`loc = o`), in a counter's new value
  `count + cost(loc)`), so that one ground action has different effects in different object states;
* `pay(d, t)`'s amount d a number grounding computes or a term over unknowns (a pi over reals, `now`,
  the fluent `spent`: issue 14, numeric arguments); sometimes `spent` has two value effects with
  complementary conditions over d or t (`spent + d when d > k`, `spent + 2 * d when d <= k`);
* `poss(a(...))` atoms in tests and conditions (not in preconditions, so that none reaches itself), of
  any action, an exogenous one too; sometimes one action is exogenous, declared and never called,
  so that its effects must never happen offline, in the compiler as in the interpreter;
* open bugs are steered around until they are fixed (each is pinned by a strict xfail test): a
  quantifier's body always mentions its variable (tests/test_differential.py); `GUARD_TIMES`
  guards action times against a bug of the backwards_chain kind (off: that one is fixed).

Shrinking goes towards the first alternative of every choice, which is always the simplest.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from fractions import Fraction

from hypothesis import strategies as st
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.printer import program_text
from tgolc.compiler.source import SourceFile, Span

SPAN = Span(SourceFile("<generated>", ""), 1, 1, 1, 2)


# ---------------------------------------------------------------------------------------------
# tiny builders for the surface tree
def num(v) -> ast.Num:
    return ast.Num(SPAN, Fraction(v))


def name(n: str) -> ast.App:
    return ast.App(SPAN, n, None)


def app(n: str, *args) -> ast.App:
    return ast.App(SPAN, n, tuple(args)) if args else name(n)


def plus(e: ast.Expr, k) -> ast.Expr:
    k = Fraction(k)
    if k == 0:
        return e
    return ast.Arith(SPAN, "+" if k > 0 else "-", e, num(abs(k)))


def compare(op: str, left: ast.Expr, right: ast.Expr) -> ast.Compare:
    return ast.Compare(SPAN, (op,), (left, right))


def conj(*fs) -> ast.Expr:
    return fs[0] if len(fs) == 1 else ast.And(SPAN, tuple(fs))


def param(n: str, sort: str | None = None) -> ast.Param:
    return ast.Param(SPAN, n, sort)


def call(n: str, *args) -> ast.Call:
    return ast.Call(SPAN, n, tuple(args))


def test(f: ast.Expr) -> ast.Test:
    return ast.Test(SPAN, f)


def seq(*ps) -> ast.Prog:
    return ps[0] if len(ps) == 1 else ast.Seq(SPAN, tuple(ps))


TRUE, FALSE = name("true"), name("false")


def pick(draw, options):
    """One of the options; shrinks towards the first. (Cheaper than a new sampled_from per draw.)"""
    options = list(options)
    return options[draw(st.integers(0, len(options) - 1))]


# ---------------------------------------------------------------------------------------------
@dataclass
class Domain:
    sorts: dict[str, list[ast.Expr]]  # object sort -> its objects as terms, in declaration order
    relations: dict[str, str]  # static unary relation -> its sort
    window: str | None  # the sort of `win(S, number, number)`, if declared
    cost: str | None  # the sort of the total table `cost(S): number`, if declared
    flags: dict[str, str | None]  # relational fluent -> its parameter's sort (None: no parameter)
    counter: bool  # `count: number`, initially 0, one more after every `tick` (and maybe changed by one other action)
    clock: bool  # `last: number`, the time of the last `mark`
    place: str | None  # the sort of `loc`, the object fluent set by `move(o, t)`
    actions: dict[str, str | None]  # action -> its object parameter's sort (None: only the time)
    decls: list = field(default_factory=list)
    exogenous: frozenset[str] = frozenset()  # actions the world performs: never in a program (never offline)
    spend: bool = False  # `pay(d: number, t)`, a numeric argument besides the time, and `spent: number` (issue 14)
    place_reads: bool = False  # effects may read `loc` (a pattern argument, a condition, a counter's value)
    complementary: bool = False  # `spent` may have two value effects with complementary conditions (numeric_cases)

    def performed(self) -> list[str]:
        """The actions a program may call, sorted."""
        return sorted(a for a in self.actions if a not in self.exogenous)


@dataclass(frozen=True)
class Scope:
    """What a formula or program may mention besides the domain's symbols."""

    objects: tuple[tuple[str, str], ...] = ()  # (variable, sort)
    numbers: tuple[str, ...] = ()  # real-valued variables and numeric parameters
    time: str | None = None  # inside a precondition: the action's own time
    depth: int = 0  # nesting depth: keeps variable names unique along every path
    now: bool = True  # `now` allowed (not in effect conditions)

    def with_object(self, var: str, sort: str) -> Scope:
        return replace(self, objects=self.objects + ((var, sort),), depth=self.depth + 1)

    def with_number(self, var: str) -> Scope:
        return replace(self, numbers=self.numbers + (var,), depth=self.depth + 1)

    def deeper(self) -> Scope:
        return replace(self, depth=self.depth + 1)


@dataclass
class Case:
    """A generated program: its declarations, text, horizon and objective (None: the file's own)."""

    decls: list
    text: str
    horizon: int
    objective: str | None
    features: frozenset[str]

    def __repr__(self) -> str:  # what hypothesis prints for a failing example
        return f"Case(horizon={self.horizon}, objective={self.objective!r}, text=\n{self.text})"

    def _repr_pretty_(self, printer, cycle) -> None:  # hypothesis' pretty printer would list every field
        printer.text(repr(self))


# ---------------------------------------------------------------------------------------------
# domains
CONSTANTS = {"A": ("a1", "a2", "a3"), "B": ("b1", "b2")}


@st.composite
def domains(draw, spend: bool = True, always_spend: bool = False, place_reads: bool = False) -> Domain:
    """`spend`: sometimes declare pay(d: number, t) (off for the concurrent programs, whose draws it
    would shift: their derandomized examples keep to issue 14's concurrency); `always_spend`: always
    (numeric_cases), and then `spent` may have two value effects with complementary conditions (not
    with `spend` alone: that draw would shift the examples of every other property). `place_reads`:
    effects may read the object fluent `loc` (on for `object_state_cases` only, for the same reason)."""
    sorts = {"A": [name(c) for c in CONSTANTS["A"][: draw(st.integers(1, 3))]]}
    decls: list = [_sort_decl("A", sorts["A"])]
    if draw(st.booleans()):
        sorts["B"] = [name(c) for c in CONSTANTS["B"][: draw(st.integers(1, 2))]]
        decls.append(_sort_decl("B", sorts["B"]))
    if draw(st.booleans()):  # a sort with a constructor: {home, at(a1), at(a2), ...}
        sorts["L"] = [name("home")] + [app("at", o) for o in sorts["A"]]
        decls.append(ast.SortDecl(SPAN, "L", (ast.SortElem(SPAN, "home", None), ast.SortElem(SPAN, "at", ("A",)))))
    sort_names = st.sampled_from(sorted(sorts))
    dom = Domain(sorts, {}, None, None, {}, False, False, None, {}, decls, place_reads=place_reads,
                 complementary=always_spend)
    for i in range(draw(st.integers(0, 2))):
        _relation(draw, dom, f"r{i}", draw(sort_names))
    if draw(st.booleans()):
        _window(draw, dom, draw(sort_names))
    if draw(st.booleans()):
        _cost(draw, dom, draw(sort_names))
    for i in range(draw(st.integers(1, 2))):
        dom.flags[f"on{i}"] = draw(st.none() | sort_names)
    dom.counter, dom.clock = draw(st.booleans()), draw(st.booleans())
    dom.place = draw(st.none() | sort_names)
    for i in range(draw(st.integers(1, 3))):
        dom.actions[f"act{i}"] = draw(st.none() | sort_names)
    if dom.counter:
        dom.actions["tick"] = None
    if dom.clock:
        dom.actions["mark"] = None
    if dom.place:
        dom.actions["move"] = dom.place
    if always_spend or (spend and draw(st.integers(0, 4)) == 0):  # pay(d, t): a numeric argument besides the time
        dom.spend = True
        dom.actions["pay"] = None
    if len(dom.actions) > 1 and draw(st.integers(0, 3)) == 0:  # one of them the world's: its effects never happen offline
        dom.exogenous = frozenset({pick(draw, sorted(a for a in dom.actions if a.startswith("act")))})
    _fluents(draw, dom)
    _actions(draw, dom)
    if draw(st.integers(0, 3)) == 0:
        start = pick(draw, [1, 2, -1, -2])
        dom.decls.append(ast.InitiallyDecl(SPAN, "start", (), num(start) if start > 0 else ast.Negate(SPAN, num(-start))))
    return dom


def _sort_decl(sort: str, objects) -> ast.SortDecl:
    return ast.SortDecl(SPAN, sort, tuple(ast.SortElem(SPAN, o.name, None) for o in objects))


def _relation(draw, dom: Domain, rel: str, sort: str) -> None:
    dom.relations[rel] = sort
    dom.decls.append(ast.RelationDecl(SPAN, rel, (sort,)))
    for o in draw(st.lists(st.sampled_from(dom.sorts[sort]), max_size=3, unique_by=str)):
        dom.decls.append(ast.Fact(SPAN, rel, (o,), None, None))


def _window(draw, dom: Domain, sort: str) -> None:
    """win(o, lo, hi): o may act at a time in [lo, hi]."""
    dom.window = sort
    dom.decls.append(ast.RelationDecl(SPAN, "win", (sort, "number", "number")))
    for o in draw(st.lists(st.sampled_from(dom.sorts[sort]), min_size=1, max_size=2, unique_by=str)):
        lo = draw(st.integers(0, 5))
        hi = lo + draw(st.integers(0, 3))
        dom.decls.append(ast.Fact(SPAN, "win", (o, num(lo), num(hi)), None, None))


def _cost(draw, dom: Domain, sort: str) -> None:
    dom.cost = sort
    dom.decls.append(ast.FunctionDecl(SPAN, "cost", (sort,), "number"))
    for o in dom.sorts[sort]:
        dom.decls.append(ast.Fact(SPAN, "cost", (o,), num(draw(st.integers(0, 3))), None))


def _fluents(draw, dom: Domain) -> None:
    for flag, sort in dom.flags.items():
        effects = tuple(_flag_effect(draw, dom, flag, sort) for _ in range(draw(st.integers(1, 2))))
        initially = pick(draw, [None, FALSE, TRUE])
        params = (param("o", sort),) if sort else ()
        dom.decls.append(ast.FluentDecl(SPAN, flag, params, None, initially, effects))
        if draw(st.integers(0, 3)) == 0:  # a top-level `initially` for one instance
            args = (pick(draw, dom.sorts[sort]),) if sort else ()
            dom.decls.append(ast.InitiallyDecl(SPAN, flag, args, None))
    if dom.counter:  # one more after every tick; sometimes another action changes it too (up or down)
        extra = []
        if draw(st.integers(0, 2)) == 0:
            action = pick(draw, sorted(a for a in dom.actions if a != "tick"))
            args = ([name("z")] if dom.actions[action] else []) + ([name("d")] if action == "pay" else [])
            value = plus(name("count"), pick(draw, [-1, 2, Fraction(1, 2)]))
            if dom.cost and dom.actions[action] == dom.cost and draw(st.booleans()):
                value = ast.Arith(SPAN, "+", name("count"), app("cost", name("z")))
            elif dom.place_reads and dom.cost and dom.place == dom.cost and draw(st.booleans()):  # reads the object fluent
                value = ast.Arith(SPAN, "+", name("count"), app("cost", name("loc")))
            extra.append(ast.Effect(SPAN, "value", value, call(action, *args, name("t")), None))
        decl = _numeric_fluent("count", plus(name("count"), 1), "tick")
        dom.decls.append(replace(decl, effects=decl.effects + tuple(extra)))
    if dom.clock:
        dom.decls.append(_numeric_fluent("last", name("t"), "mark"))
    if dom.spend:
        pattern = call("pay", name("d"), name("t"))
        effects = (ast.Effect(SPAN, "value", ast.Arith(SPAN, "+", name("spent"), name("d")), pattern, None),)
        if dom.complementary and draw(st.integers(0, 2)) == 2:  # two value effects with complementary conditions over d or t: each
            # case of the split makes one (the case where both hold is inconsistent, not two values)
            over, k = pick(draw, ["d", "t"]), num(draw(st.integers(0, 5)))
            op, other = pick(draw, [(">", "<="), (">=", "<")])
            double = ast.Arith(SPAN, "+", name("spent"), ast.Arith(SPAN, "*", num(2), name("d")))
            effects = (replace(effects[0], when=compare(op, name(over), k)),
                       ast.Effect(SPAN, "value", double, pattern, compare(other, name(over), k)))
        dom.decls.append(ast.FluentDecl(SPAN, "spent", (), "number", num(0), effects))
    if dom.place:
        first = dom.sorts[dom.place][0]
        effect = ast.Effect(SPAN, "value", name("o"), call("move", name("o"), name("t")), None)
        dom.decls.append(ast.FluentDecl(SPAN, "loc", (), dom.place, first, (effect,)))


def _numeric_fluent(fluent: str, value: ast.Expr, action: str) -> ast.FluentDecl:
    effect = ast.Effect(SPAN, "value", value, call(action, name("t")), None)
    return ast.FluentDecl(SPAN, fluent, (), "number", num(0), (effect,))


def _flag_effect(draw, dom: Domain, flag: str, sort: str | None) -> ast.Effect:
    """`true|false after act(PATTERN, t) [when r(o)]`: the pattern names the fluent's parameter
    (this instance), a constant (only for that argument) or a fresh variable (every instance)."""
    action = pick(draw, sorted(dom.actions))
    asort = dom.actions[action]
    args: list[ast.Expr] = []
    if asort is not None:
        choices = [name("z")] + dom.sorts[asort] + ([name("o")] if asort == sort else [])
        choices += [name("loc")] if dom.place_reads and dom.place == asort else []  # the instance loc names then
        args.append(pick(draw, choices))
    if action == "pay":
        args.append(name("d"))  # a fresh variable, as the time
    kind = pick(draw, ["true", "false"])
    when = None
    rels = [r for r, s in dom.relations.items() if s == sort]
    others = [f for f, s in sorted(dom.flags.items()) if s is None or s == sort]
    cond = pick(draw, ["none"] * 4 + ["relation", "cost", "time", "flag"] + (["place"] if dom.place_reads else []))  # one draw
    if cond == "relation" and sort and rels:  # a static condition
        when = app(pick(draw, rels), name("o"))
    elif cond == "cost" and sort and dom.cost == sort:
        when = compare(pick(draw, [">=", "<"]), app("cost", name("o")), num(draw(st.integers(0, 3))))
    elif cond == "time":  # over the action's time or the state (issue 14): a case split in both; pay's over its
        # numeric argument, which the compiler splits on too where it depends on unknowns
        when = compare(pick(draw, [">=", "<", "<="]), name("d" if action == "pay" else "t"), num(draw(st.integers(0, 5))))
    elif cond == "flag" and others:
        other = pick(draw, others)
        atom = app(other, name("o")) if dom.flags[other] else name(other)
        when = ast.Not(SPAN, atom) if draw(st.booleans()) else atom
    elif cond == "place" and dom.place:  # over the object fluent: decided by the object state
        here = name("o") if sort == dom.place else pick(draw, dom.sorts[dom.place])
        when = compare(pick(draw, ["=", "!="]), name("loc"), here)
    return ast.Effect(SPAN, kind, None, call(action, *args, name("t")), when)


def _actions(draw, dom: Domain) -> None:
    for action, sort in dom.actions.items():
        scope = Scope(objects=(("o", sort),) if sort else (), time="t")
        poss = draw(st.none() | formulas(dom, scope, 1)) if action not in ("tick", "mark") else None
        if dom.counter and action not in ("tick", "mark") and draw(st.integers(0, 2)) == 0:
            bound = compare("<", name("count"), num(draw(st.integers(1, 3))))  # strict, after ticks count up
            poss = bound if poss is None else conj(bound, poss)
        params = ((param("o", sort),) if sort else ()) + (param("t"),)
        if action == "pay":  # spends at most a budget: `poss spent + d <= K`
            budget = compare("<=", ast.Arith(SPAN, "+", name("spent"), name("d")), num(draw(st.integers(1, 4))))
            poss = budget if poss is None else conj(budget, poss)
            params = (param("d", "number"), param("t"))
        dom.decls.append(ast.ActionDecl(SPAN, action, params, poss, exogenous=action in dom.exogenous))


# ---------------------------------------------------------------------------------------------
# terms and formulas
def objects_of(dom: Domain, scope: Scope, sort: str) -> list[ast.Expr]:
    out = list(dom.sorts[sort]) + [name(v) for v, s in scope.objects if s == sort]
    return out + ([name("loc")] if dom.place == sort else [])


def numbers(dom: Domain, scope: Scope) -> list[ast.Expr]:
    """Numeric terms: `now`, variables, the action's time, fluents, function entries."""
    out = ([name("now")] if scope.now else []) + [name(x) for x in scope.numbers]
    out += [name(scope.time)] if scope.time else []
    out += ([name("count")] if dom.counter else []) + ([name("last")] if dom.clock else [])
    out += [name("spent")] if dom.spend else []
    if dom.cost:
        out += [app("cost", o) for o in objects_of(dom, scope, dom.cost)]
    return out


CMP = ["<=", ">=", "=", "<", ">", "!="]


@st.composite
def comparisons(draw, dom: Domain, scope: Scope) -> ast.Expr:
    terms = numbers(dom, scope)
    left = pick(draw, terms)
    right = pick(draw, [None] + terms)
    k = draw(st.integers(0, 6)) if right is None else draw(st.integers(-2, 3))
    right = num(k) if right is None else plus(right, k)
    return compare(pick(draw, CMP), left, right)


@st.composite
def atoms(draw, dom: Domain, scope: Scope) -> ast.Expr:
    kinds = ["flag", "compare"] + (["relation"] if dom.relations else []) + ["equal", "constant"]
    kinds += ["poss"] if scope.time is None and scope.now else []  # not in preconditions: no cycles
    kind = pick(draw, kinds)
    if kind == "poss":  # `poss(a(o, now + k))`: a's precondition there (an exogenous action's too)
        action = pick(draw, sorted(dom.actions))
        sort = dom.actions[action]
        args = [pick(draw, objects_of(dom, scope, sort))] if sort else []
        args += [draw(amounts(dom, scope))] if action == "pay" else []
        return ast.Poss(SPAN, call(action, *args, plus(name("now"), draw(st.integers(0, 3)))))
    if kind == "flag":
        flag = pick(draw, sorted(dom.flags))
        sort = dom.flags[flag]
        return app(flag, pick(draw, objects_of(dom, scope, sort))) if sort else name(flag)
    if kind == "compare":
        return draw(comparisons(dom, scope))
    if kind == "relation":
        rel = pick(draw, sorted(dom.relations))
        return app(rel, pick(draw, objects_of(dom, scope, dom.relations[rel])))
    if kind == "equal":
        sort = pick(draw, sorted(dom.sorts))
        terms = objects_of(dom, scope, sort)
        return compare(pick(draw, ["=", "!="]), pick(draw, terms), pick(draw, terms))
    return pick(draw, [TRUE, FALSE])


@st.composite
def formulas(draw, dom: Domain, scope: Scope, depth: int = 2) -> ast.Expr:
    if depth <= 0:
        return draw(atoms(dom, scope))
    kind = pick(draw, ["atom", "and", "or", "not", "implies", "some", "all", "iff"])
    sub = lambda s=scope: formulas(dom, s, depth - 1)
    match kind:
        case "atom":
            return draw(atoms(dom, scope))
        case "and" | "or":
            parts = tuple(draw(st.lists(sub(), min_size=2, max_size=3)))
            return ast.And(SPAN, parts) if kind == "and" else ast.Or(SPAN, parts)
        case "not":
            return ast.Not(SPAN, draw(sub()))
        case "implies":
            return ast.Implies(SPAN, draw(sub()), draw(sub()))
        case "iff":
            return ast.Iff(SPAN, draw(sub()), draw(sub()))
    sort = pick(draw, sorted(dom.sorts))
    var = f"v{scope.depth}"
    inner = scope.with_object(var, sort)
    # the body always mentions the variable (tests/test_differential.py pins the bug a vacuous one shows)
    body = draw(_mentioning(dom, inner, var, sort))
    shape = pick(draw, ["atom", "and", "implies"])
    if shape != "atom":
        body = ast.And(SPAN, (body, draw(sub(inner)))) if shape == "and" else ast.Implies(SPAN, body, draw(sub(inner)))
    return ast.Quant(SPAN, kind, (param(var, sort),), body)


@st.composite
def _mentioning(draw, dom: Domain, scope: Scope, var: str, sort: str) -> ast.Expr:
    """An atom about the object variable `var`: a fluent or relation of it, or an equality."""
    options = [("flag", f) for f, s in sorted(dom.flags.items()) if s == sort]
    options += [("relation", r) for r, s in sorted(dom.relations.items()) if s == sort] + [("equal", None)]
    kind, symbol = pick(draw, options)
    if kind != "equal":
        return app(symbol, name(var))
    other = pick(draw, objects_of(dom, scope, sort))
    return compare(pick(draw, ["=", "!="]), name(var), other)


@st.composite
def times(draw, dom: Domain, scope: Scope) -> ast.Expr:
    """An action's time: `now + k`, a constant, a variable (+ k), the clock, or a scaled `k * now + c`
    (times that grow geometrically along a run: the model's time bound must be proven for them)."""
    bases = [name("now")] + [name(x) for x in scope.numbers] + ([name("last")] if dom.clock else [])
    base = pick(draw, [bases[0], None] + bases[1:] + ["scaled"])
    if base is None:
        return num(draw(st.integers(0, 6)))
    if base == "scaled":
        base = ast.Arith(SPAN, "*", num(draw(st.integers(2, 3))), name("now"))
    return plus(base, draw(st.integers(0, 3)))


# ---------------------------------------------------------------------------------------------
# programs
@dataclass
class Procs:
    """The procedures drawn so far: name -> (parameters as (name, sort or None), acts on every path)."""

    table: dict[str, tuple[tuple[tuple[str, str | None], ...], bool]] = field(default_factory=dict)
    decls: list = field(default_factory=list)


# The compiler bug of tests/cases/found/backwards_chain.gol (fixed in 8b3e77e) let the first action of a chain
# (actions without a choice point between them) lie before now. While such a bug is open, GUARD_TIMES = True
# puts the test `?(time >= now)` before every action whose time may lie before now: the temporal rule
# `start(s) <= time(a)` implies it, so the programs mean the same, and the compiler gets the constraint explicitly.
GUARD_TIMES = False


def timed(action: ast.Call) -> ast.Prog:
    time = action.args[-1]
    if not GUARD_TIMES or _not_before_now(time):
        return action
    return seq(test(compare(">=", time, name("now"))), action)


def _not_before_now(time: ast.Expr) -> bool:
    return (isinstance(time, ast.App) and time.name == "now") or (
        isinstance(time, ast.Arith) and time.op == "+" and _not_before_now(time.left))


@st.composite
def actions(draw, dom: Domain, scope: Scope) -> ast.Prog:
    action = pick(draw, dom.performed())
    sort = dom.actions[action]
    args = [pick(draw, objects_of(dom, scope, sort))] if sort else []
    args += [draw(amounts(dom, scope))] if action == "pay" else []
    return timed(call(action, *args, draw(times(dom, scope))))


@st.composite
def amounts(draw, dom: Domain, scope: Scope) -> ast.Expr:
    """pay's amount: a number grounding computes (a constant, a cost, twice a cost), which the compiler
    substitutes, or a term over unknowns (a real-valued pi variable or a numeric parameter, `now`, the
    fluent `spent`), which the MILP carries as a term over its columns (compiler/passes/numargs.py)."""
    choices: list[ast.Expr] = [num(1), num(2), num(Fraction(1, 2))]
    if dom.cost:
        costs = [app("cost", o) for o in objects_of(dom, scope, dom.cost)]
        choices += costs + [ast.Arith(SPAN, "*", num(2), c) for c in costs]
    unknown = [name(x) for x in scope.numbers] + ([name("now")] if scope.now else []) + [name("spent")]
    choices += unknown + [plus(u, 1) for u in unknown[:1]]
    return pick(draw, choices)


@st.composite
def tests(draw, dom: Domain, scope: Scope) -> ast.Test:
    return test(draw(formulas(dom, scope, draw(st.integers(0, 2)))))


PROGRAM_KINDS = ["action", "seq", "choice", "test", "if", "pi-sort", "pi-relation", "pi-real", "pi-window",
                 "while", "star", "call", "nil"]
NOT_ACTING = {"test", "nil", "while", "star"}


@st.composite
def programs(draw, dom: Domain, procs: Procs, scope: Scope, depth: int, acting: bool) -> ast.Prog:
    """A program of nesting depth at most `depth`; with `acting`, one that performs at least one
    action on every path (the body of a loop or a recursion)."""
    kinds = ["action"] if depth <= 0 else [k for k in PROGRAM_KINDS if _available(k, dom, procs, acting)]
    if depth <= 0 and not acting:
        kinds += ["test", "nil"]
    kind = pick(draw, kinds)
    return draw(_BUILD[kind](dom, procs, scope, depth - 1, acting))


def _available(kind: str, dom: Domain, procs: Procs, acting: bool) -> bool:
    if acting and kind in NOT_ACTING:
        return False
    if kind == "pi-relation":
        return bool(dom.relations)
    if kind == "pi-window":
        return dom.window is not None and any(dom.actions[a] in (None, dom.window) for a in dom.performed())
    if kind == "while":
        return dom.counter
    if kind == "call":
        return any(a or not acting for _, a in procs.table.values())
    return True


@st.composite
def _action_prog(draw, dom, procs, scope, depth, acting):
    return draw(actions(dom, scope))


@st.composite
def _seq(draw, dom, procs, scope, depth, acting):
    n = draw(st.integers(2, 3))
    actor = draw(st.integers(0, n - 1)) if acting else -1
    return seq(*(draw(programs(dom, procs, scope, depth, i == actor)) for i in range(n)))


@st.composite
def _choice(draw, dom, procs, scope, depth, acting):
    n = draw(st.integers(2, 3))
    return ast.Choice(SPAN, tuple(draw(programs(dom, procs, scope, depth, acting)) for _ in range(n)))


@st.composite
def _test_prog(draw, dom, procs, scope, depth, acting):
    return draw(tests(dom, scope))


@st.composite
def _if(draw, dom, procs, scope, depth, acting):
    cond = draw(formulas(dom, scope, 1))
    then = draw(programs(dom, procs, scope, depth, acting))
    orelse = draw(programs(dom, procs, scope, depth, acting)) if acting or draw(st.booleans()) else None
    return ast.If(SPAN, cond, then, orelse)


@st.composite
def _pi_sort(draw, dom, procs, scope, depth, acting):
    sort = pick(draw, sorted(dom.sorts))
    var = f"o{scope.depth}"
    body = draw(programs(dom, procs, scope.with_object(var, sort), depth, acting))
    return ast.Pi(SPAN, (param(var, sort),), body)


@st.composite
def _pi_relation(draw, dom, procs, scope, depth, acting):
    """`pi o { ?(r(o) ...); ... }`: an untyped variable bound by a relation's rows."""
    rel = pick(draw, sorted(dom.relations))
    var = f"o{scope.depth}"
    inner = scope.with_object(var, dom.relations[rel])
    guard = app(rel, name(var))
    if draw(st.booleans()):
        guard = conj(guard, draw(formulas(dom, inner, 0)))
    body = draw(programs(dom, procs, inner, depth, acting))
    return ast.Pi(SPAN, (param(var),), seq(test(guard), body))


CLOSE = Fraction(1, 20000)  # below the MILP's margin EPS = 1e-4: a strict bound this close must not be lost


@st.composite
def _pi_real(draw, dom, procs, scope, depth, acting):
    """`pi x { ?(x >= now + k ...); ... }`: a real-valued unknown under linear constraints."""
    var = f"x{scope.depth}"
    inner = scope.with_number(var)
    low = draw(st.integers(0, 2))
    bounds = [compare(pick(draw, [">=", ">"]), name(var), plus(name("now"), low))]
    if draw(st.booleans()):
        bounds.append(compare("<=", name(var), plus(name("now"), draw(st.integers(0, 4)))))
    elif draw(st.booleans()):  # a window narrower than the MILP's margin for strict inequalities (encode.EPS)
        bounds.append(compare(pick(draw, ["<", "<="]), name(var), plus(name("now"), low + CLOSE)))
    if draw(st.booleans()):
        bounds.append(draw(comparisons(dom, inner)))
    body = draw(programs(dom, procs, inner, depth, acting))
    return ast.Pi(SPAN, (param(var),), seq(test(conj(*bounds)), body))


@st.composite
def _pi_window(draw, dom, procs, scope, depth, acting):
    """`pi o, lo, hi { ?(win(o, lo, hi)); pi x { ?(lo <= x <= hi); act(o, x) } ... }`: a time window
    from a relation's number columns."""
    d = scope.depth
    o, lo, hi, x = f"o{d}", f"lo{d}", f"hi{d}", f"x{d}"
    inner = scope.with_object(o, dom.window).with_number(lo).with_number(hi)
    window = ast.Compare(SPAN, ("<=", "<="), (name(lo), name(x), name(hi)))
    acts = [a for a in dom.performed() if dom.actions[a] in (None, dom.window)]
    act = pick(draw, acts)
    amount = [draw(amounts(dom, inner))] if act == "pay" else []
    step = timed(call(act, *([name(o)] if dom.actions[act] else []), *amount, name(x)))
    in_window = ast.Pi(SPAN, (param(x),), seq(test(window), step))
    rest = draw(programs(dom, procs, inner, depth, False)) if draw(st.booleans()) else None
    body = seq(test(app("win", name(o), name(lo), name(hi))), in_window, *([rest] if rest else []))
    return ast.Pi(SPAN, (param(o), param(lo), param(hi)), body)


@st.composite
def _while(draw, dom, procs, scope, depth, acting):
    """`while count < K [and φ] do BODY; tick(...) endwhile`: every iteration counts one up."""
    cond = compare("<", name("count"), num(draw(st.integers(0, 3))))
    if draw(st.integers(0, 2)) == 0:
        cond = conj(cond, draw(formulas(dom, scope, 0)))
    body = draw(programs(dom, procs, scope, depth, False))
    tick = timed(call("tick", draw(times(dom, scope))))
    return ast.While(SPAN, cond, seq(body, tick) if draw(st.booleans()) else seq(tick, body))


@st.composite
def _star(draw, dom, procs, scope, depth, acting):
    return ast.Star(SPAN, draw(programs(dom, procs, scope, depth, True)))


@st.composite
def _call(draw, dom, procs, scope, depth, acting):
    name_ = pick(draw, sorted(p for p, (_, a) in procs.table.items() if a or not acting))
    return call(name_, *(draw(_argument(dom, scope, s)) for _, s in procs.table[name_][0]))


CONSTANT = "#"  # the "sort" of a numeric parameter that is always passed a constant (a bounded recursion depth)


@st.composite
def _argument(draw, dom, scope, sort):
    if sort == CONSTANT:
        return num(draw(st.integers(0, 3)))
    if sort is not None:
        return pick(draw, objects_of(dom, scope, sort))
    return pick(draw, [num(draw(st.integers(0, 3)))] + [plus(name("now"), draw(st.integers(0, 2)))]
                                + [name(x) for x in scope.numbers])


def _nil(dom, procs, scope, depth, acting):
    return st.just(ast.Nil(SPAN))


_BUILD = {"action": _action_prog, "seq": _seq, "choice": _choice, "test": _test_prog, "if": _if,
          "pi-sort": _pi_sort, "pi-relation": _pi_relation, "pi-real": _pi_real, "pi-window": _pi_window,
          "while": _while, "star": _star, "call": _call, "nil": _nil}


# ---------------------------------------------------------------------------------------------
# procedures: plain ones, tail recursion of five shapes, and bounded non-tail recursion
RECURSION = ["none", "countdown", "counter", "optional", "mutual", "nested", "stride"]


@st.composite
def procedures(draw, dom: Domain) -> Procs:
    procs = Procs()
    for i in range(draw(st.integers(0, 2))):
        shape = pick(draw, [s for s in RECURSION if s != "counter" or dom.counter])
        _PROC[shape](draw, dom, procs, f"p{i}")
    return procs


def _add_proc(procs: Procs, proc: str, params, body: ast.Prog, acting: bool) -> None:
    procs.table[proc] = (tuple(params), acting)
    ast_params = tuple(param(n, s if s != CONSTANT else None) for n, s in params)
    procs.decls.append(ast.ProcDecl(SPAN, proc, ast_params, body))


def _scope_of(params) -> Scope:
    scope = Scope()
    for n, s in params:
        scope = scope.with_object(n, s) if s not in (None, CONSTANT) else scope.with_number(n)
    return scope


def _plain_proc(draw, dom, procs, proc):
    params = tuple(draw(st.lists(st.sampled_from([("u", "A"), ("n", None)]), max_size=2, unique=True)))
    acting = draw(st.booleans())
    body = draw(programs(dom, procs, _scope_of(params), draw(st.integers(1, 2)), acting))
    _add_proc(procs, proc, params, body, acting)


def _countdown_proc(draw, dom, procs, proc):
    """`proc p(n) if n > 0 then ACT; p(n - 1) else BASE endif endproc`."""
    params = (("n", None),)
    step = draw(programs(dom, procs, _scope_of(params), 1, True))  # drawn before `proc` exists: no inner call
    base = draw(programs(dom, procs, _scope_of(params), 1, False))
    recur = call(proc, plus(name("n"), -1))
    body = ast.If(SPAN, compare(">", name("n"), num(0)), seq(step, recur), base)
    _add_proc(procs, proc, params, body, False)


def _counter_proc(draw, dom, procs, proc):
    """`proc p {?(count < K); BODY; tick(...); p} | ?(count >= K) endproc`."""
    k = draw(st.integers(0, 3))
    body = draw(programs(dom, procs, Scope(), 1, False))
    again = seq(test(compare("<", name("count"), num(k))), body, call("tick", plus(name("now"), 1)), call(proc))
    _add_proc(procs, proc, (), ast.Choice(SPAN, (again, test(compare(">=", name("count"), num(k))))), False)


def _optional_proc(draw, dom, procs, proc):
    """`proc p nil | ACT; p endproc`: like `ACT*`, by tail recursion."""
    step = draw(programs(dom, procs, Scope(), 1, True))
    _add_proc(procs, proc, (), ast.Choice(SPAN, (ast.Nil(SPAN), seq(step, call(proc)))), False)


def _mutual_proc(draw, dom, procs, proc):
    """`proc pA ACT; {nil | pB} endproc  proc pB ACT; pA endproc`: mutual tail recursion."""
    other = proc + "b"
    first = draw(programs(dom, procs, Scope(), 1, True))
    second = draw(programs(dom, procs, Scope(), 1, True))
    _add_proc(procs, proc, (), seq(first, ast.Choice(SPAN, (ast.Nil(SPAN), call(other)))), True)
    _add_proc(procs, other, (), seq(second, call(proc)), True)


def _nested_proc(draw, dom, procs, proc):
    """`proc p(n) if n > 0 then ACT; p(n - 1); AFTER else BASE endif endproc`, always called with a
    constant: recursion that is not in tail position, with a return stack at most n deep."""
    params = (("n", CONSTANT),)
    step = draw(programs(dom, procs, _scope_of(params), 1, True))
    after = draw(programs(dom, procs, _scope_of(params), 1, False))
    base = draw(programs(dom, procs, _scope_of(params), 1, False))
    body = ast.If(SPAN, compare(">", name("n"), num(0)), seq(step, call(proc, plus(name("n"), -1)), after), base)
    _add_proc(procs, proc, params, body, False)


def _stride_proc(draw, dom, procs, proc):
    """`proc p(T) ACT; {BASE | p(T + k)} endproc`: a numeric parameter that changes along a tail
    recursion (T, T + k, T + 2k, ... when called with a constant), which the actions may be timed by."""
    params = (("T", None),)
    step = draw(programs(dom, procs, _scope_of(params), 1, True))
    base = draw(programs(dom, procs, _scope_of(params), 1, False))
    again = call(proc, plus(name("T"), draw(st.integers(1, 4))))
    _add_proc(procs, proc, params, seq(step, ast.Choice(SPAN, (base, again))), True)


_PROC = {"none": _plain_proc, "countdown": _countdown_proc, "counter": _counter_proc,
         "optional": _optional_proc, "mutual": _mutual_proc, "nested": _nested_proc, "stride": _stride_proc}


# ---------------------------------------------------------------------------------------------
@st.composite
def mains(draw, dom: Domain, procs: Procs, depth: int) -> ast.Prog:
    """One to three statements, and a call of a procedure if there is one."""
    parts = [draw(programs(dom, procs, Scope(), draw(st.integers(1, depth)), False))
             for _ in range(draw(st.integers(1, 3)))]
    if procs.table and draw(st.integers(0, 3)) > 0:
        parts.insert(draw(st.integers(0, len(parts))), draw(_call(dom, procs, Scope(), 0, False)))
    return seq(*parts)


OBJECTIVES = ["makespan", "actions", "none", "minimize count", "maximize count", "minimize last",
              "maximize count - now", "minimize last + count"]


@st.composite
def cases(draw, max_horizon: int = 4, depth: int = 3) -> Case:
    dom = draw(domains())
    procs = draw(procedures(dom))
    body = draw(mains(dom, procs, depth))
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, body)]
    objective = pick(draw, [o for o in OBJECTIVES if _objective_ok(o, dom)])
    objective = declared(decls, objective)
    text = program_text(decls)
    return Case(decls, text, draw(st.integers(1, max_horizon)), objective, features(decls))


@st.composite
def numeric_cases(draw, max_horizon: int = 3, depth: int = 2) -> Case:
    """Programs with a numeric argument over unknowns (issue 14): `pi x0 [?(x0 >= k ...); pay(AMOUNT, now +
    j); ...]` before or after drawn statements, AMOUNT the pi variable, `x0 + 1`, `x0 - now`, `now` or the
    fluent `spent` (pay's precondition `spent + d <= K` and its effect `spent = spent + d` read it), and
    an objective that may weigh `spent`."""
    dom = draw(domains(always_spend=True))
    procs = draw(procedures(dom))
    scope = Scope().with_number("x0")
    bounds = [compare(pick(draw, [">=", ">"]), name("x0"), num(draw(st.integers(0, 2))))]
    if draw(st.booleans()):
        bounds.append(compare("<=", name("x0"), plus(name("now"), draw(st.integers(0, 4)))))
    amount = pick(draw, [name("x0"), plus(name("x0"), 1), ast.Arith(SPAN, "-", name("x0"), name("now")),
                         name("now"), name("spent")])
    pay = call("pay", amount, plus(name("now"), draw(st.integers(0, 2))))
    body = [test(conj(*bounds)), pay]
    if draw(st.booleans()):
        body.append(draw(programs(dom, procs, scope, 1, False)))
    parts = [ast.Pi(SPAN, (param("x0"),), seq(*body))]
    if draw(st.booleans()):
        parts.insert(draw(st.integers(0, 1)), draw(programs(dom, procs, Scope(), draw(st.integers(1, depth)), False)))
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, seq(*parts))]
    objective = pick(draw, ["makespan", "minimize spent", "maximize spent", "actions"]
                     + [o for o in OBJECTIVES[3:] if _objective_ok(o, dom)])
    objective = declared(decls, objective)
    return Case(decls, program_text(decls), draw(st.integers(1, max_horizon)), objective, features(decls))


@st.composite
def deepening_cases(draw, depth: int = 2) -> Case:
    """Programs for iterative deepening: `{ SLOW | FIRST; LOOP*; LAST }`, an unbounded loop beside a
    branch of one action at a late time, so that the best execution is often longer than the first
    horizon that has one (tests/cases/found/deepening_loop.gol). `horizon` is the most actions the
    oracle looks at beyond the compiler's."""
    dom = draw(domains())
    procs = draw(procedures(dom))
    slow = draw(actions(dom, Scope()))
    slow = call(slow.name, *slow.args[:-1], num(draw(st.integers(4, 9)))) if isinstance(slow, ast.Call) else slow
    loop = ast.Star(SPAN, draw(programs(dom, procs, Scope(), depth, True)))
    if procs.table and draw(st.booleans()):
        loop = seq(loop, draw(_call(dom, procs, Scope(), 0, False)))
    fast = seq(draw(actions(dom, Scope())), loop, draw(actions(dom, Scope())))
    body = ast.Choice(SPAN, (slow, fast) if draw(st.booleans()) else (fast, slow))
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, body)]
    objective = pick(draw, ["makespan"] + [o for o in OBJECTIVES[1:] if _objective_ok(o, dom)])
    objective = declared(decls, objective)
    return Case(decls, program_text(decls), 2, objective, features(decls) | {"deepening"})


@st.composite
def object_state_cases(draw, max_horizon: int = 5) -> Case:
    """`A; move(o, now + k); A; REST`: one ground action A done in two object states, with effects that
    read the object fluent `loc`: `= score + dist(loc) after A(..., t)` and, when A takes an object of
    loc's sort, `true after A(loc, t)` on `seen`, so that A's effects differ between its edges
    (tests/cases/programs/object_state_effects.gol: grounding once gave every edge of A the effects of
    the first state it met). A test on what they made follows; the objective is often the score."""
    dom = draw(domains(place_reads=True).filter(lambda d: d.place is not None and len(d.sorts[d.place]) > 1
                                and any(a not in ("move", "pay") for a in d.performed())))
    place = dom.place
    act = pick(draw, [a for a in dom.performed() if a not in ("move", "pay")])
    sort = dom.actions[act]
    dom.decls.append(ast.FunctionDecl(SPAN, "dist", (place,), "number"))
    for o in dom.sorts[place]:
        dom.decls.append(ast.Fact(SPAN, "dist", (o,), num(draw(st.integers(0, 3))), None))
    pattern = ([name("z")] if sort else []) + [name("t")]
    score = ast.Effect(SPAN, "value", ast.Arith(SPAN, "+", name("score"), app("dist", name("loc"))), call(act, *pattern), None)
    dom.decls.append(ast.FluentDecl(SPAN, "score", (), "number", num(0), (score,)))
    about = [compare(pick(draw, [">=", "<="]), name("score"), num(draw(st.integers(0, 6))))]
    if sort == place:
        seen = ast.Effect(SPAN, "true", None, call(act, name("loc"), name("t")), None)
        dom.decls.append(ast.FluentDecl(SPAN, "seen", (param("o", place),), None, None, (seen,)))
        atom = app("seen", pick(draw, dom.sorts[place]))
        about.append(ast.Not(SPAN, atom) if draw(st.booleans()) else atom)
    procs = draw(procedures(dom))
    again = call(act, *([pick(draw, dom.sorts[sort])] if sort else []), plus(name("now"), draw(st.integers(0, 2))))
    elsewhere = call("move", pick(draw, dom.sorts[place][1:]), plus(name("now"), draw(st.integers(0, 2))))
    parts = [again, elsewhere, again]
    if draw(st.booleans()):
        parts.append(draw(programs(dom, procs, Scope(), 1, False)))
    parts.append(test(pick(draw, about)))  # a test on what the effects made
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, seq(*parts))]
    objective = pick(draw, ["maximize score", "minimize score"] + [o for o in OBJECTIVES if _objective_ok(o, dom)])
    objective = declared(decls, objective)
    return Case(decls, program_text(decls), draw(st.integers(3, max_horizon)), objective, features(decls))


DEEP_LEVELS = (65, 72)  # the return frames of deep_cases: more than the 64 the compiler grounds whatever the horizon


@st.composite
def deep_cases(draw) -> Case:
    """Non-tail recursion deeper than 64 return frames, bounded only by the horizon:
    `proc p(n) ?(n = 0) | { BEFORE; p(n - 1); AFTER } endproc` (one action each, or nil for one of them)
    and `main { FIRST; p(N) }`, N in DEEP_LEVELS. The test may be passed over below 0, so the stack has
    no bound of its own; the horizon, 2N + 1 actions (+ 0..2), holds an execution of N levels. The
    interpreter's search is linear in it (one way on per level); preconditions may stop it anywhere
    (the case's own action `lift`, drawn half the time, has none, so that many stacks can end)."""
    dom = draw(domains())
    levels = draw(st.integers(*DEEP_LEVELS))
    dom.decls.append(ast.ActionDecl(SPAN, "lift", (param("t"),), None))  # always possible: a stack that can end

    def level_action() -> ast.Prog:  # the domain's (whose preconditions may stop the recursion) or `lift`
        if draw(st.booleans()):
            return call("lift", plus(name("now"), draw(st.integers(0, 2))))
        return draw(actions(dom, Scope()))

    before, after = level_action(), level_action()
    one = draw(st.sampled_from(["both", "before", "after"]))
    before = before if one != "after" else ast.Nil(SPAN)
    after = after if one != "before" else ast.Nil(SPAN)
    again = seq(before, call("p", plus(name("n"), -1)), after)
    body = ast.Choice(SPAN, (test(compare("=", name("n"), num(0))), again))
    procs = Procs()
    _add_proc(procs, "p", (("n", CONSTANT),), body, False)
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, seq(draw(actions(dom, Scope())), call("p", num(levels))))]
    horizon = (2 if one == "both" else 1) * levels + 1 + draw(st.integers(0, 2))
    return Case(decls, program_text(decls), horizon, "makespan", features(decls) | {"deep-stack"})


def declared(decls: list, objective: str) -> str | None:
    """`minimize E` / `maximize E` go into the program as its objective declaration (appended to
    `decls`; the Case's objective is then None, the file's own); others (`makespan`, ...) stay options."""
    if not objective.startswith(("minimize", "maximize")):
        return objective
    sense, *expr = objective.split()
    value = name(expr[0]) if len(expr) == 1 else ast.Arith(SPAN, expr[1], name(expr[0]), name(expr[2]))
    decls.append(ast.ObjectiveDecl(SPAN, sense, value))
    return None


def _objective_ok(objective: str, dom: Domain) -> bool:
    return ("count" not in objective or dom.counter) and ("last" not in objective or dom.clock)


# ---------------------------------------------------------------------------------------------
def features(decls) -> frozenset[str]:
    """The constructs a program exercises (for coverage statistics)."""
    seen: set[str] = set()
    for node in _walk(tuple(decls)):
        seen.add(type(node).__name__)
        if isinstance(node, ast.Pi):
            seen.add("pi-typed" if node.params[0].sort else "pi-untyped")
        if isinstance(node, ast.Quant):
            seen.add(f"quant-{node.kind}")
        if isinstance(node, ast.App) and node.name == "now":
            seen.add("now")
        if isinstance(node, ast.Compare) and len(node.ops) > 1:
            seen.add("window")
        if isinstance(node, ast.Effect) and node.when is not None:
            seen.add("when")
        if isinstance(node, ast.ActionDecl) and node.exogenous:
            seen.add("exogenous")
    procs = {d.name: d for d in decls if isinstance(d, ast.ProcDecl)}
    if any(_calls(d.body) & {p, p + "b"} for p, d in procs.items()):
        seen.add("recursion")
    return frozenset(seen)


def _calls(p) -> set[str]:
    return {n.name for n in _walk(p) if isinstance(n, ast.Call)}


def _walk(node):
    yield node
    if isinstance(node, tuple):
        for x in node:
            yield from _walk(x)
    elif isinstance(node, ast.Node):
        for f in node.__dataclass_fields__:
            if f != "span":
                yield from _walk(getattr(node, f))


# ---------------------------------------------------------------------------------------------
CONCURRENCY = ["||", ">>", "interrupts", "||*"]


@st.composite
def concurrent_cases(draw, max_horizon: int = 4, depth: int = 2) -> Case:
    """Programs with ConGolog's concurrency (issue 14): `main` runs two or three small programs
    under `||` or `>>`, a `prioritized_interrupts` of one or two interrupts (a condition, then a
    body that acts), or `p ||*` (p acting), before or after other statements."""
    dom = draw(domains(spend=False))
    procs = draw(procedures(dom))
    kind = pick(draw, CONCURRENCY)
    if kind in ("||", ">>"):
        items = tuple(draw(programs(dom, procs, Scope(), draw(st.integers(0, depth)), False))
                      for _ in range(draw(st.integers(2, 3))))
        conc = (ast.Conc if kind == "||" else ast.PConc)(SPAN, items)
    elif kind == "interrupts":
        conc = ast.Interrupts(SPAN, tuple(
            ast.Interrupt(SPAN, (), draw(formulas(dom, Scope(), 1)), draw(programs(dom, procs, Scope(), 1, True)))
            for _ in range(draw(st.integers(1, 2)))))
    else:
        conc = ast.ConcStar(SPAN, draw(programs(dom, procs, Scope(), 1, True)))
    parts = [conc]
    if draw(st.booleans()):
        parts.insert(draw(st.integers(0, 1)), draw(programs(dom, procs, Scope(), 1, False)))
    decls = dom.decls + procs.decls + [ast.MainDecl(SPAN, seq(*parts))]
    objective = pick(draw, [o for o in OBJECTIVES if _objective_ok(o, dom)])
    objective = declared(decls, objective)
    return Case(decls, program_text(decls), draw(st.integers(1, max_horizon)), objective, features(decls))
