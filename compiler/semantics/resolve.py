"""Surface AST to IR: bind every name, check arities and sorts, infer the sorts of untyped
variables, keep arithmetic linear, and compute the situation-independent tables.

In: the declarations of a file and its includes. Out: an `ir.Model`. Every error is a
`ResolveError` with the span of the offending construct.
"""
from __future__ import annotations

import difflib
from fractions import Fraction
from itertools import product

from tgolc.compiler.errors import ResolveError, TgolcError
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.keywords import KEYWORDS
from tgolc.compiler.semantics import ir, tables
from tgolc.compiler.semantics.instantiate import instantiate
from tgolc.compiler.source import Span

NUMBER = ir.NUMBER
# a bare name in a fact, `initially` or effect pattern this close to an object's name (difflib's ratio)
# is taken for a misspelling of it, not for a variable over the whole sort (docs/language.md, section 3.3)
MISSPELT = 0.75
_TIME_SORTS = (None, "time")
_NUMERIC_SORTS = ("number", "real", "time")


def resolve(decls: tuple[ast.Decl, ...], path: str) -> ir.Model:
    return _Resolver(path).run(decls)


class _Scope:
    def __init__(self, vars: dict[str, ir.Var] | None = None, parent: _Scope | None = None):
        self.vars = dict(vars or {})
        self.parent = parent

    def lookup(self, name: str) -> ir.Var | None:
        scope: _Scope | None = self
        while scope is not None:
            if name in scope.vars:
                return scope.vars[name]
            scope = scope.parent
        return None

    def child(self, vars: dict[str, ir.Var]) -> _Scope:
        return _Scope(vars, self)

    def names(self) -> set[str]:
        return set(self.vars) | (self.parent.names() if self.parent else set())


class _Resolver:
    def __init__(self, path: str):
        self.path = path
        self.sorts: dict[str, ir.Sort] = {}
        self.objects: dict[ir.Obj, str] = {}
        self.constants: dict[str, ir.Obj] = {}
        self.ctors: dict[str, tuple[tuple[str, ...], str]] = {}
        self.relations: dict[str, ir.Relation] = {}
        self.row_keys: dict[ir.Relation, set[tuple]] = {}  # each relation's rows as a set (see add_row)
        self.functions: dict[str, ir.Function] = {}
        self.fluents: dict[str, ir.Fluent] = {}
        self.actions: dict[str, ir.Action] = {}
        self.procs: dict[str, ir.Proc] = {}
        self.poss_decls: dict[str, ast.ActionDecl] = {}  # preconditions not resolved yet (see `precondition`)
        self.poss_resolving: list[str] = []  # the preconditions being resolved, outermost first
        self.declared_at: dict[str, object] = {}
        self.start = Fraction(0)
        self.start_decl: ast.InitiallyDecl | None = None
        self.uses_table: dict[int, tuple] = {}  # id(binder body) -> (body, {name: uses}), see index_uses
        self.constants_known: dict[int, tuple[ir.Term, bool]] = {}  # id(term) -> (term, constant?), see constant

    # ------------------------------------------------------------------ driver
    def run(self, decls: tuple[ast.Decl, ...]) -> ir.Model:
        groups: dict[type, list] = {}  # the declarations of each class, in order: one pass, not one per kind
        for d in decls:
            groups.setdefault(type(d), []).append(d)
        by_kind = lambda kind: list(groups.get(kind, ()))  # (no declaration class derives from another: ast.py)
        for d in by_kind(ast.SortDecl):
            self.sort_decl(d)
        for d in by_kind(ast.RelationDecl):
            self.relation_decl(d)
        for d in by_kind(ast.FunctionDecl):
            self.function_decl(d)
        for d in by_kind(ast.FluentDecl):
            self.fluent_decl(d)
        for d in by_kind(ast.ActionDecl):
            self.action_decl(d)
        for d in by_kind(ast.ProcDecl):
            self.declare(d.name, d)
            self.procs[d.name] = ir.Proc(d.name, self.proc_params(d), None, d.span)
        self.facts(by_kind(ast.Fact))
        for d in by_kind(ast.FluentDecl):
            self.fluent_body(d)
        for d in by_kind(ast.InitiallyDecl):
            self.initially(d)
        for d in by_kind(ast.FluentDecl):
            self.check_initial(d)
        self.poss_decls = {d.name: d for d in by_kind(ast.ActionDecl)}
        for d in by_kind(ast.ActionDecl):
            self.precondition(self.actions[d.name])
        for d in by_kind(ast.ProcDecl):
            proc = self.procs[d.name]
            proc.body = self.prog(d.body, _Scope({v.name: v for v in proc.params}))
        mains = by_kind(ast.MainDecl)
        if not mains:
            raise ResolveError("the program has no main program", self.file_start(decls),
                               hint=f"add `main {{ ... }}` to {self.path}")
        if len(mains) > 1:
            raise ResolveError("a second main program", mains[1].span, notes=[f"the first is at {mains[0].span.location}"])
        main = self.prog(mains[0].body, _Scope())
        objectives = by_kind(ast.ObjectiveDecl)
        if len(objectives) > 1:
            raise ResolveError("a second objective", objectives[1].span,
                               notes=[f"the first is at {objectives[0].span.location}"])
        objective = self.objective(objectives[0]) if objectives else None
        return ir.Model(self.path, self.sorts, self.objects, self.relations, self.functions, self.fluents,
                        self.actions, self.procs, main, self.start, objective)

    def file_start(self, decls):
        """A span at the start of the root file, for errors about the program as a whole."""
        from tgolc.compiler.frontend.parser import read_source
        for d in decls:
            if d.span.file.path == self.path:
                return d.span.file.beginning()
        try:
            return read_source(self.path).beginning()
        except TgolcError:
            return None

    def objective(self, d: ast.ObjectiveDecl) -> ir.Objective:
        term, sort = self.term(d.expr, _Scope())
        if sort != NUMBER:
            raise ResolveError(f"an objective must be a number, not a {sort}", d.expr.span)
        return ir.Objective(d.sense, term, d.span)

    # ------------------------------------------------------------------ declarations
    def declare(self, name: str, decl) -> None:
        if name in KEYWORDS:
            raise ResolveError(f"`{name}` is a keyword and cannot be declared", decl.span, hint="choose another name")
        if name in self.declared_at:
            first = self.declared_at[name]
            raise ResolveError(f"`{name}` is declared twice", decl.span,
                               notes=[f"first declared at {first.span.location}"],
                               hint="every sort, object, constructor, relation, function, fluent, action and procedure needs its own name")
        self.declared_at[name] = decl

    def sort_ref(self, name: str, span, *, numeric: bool = True) -> str:
        if name in self.sorts:
            return name
        if numeric and name in _NUMERIC_SORTS:
            return NUMBER
        raise ResolveError(f"unknown sort `{name}`", span, hint=self.suggest(name, self.sorts, ["number"] if numeric else []))

    def sort_decl(self, d: ast.SortDecl) -> None:
        self.declare(d.name, d)
        elems: list[ir.Obj] = []
        for e in d.elems:
            self.declare(e.name, e)
            if e.arg_sorts is None:
                obj = ir.Obj(e.name)
                self.constants[e.name] = obj
                elems.append(obj)
                continue
            arg_sorts = tuple(self.sort_ref(s, e.span, numeric=False) for s in e.arg_sorts)
            self.ctors[e.name] = (arg_sorts, d.name)
            for args in product(*(self.sorts[s].elems for s in arg_sorts)):
                elems.append(ir.Obj(e.name, tuple(args)))
        if not elems:
            raise ResolveError(f"sort `{d.name}` has no elements", d.span)
        self.sorts[d.name] = ir.Sort(d.name, tuple(elems), d.span)
        for obj in elems:
            self.objects[obj] = d.name

    def relation_decl(self, d: ast.RelationDecl) -> None:
        self.declare(d.name, d)
        sorts = tuple(self.sort_ref(s, d.span) for s in d.sorts)
        self.relations[d.name] = ir.Relation(d.name, sorts, [], d.span)

    def function_decl(self, d: ast.FunctionDecl) -> None:
        self.declare(d.name, d)
        sorts = tuple(self.sort_ref(s, d.span, numeric=False) for s in d.sorts)
        self.functions[d.name] = ir.Function(d.name, sorts, self.sort_ref(d.result, d.span), {}, d.span)

    def fluent_decl(self, d: ast.FluentDecl) -> None:
        self.declare(d.name, d)
        params = []
        for p in d.params:
            if p.sort is None:
                raise ResolveError(f"fluent parameter `{p.name}` needs a sort", p.span, hint=f"write `{p.name}: SortName`")
            params.append(ir.Var(p.name, self.sort_ref(p.sort, p.span, numeric=False), "param", p.span))
        sort = self.sort_ref(d.sort, d.span) if d.sort is not None else None
        if sort == NUMBER and d.params:
            pass  # numeric fluents with parameters are fine
        self.fluents[d.name] = ir.Fluent(d.name, tuple(params), sort, False if sort is None else None, {}, [], d.span)

    def action_decl(self, d: ast.ActionDecl) -> None:
        self.declare(d.name, d)
        if not d.params or d.params[-1].sort not in _TIME_SORTS:
            shown = [f"{p.name}: {p.sort}" for p in d.params if p.sort not in _NUMERIC_SORTS and p.sort is not None]
            raise ResolveError(f"action `{d.name}` has no time argument", d.span,
                               hint="the last parameter of every action is its occurrence time, written untyped: "
                                    f"`action {d.name}({', '.join(shown + ['t'])})`")
        params = []
        for p in d.params[:-1]:
            if p.sort is None:
                raise ResolveError(f"action parameter `{p.name}` needs a sort", p.span,
                                   hint=f"only the last parameter (the time) is untyped; write `{p.name}: SortName`")
            sort = NUMBER if p.sort in _NUMERIC_SORTS else self.sort_ref(p.sort, p.span, numeric=False)
            params.append(ir.Var(p.name, sort, "param", p.span))
        last = d.params[-1]
        time = ir.Var(last.name, NUMBER, "param", last.span)
        self.check_distinct(d.params)
        self.actions[d.name] = ir.Action(d.name, tuple(params), time, ir.TrueF(d.span), d.span, d.exogenous)

    def precondition(self, act: ir.Action) -> ir.Formula:
        """The action's precondition, resolved when first needed: a `poss(b(...))` in it needs b's
        first. One that needs itself (through `poss`) has no meaning and is refused."""
        d = self.poss_decls.pop(act.name, None)
        if d is None:
            if act.name in self.poss_resolving:
                cycle = " -> ".join([*self.poss_resolving[self.poss_resolving.index(act.name):], act.name])
                raise ResolveError(f"the precondition of `{act.name}` depends on itself through `poss` ({cycle})",
                                   act.span, hint="`poss(b(...))` stands for b's precondition, so a chain of them must end")
            return act.poss
        self.poss_resolving.append(act.name)
        scope = _Scope({v.name: v for v in (*act.params, act.time)})
        act.poss = self.formula(d.poss, scope) if d.poss is not None else ir.TrueF(d.span)
        self.poss_resolving.pop()
        return act.poss

    def proc_params(self, d: ast.ProcDecl) -> tuple[ir.Var, ...]:
        self.check_distinct(d.params)
        out = []
        for p in d.params:
            sort = NUMBER if p.sort is None else self.sort_ref(p.sort, p.span)
            out.append(ir.Var(p.name, sort, "param", p.span))
        return tuple(out)

    def check_distinct(self, params) -> None:
        seen: dict[str, ast.Param] = {}
        for p in params:
            if p.name in seen:
                raise ResolveError(f"parameter `{p.name}` is named twice", p.span)
            seen[p.name] = p

    # ------------------------------------------------------------------ tables
    def facts(self, facts: list[ast.Fact]) -> None:
        rules = []
        for f in facts:
            sym = self.relations.get(f.name) or self.functions.get(f.name)
            if sym is None:
                what = self.kind_of(f.name)
                if what:
                    raise ResolveError(f"`{f.name}` is a {what}; only relations and functions have tables", f.span,
                                       hint="give fluents their initial values with `initially`" if what == "fluent" else None)
                raise ResolveError(f"unknown relation or function `{f.name}`", f.span,
                                   hint=self.suggest(f.name, {**self.relations, **self.functions}))
            self.check_arity(f.name, sym.arg_sorts, f.args, f.span)
            row = self.data_row(f, sym)
            if row is not None:
                self.add_row(sym, *row, f)
                continue
            auto: dict[str, ir.Var] = {}
            scope = _AutoScope(auto)
            args = tuple(self.typed_term(a, s, scope) for a, s in zip(f.args, sym.arg_sorts))
            is_fn = isinstance(sym, ir.Function)
            if is_fn and f.value is None:
                raise ResolveError(f"`{f.name}` is a function: give its value", f.span, hint=f"write `{f.name}(...) = VALUE;`")
            if not is_fn and f.value is not None:
                raise ResolveError(f"`{f.name}` is a relation: it has no value", f.value.span)
            frozen = _Scope(dict(auto))
            value = self.typed_term(f.value, sym.result, frozen) if is_fn else None
            cond = self.formula(f.cond, frozen) if f.cond is not None else ir.TrueF(f.span)
            self.check_rule_variables(f, auto, sym)
            if not auto and f.cond is None and self.is_data(value):
                self.add_row(sym, tuple(tables.term_value(a, {}, self.domain) for a in args),
                             tables.term_value(value, {}, self.domain) if is_fn else None, f)
            else:
                rules.append((sym, args, value, cond, list(auto.values()), f))
        self.run_rules(rules)

    def data_row(self, f: ast.Fact, sym) -> tuple[tuple, object] | None:
        """The row of a fact of objects and numbers only, each of the sort its column wants (`dist(c1, c2) = 17;`,
        most facts of a large instance): its key and value, as the general path below makes them from the
        fact's terms. None for anything else (a rule variable, an expression, a sort mismatch): that path
        decides, and words any error."""
        if f.cond is not None or (f.value is not None) != isinstance(sym, ir.Function):
            return None
        key = tuple(self.data_value(a, s) for a, s in zip(f.args, sym.arg_sorts))
        value = self.data_value(f.value, sym.result) if f.value is not None else None
        if None in key or (f.value is not None and value is None):
            return None
        return key, value

    def data_value(self, e: ast.Expr, sort: str):
        """An object of `sort` named by itself, or a number where `sort` is a number; else None."""
        if type(e) is ast.Num:
            return e.value if sort == NUMBER else None
        if type(e) is ast.App and e.args is None:
            obj = self.constants.get(e.name)
            if obj is not None and self.objects[obj] == sort:
                return obj
        return None

    def check_rule_variables(self, f: ast.Fact, auto: dict, sym) -> None:
        """A name that is not an object makes a fact a rule over the whole sort: refuse numbers, and
        refuse a name that looks like a misspelt object (a fact with a condition is meant as a rule)."""
        for var in auto.values():
            if var.sort == NUMBER:
                raise ResolveError(f"`{var.name}` is not a number; a rule variable must range over a finite sort",
                                   var.span, hint=f"`{sym.name}` has a number column here: write the number")
        if f.cond is None:
            self.check_misspelt(auto, "to state the fact for every {sort}, add a condition: `... if true;`")

    def check_misspelt(self, auto: dict, otherwise: str) -> None:
        """Refuse an automatic variable (of a fact, a top-level `initially`, an effect pattern) whose
        name is within a typo of an object of its sort: `w(suee);` would silently hold for every
        object, not for `sue`. `otherwise` says how to write the variable that was meant."""
        for var in auto.values():
            if var.sort == NUMBER:
                continue
            names = [str(o) for o in self.sorts[var.sort].elems if not o.args]
            close = difflib.get_close_matches(var.name, names, n=1, cutoff=MISSPELT)
            if close:
                raise ResolveError(f"`{var.name}` is not an object of sort {var.sort}", var.span,
                                   hint=f"did you mean `{close[0]}`? ({otherwise.format(sort=var.sort)})")

    def is_data(self, value) -> bool:
        return value is None or isinstance(value, (ir.Num, ir.Const, ir.Ctor)) or (
            isinstance(value, ir.Neg) and isinstance(value.arg, ir.Num))

    def add_row(self, sym, key: tuple, value, fact) -> bool:
        if isinstance(sym, ir.Relation):
            keys = self.row_set(sym)
            if key in keys:  # (not `in sym.rows`: a scan of the list for every row, 2.5 s for 3,540 rows)
                return False
            keys.add(key)
            sym.rows.append(key)
            return True
        if key in sym.table:
            if sym.table[key] != value:
                shown = f"{sym.name}({', '.join(map(str, key))})"
                raise ResolveError(f"{shown} is {sym.table[key]} already; this gives {value}", fact.span,
                                   hint="a function has one value for each argument tuple; check the data and the rules")
            return False
        sym.table[key] = value
        return True

    def row_set(self, r: ir.Relation) -> set[tuple]:
        """r's rows as a set, made once and kept up to date by add_row (rules ask it at every atom of r)."""
        keys = self.row_keys.get(r)
        if keys is None:
            keys = self.row_keys[r] = set(r.rows)
        return keys

    def run_rules(self, rules) -> None:
        changed = True
        while changed:
            changed = False
            for sym, args, value, cond, variables, fact in rules:
                for env in tables.assignments(variables, self.domain):
                    if not tables.holds(cond, env, self.domain, self.row_set):
                        continue
                    try:
                        key = tuple(tables.term_value(a, env, self.domain) for a in args)
                        val = tables.term_value(value, env, self.domain) if value is not None else None
                    except tables.Undefined:
                        continue
                    changed |= self.add_row(sym, key, val, fact)

    def domain(self, sort: str):
        if sort == NUMBER:
            raise ResolveError("a rule variable must range over a finite sort, not numbers", None)
        return self.sorts[sort].elems

    # ------------------------------------------------------------------ fluents
    def fluent_body(self, d: ast.FluentDecl) -> None:
        fl = self.fluents[d.name]
        if d.initially is not None:
            if fl.relational:
                if not (isinstance(d.initially, ast.App) and d.initially.name in ("true", "false") and d.initially.args is None):
                    raise ResolveError(f"the initial value of relational fluent `{d.name}` is true or false", d.initially.span)
                fl.default = d.initially.name == "true"
            else:
                fl.default = self.ground_value(d.initially, fl.sort)
        for e in d.effects:
            fl.effects.append(self.effect(fl, e))

    def ground_value(self, expr: ast.Expr, sort: str):
        term = self.typed_term(expr, sort, _Scope())
        try:
            return tables.term_value(term, {}, self.domain)
        except (tables.Undefined, ResolveError, KeyError):
            raise ResolveError("an initial value must be a constant", expr.span) from None

    def effect(self, fl: ir.Fluent, e: ast.Effect) -> ir.Effect:
        act = self.actions.get(e.action.name)
        if act is None:
            raise ResolveError(f"unknown action `{e.action.name}`", e.action.span, hint=self.suggest(e.action.name, self.actions))
        if (e.kind == "value") == fl.relational:
            raise ResolveError(
                f"`{fl.name}` is a {'relational' if fl.relational else 'functional'} fluent: "
                + ("its effects are `true after ...` and `false after ...`" if fl.relational else "its effects are `= VALUE after ...`"),
                e.span)
        self.check_arity(act.name, tuple(v.sort for v in act.params) + (NUMBER,), e.action.args, e.action.span)
        auto: dict[str, ir.Var] = {}
        scope = _AutoScope(auto, _Scope({v.name: v for v in fl.params}))
        for a, v in zip(e.action.args, act.params):
            if v.sort == NUMBER and not (isinstance(a, ast.App) and a.args is None and scope.lookup(a.name) is None
                                         and a.name not in self.constants):
                raise ResolveError(f"the numeric argument `{v.name}` of an effect's action is a new variable", a.span,
                                   hint=f"write a fresh name there, as for the time; restrict it in `when` (`when {v.name} >= 2`)")
        pattern = tuple(self.typed_term(a, v.sort, scope) for a, v in zip(e.action.args, act.params))
        if e.when is None:
            self.check_misspelt(auto, "to mean every {sort}, name the pattern variable unlike the objects, "
                                      "or add a condition: `... when true;`")
        last = e.action.args[-1]
        if not (isinstance(last, ast.App) and last.args is None and scope.lookup(last.name) is None
                and last.name not in self.constants):
            raise ResolveError("the time argument of an effect's action is a new variable", last.span,
                               hint="write a fresh name such as `t` there; use it in `when` to restrict times")
        time = ir.Var(last.name, NUMBER, "param", last.span)
        inner = _Scope({**auto, time.name: time}, _Scope({v.name: v for v in fl.params}))
        value = self.typed_term(e.value, fl.sort, inner) if e.value is not None else None
        when = self.formula(e.when, inner) if e.when is not None else ir.TrueF(e.span)
        return ir.Effect(fl, e.kind, act, pattern, time, value, when, e.span)

    def initially(self, d: ast.InitiallyDecl) -> None:
        if d.name == "start" and not d.args:
            if d.value is None:
                raise ResolveError("give the start time: `initially start = 0;`", d.span)
            if self.start_decl is not None:
                raise ResolveError("the start time is given twice", d.span,
                                   notes=[f"first given at {self.start_decl.span.location}"])
            self.start_decl = d
            self.start = self.ground_value(d.value, NUMBER)
            return
        fl = self.fluents.get(d.name)
        if fl is None:
            raise ResolveError(f"unknown fluent `{d.name}`", d.span, hint=self.suggest(d.name, self.fluents))
        self.check_arity(d.name, tuple(v.sort for v in fl.params), d.args, d.span)
        auto: dict[str, ir.Var] = {}
        args = tuple(self.typed_term(a, v.sort, _AutoScope(auto)) for a, v in zip(d.args, fl.params))
        self.check_misspelt(auto, "to give every {sort} this value, name the variable unlike the objects")
        if fl.relational:
            if d.value is not None:
                raise ResolveError(f"`{fl.name}` is a relational fluent: write `initially {fl.name}(...);`", d.value.span)
            value = True
        else:
            if d.value is None:
                raise ResolveError(f"`{fl.name}` is a functional fluent: give its value", d.span,
                                   hint=f"write `initially {fl.name}(...) = VALUE;`")
            value = self.ground_value(d.value, fl.sort)
        for env in tables.assignments(list(auto.values()), self.domain):
            fl.initial[tuple(tables.term_value(a, env, self.domain) for a in args)] = value

    def check_initial(self, d: ast.FluentDecl) -> None:
        fl = self.fluents[d.name]
        if fl.default is not None:
            return
        for key in product(*(self.sorts[v.sort].elems for v in fl.params)):
            if key not in fl.initial:
                shown = fl.name + (f"({', '.join(map(str, key))})" if key else "")
                raise ResolveError(f"no initial value for {shown}", d.span,
                                   hint=f"give every instance a value: add `initially VALUE;` inside the declaration of `{fl.name}`")

    # ------------------------------------------------------------------ programs
    def prog(self, p: ast.Prog, scope: _Scope) -> ir.Prog:
        match p:
            case ast.Seq(items=items):
                return ir.Seq(tuple(self.prog(i, scope) for i in items), p.span)
            case ast.Choice(items=items):
                return ir.Choice(tuple(self.prog(i, scope) for i in items), p.span)
            case ast.Star(body=b):
                return ir.Star(self.prog(b, scope), p.span)
            case ast.Test(cond=c):
                return ir.Test(self.formula(c, scope), p.span)
            case ast.If(cond=c, then=t, orelse=e):
                orelse = self.prog(e, scope) if e is not None else ir.Nil(p.span)
                return ir.If(self.formula(c, scope), self.prog(t, scope), orelse, p.span)
            case ast.While(cond=c, body=b):
                return ir.While(self.formula(c, scope), self.prog(b, scope), p.span)
            case ast.Nil():
                return ir.Nil(p.span)
            case ast.Pi(params=params, body=b):
                vs = self.binders(params, b, "pi")
                return ir.Pi(tuple(vs), self.prog(b, scope.child({v.name: v for v in vs})), p.span)
            case ast.Call():
                return self.call(p, scope)
            case ast.Conc(items=items):
                return ir.Conc(tuple(self.prog(i, scope) for i in items), p.span)
            case ast.PConc(items=items):
                return ir.PConc(tuple(self.prog(i, scope) for i in items), p.span)
            case ast.ConcStar(body=b):
                return ir.ConcStar(self.prog(b, scope), p.span)
            case ast.Interrupts(items=items):
                return ir.Interrupts(tuple(self.interrupt(i, scope) for i in items), p.span)
        raise AssertionError(p)  # pragma: no cover

    def interrupt(self, i: ast.Interrupt, scope: _Scope) -> ir.Interrupt:
        """`<x : cond -> body>` binds x as `pi x [?(cond); body]` does (the same inference of sorts)."""
        guarded = ast.Seq(i.span, (ast.Test(i.cond.span, i.cond), i.body))
        vs = self.binders(i.params, guarded, "pi")
        inner = scope.child({v.name: v for v in vs})
        return ir.Interrupt(tuple(vs), self.formula(i.cond, inner), self.prog(i.body, inner), i.span)

    def call(self, c: ast.Call, scope: _Scope) -> ir.Prog:
        if c.name in self.actions:
            act = self.actions[c.name]
            if act.exogenous:
                raise ResolveError(f"`{c.name}` is an exogenous action: the world performs it, not the program",
                                   c.span, hint=f"to wait for it or react to it, test its effects, e.g. `?(...)`, "
                                                f"or test `poss({c.name}(...))`")
            return ir.Act(act, *self.action_args(act, c, scope), c.span)
        if c.name in self.procs:
            proc = self.procs[c.name]
            sorts = tuple(v.sort for v in proc.params)
            self.check_arity(c.name, sorts, c.args, c.span)
            return ir.Call(proc, tuple(self.typed_term(a, s, scope) for a, s in zip(c.args, sorts)), c.span)
        what = self.kind_of(c.name)
        if what:
            raise ResolveError(f"`{c.name}` is a {what}, not an action or procedure", c.span,
                               hint=f"to test it, write `?({c.name}{'(...)' if c.args else ''})`")
        raise ResolveError(f"unknown action or procedure `{c.name}`", c.span,
                           hint=self.suggest(c.name, {**self.actions, **self.procs}))

    def action_args(self, act: ir.Action, c: ast.Call, scope: _Scope) -> tuple[tuple[ir.Term, ...], ir.Term]:
        """The arguments of a call of `act` and its time, sorts checked."""
        sorts = tuple(v.sort for v in act.params) + (NUMBER,)
        self.check_arity(c.name, sorts, c.args, c.span)
        args = tuple(self.typed_term(a, s, scope) for a, s in zip(c.args, sorts))
        return args[:-1], args[-1]

    def poss(self, e: ast.Poss, scope: _Scope) -> ir.Formula:
        """`poss(a(args, t))`: a's precondition for these arguments, in the situation the formula is
        evaluated in (the paper's restoreSitArg(poss(A), S, poss(A, S)))."""
        c = e.call
        act = self.actions.get(c.name)
        if act is None:
            what = self.kind_of(c.name)
            raise ResolveError(f"`{c.name}` is a {what}, not an action" if what else f"unknown action `{c.name}`",
                               c.span, hint=None if what else self.suggest(c.name, self.actions))
        args, time = self.action_args(act, c, scope)
        return instantiate(self.precondition(act), {**dict(zip(act.params, args)), act.time: time})

    def binders(self, params: tuple[ast.Param, ...], body, where: str) -> list[ir.Var]:
        self.check_distinct(params)
        out = []
        for p in params:
            if p.sort is None:
                sort, role = self.infer(p, body)
            elif p.sort in ("real", "time", "number"):
                sort, role = NUMBER, "real"
            else:
                sort, role = self.sort_ref(p.sort, p.span), ("enum" if where == "pi" else "bound")
            out.append(ir.Var(p.name, sort, role, p.span))
        return out

    # ------------------------------------------------------------------ inference of untyped variables
    def infer(self, p: ast.Param, body) -> tuple[str, str]:
        """An untyped pi or quantifier variable takes the sort of the argument places it fills.

        Object sort: bound by the first atom or equality that mentions it (or enumerated where a value
        is needed). A number column of a relation: bound by that relation. Otherwise it is real-valued."""
        uses = self.uses(p.name, body)
        objects = {s for s, _ in uses if s != NUMBER}
        if len(objects) > 1:
            raise ResolveError(f"variable `{p.name}` is used both as {' and as '.join(sorted(objects))}", p.span,
                               hint=f"give it a sort: `{p.name}: SortName`")
        if objects:
            return objects.pop(), "bound"
        if any(in_rel for s, in_rel in uses):
            return NUMBER, "bound"
        return NUMBER, "real"

    def uses(self, name: str, body):
        """(sort, in a relation column) for every argument place that the bare name `name` fills in
        `body`, where no inner binder hides it."""
        table = self.uses_table.get(id(body))
        if table is None:
            self.index_uses(body)
            table = self.uses_table[id(body)]
        return table[1].get(name, [])

    def index_uses(self, root) -> None:
        """One walk of `root` (iterative: a long sum is a deep tree in the AST) gives the uses of the
        names free in it and of every inner binder's variables: each use goes to the innermost binder
        of its name. Nested binders thus cost one walk, not one walk each."""
        table = self.uses_table
        table[id(root)] = (root, {})
        scope: dict = {}  # name -> id of the body of the innermost binder of that name
        stack: list = [(root, None)]
        while stack:
            node, restore = stack.pop()
            if restore is not None:  # leaving a binder: its names mean what they meant outside it
                for name, outer in restore.items():
                    if outer is None:
                        scope.pop(name, None)
                    else:
                        scope[name] = outer
                continue
            if isinstance(node, (ast.Quant, ast.Pi, ast.Interrupt)):
                stack.append((None, {q.name: scope.get(q.name) for q in node.params}))
                table[id(node.body)] = (node.body, {})
                scope.update({q.name: id(node.body) for q in node.params})
            for name, use in self.uses_here(node):
                table[scope.get(name, id(root))][1].setdefault(name, []).append(use)
            stack.extend((child, None) for child in reversed(list(_children(node))))

    def uses_here(self, node):
        """(name, (sort, in a relation column)) for the bare names in this node's argument places
        and, for `=` and `!=`, compared with a term of an obvious sort."""
        if isinstance(node, (ast.App, ast.Call)) and node.args:
            sorts, in_rel = self.arg_sorts_of(node.name)
            for i, a in enumerate(node.args):
                if isinstance(a, ast.App) and a.args is None and sorts and i < len(sorts):
                    yield a.name, (sorts[i], in_rel)
        if isinstance(node, ast.Compare) and set(node.ops) <= {"=", "!="}:
            for a, b in zip(node.operands, node.operands[1:]):
                for x, y in ((a, b), (b, a)):
                    if isinstance(x, ast.App) and x.args is None:
                        sort = self.obvious_sort(y)
                        if sort:
                            yield x.name, (sort, False)

    def arg_sorts_of(self, name: str):
        if name in self.relations:
            return self.relations[name].arg_sorts, True
        if name in self.functions:
            return self.functions[name].arg_sorts, False
        if name in self.fluents:
            return tuple(v.sort for v in self.fluents[name].params), False
        if name in self.ctors:
            return self.ctors[name][0], False
        if name in self.actions:
            return tuple(v.sort for v in self.actions[name].params) + (NUMBER,), False
        if name in self.procs:
            return tuple(v.sort for v in self.procs[name].params), False
        return None, False

    def obvious_sort(self, e) -> str | None:
        if not isinstance(e, ast.App):
            return None
        if e.name in self.constants and e.args is None:
            return self.objects[self.constants[e.name]]
        if e.name in self.ctors:
            return self.ctors[e.name][1]
        if e.name in self.fluents and self.fluents[e.name].sort not in (None, NUMBER):
            return self.fluents[e.name].sort
        if e.name in self.functions and self.functions[e.name].result != NUMBER:
            return self.functions[e.name].result
        return None

    # ------------------------------------------------------------------ formulas
    def formula(self, e: ast.Expr, scope: _Scope) -> ir.Formula:
        match e:
            case ast.Not(arg=a):
                return ir.NotF(self.formula(a, scope), e.span)
            case ast.And(args=args):
                return ir.AndF(tuple(self.formula(a, scope) for a in args), e.span)
            case ast.Or(args=args):
                return ir.OrF(tuple(self.formula(a, scope) for a in args), e.span)
            case ast.Implies(left=l, right=r):
                return ir.OrF((ir.NotF(self.formula(l, scope), l.span), self.formula(r, scope)), e.span)
            case ast.Iff(left=l, right=r):
                fl, fr = self.formula(l, scope), self.formula(r, scope)
                return ir.AndF((ir.OrF((ir.NotF(fl, l.span), fr), e.span), ir.OrF((ir.NotF(fr, r.span), fl), e.span)), e.span)
            case ast.Quant(kind=kind, params=params, body=b):
                vs = self.binders(params, b, "quant")
                inner = self.formula(b, scope.child({v.name: v for v in vs}))
                return (ir.Exists if kind == "some" else ir.Forall)(tuple(vs), inner, e.span)
            case ast.Compare():
                return self.compare(e, scope)
            case ast.App():
                return self.atom(e, scope)
            case ast.Poss():
                return self.poss(e, scope)
        raise ResolveError("expected a formula (a test that is true or false), found a number", e.span,
                           hint="compare it with something, e.g. `x <= 10`")

    def atom(self, e: ast.App, scope: _Scope) -> ir.Formula:
        if e.args is None and scope.lookup(e.name) is None:
            if e.name == "true":
                return ir.TrueF(e.span)
            if e.name == "false":
                return ir.FalseF(e.span)
        sym = self.relations.get(e.name) or self.fluents.get(e.name)
        if sym is not None and (isinstance(sym, ir.Relation) or sym.relational):
            sorts = sym.arg_sorts if isinstance(sym, ir.Relation) else tuple(v.sort for v in sym.params)
            self.check_arity(e.name, sorts, e.args or (), e.span)
            return ir.Atom(sym, tuple(self.typed_term(a, s, scope) for a, s in zip(e.args or (), sorts)), e.span)
        if e.name in self.fluents:
            raise ResolveError(f"`{e.name}` is a functional fluent: it has a value, not a truth value", e.span,
                               hint=f"compare it, e.g. `{e.name} = ...`")
        if scope.lookup(e.name) or e.name in self.constants or e.name in self.functions or e.name == "now":
            raise ResolveError(f"`{e.name}` is a term, not a formula", e.span, hint="compare it with something")
        what = self.kind_of(e.name)
        if what:
            raise ResolveError(f"`{e.name}` is a{'n' if what[0] in 'aeiou' else ''} {what}, not a relation or relational fluent", e.span)
        raise ResolveError(f"unknown name `{e.name}`", e.span, hint=self.suggest(e.name, {**self.relations, **self.fluents}, scope.names()))

    def compare(self, e: ast.Compare, scope: _Scope) -> ir.Formula:
        terms = [self.term(o, scope) for o in e.operands]
        parts = []
        for op, (lt, ls), (rt, rs), lo, ro in zip(e.ops, terms, terms[1:], e.operands, e.operands[1:]):
            span = e.span
            if ls != NUMBER or rs != NUMBER:
                if op not in ("=", "!="):
                    raise ResolveError(f"`{op}` compares numbers; these are {ls} and {rs}", span)
                if ls != rs:
                    raise ResolveError(f"sort mismatch: {_describe(lo)} is a {ls}, {_describe(ro)} is a {rs}", span)
                parts.append(ir.Eq(lt, rt, op == "!=", span))
            else:
                parts.append(ir.Cmp(op, lt, rt, span))
        return parts[0] if len(parts) == 1 else ir.AndF(tuple(parts), e.span)

    # ------------------------------------------------------------------ terms
    def typed_term(self, e: ast.Expr, sort: str, scope) -> ir.Term:
        term, got = self.term(e, scope, expect=sort)
        if got != sort:
            hint = None
            if isinstance(e, ast.App) and e.args is None:
                var = scope.lookup(e.name)
                if var is not None and var.role == "param" and var.sort == NUMBER and sort != NUMBER:
                    hint = f"give the parameter a sort: `{e.name}: {sort}`"
            raise ResolveError(f"sort mismatch: expected a {sort}, found {_describe(e)} (a {got})", e.span, hint=hint)
        return term

    def term(self, e: ast.Expr, scope, expect: str | None = None) -> tuple[ir.Term, str]:
        match e:
            case ast.Num(value=v):
                return ir.Num(v, e.span), NUMBER
            case ast.Negate(arg=a):
                t = self.num_term(a, scope)
                return ir.Neg(t, e.span), NUMBER
            case ast.Arith(op=op, left=l, right=r):
                return self.arith(e, op, l, r, scope), NUMBER
            case ast.App():
                return self.app_term(e, scope, expect)
        raise ResolveError("expected a term (an object or a number), found a formula", e.span)

    def num_term(self, e: ast.Expr, scope) -> ir.Term:
        return self.typed_term(e, NUMBER, scope)

    def arith(self, e, op, l, r, scope) -> ir.Term:
        if op in ("+", "-"):
            return self.sum_term(e, scope)
        lt, rt = self.num_term(l, scope), self.num_term(r, scope)
        if op == "*":
            if not (self.constant(lt) or self.constant(rt)):
                raise ResolveError("non-linear term: both factors of this product may vary", e.span,
                                   hint="temporal constraints must be linear: multiply only by constants and data")
            return ir.Mul(lt, rt, e.span)
        if not self.constant(rt):
            raise ResolveError("non-linear term: division by a quantity that may vary", e.span,
                               hint="divide only by constants and data")
        if isinstance(rt, ir.Num) and rt.value == 0:
            raise ResolveError("division by zero", r.span)
        return ir.Div(lt, rt, e.span)

    def sum_term(self, e: ast.Arith, scope) -> ir.Term:
        """`t1 ± t2 ± ... ± tn` (left-nested in the AST, n - 1 deep) as a balanced tree of additions,
        log2(n) deep: the same exact sum, so that a sum of thousands of terms (generated data) costs
        no deep recursion in the semantics and the passes. Walked iteratively, terms left to right."""
        operands, node = [], e
        while isinstance(node, ast.Arith) and node.op in ("+", "-"):
            operands.append((node.op, node.right))
            node = node.left
        operands.append(("+", node))
        terms = []
        for op, operand in reversed(operands):
            t = self.num_term(operand, scope)
            terms.append(ir.Neg(t, operand.span) if op == "-" else t)
        while len(terms) > 1:
            pairs = [ir.Add(a, b, _covering(a.span, b.span, e.span)) for a, b in zip(terms[0::2], terms[1::2])]
            terms = pairs + terms[len(pairs) * 2:]
        return terms[0]

    def constant(self, t: ir.Term) -> bool:
        """Is the term's value a known number wherever it is evaluated (no time, no fluent, no real variable)?

        Remembered per term (the term is kept with its entry, so its id is not reused): a product
        `f1 * ... * fn` is built left to right and asks this of its left factor at each `*`, which
        would otherwise walk that factor again each time (quadratic in n)."""
        known = self.constants_known.get(id(t))
        if known is None:
            known = self.constants_known[id(t)] = (t, self._constant(t))
        return known[1]

    def _constant(self, t: ir.Term) -> bool:
        match t:
            case ir.Num() | ir.FunApp():
                return True
            case ir.VarRef(var=v):
                return v.role in ("bound", "enum")
            case ir.Add(left=l, right=r) | ir.Mul(left=l, right=r) | ir.Div(left=l, right=r):
                return self.constant(l) and self.constant(r)
            case ir.Neg(arg=a):
                return self.constant(a)
        return False

    def app_term(self, e: ast.App, scope, expect) -> tuple[ir.Term, str]:
        name, args = e.name, e.args
        if args is None:
            var = scope.lookup(name)
            if var is not None:
                return ir.VarRef(var, e.span), var.sort
            if name in self.constants:
                obj = self.constants[name]
                return ir.Const(obj, e.span), self.objects[obj]
            if name == "now":
                return ir.Now(e.span), NUMBER
        if name in self.ctors:
            sorts, result = self.ctors[name]
            self.check_arity(name, sorts, args or (), e.span)
            return ir.Ctor(name, tuple(self.typed_term(a, s, scope) for a, s in zip(args or (), sorts)), result, e.span), result
        if name in self.functions:
            fn = self.functions[name]
            self.check_arity(name, fn.arg_sorts, args or (), e.span)
            return ir.FunApp(fn, tuple(self.typed_term(a, s, scope) for a, s in zip(args or (), fn.arg_sorts)), e.span), fn.result
        if name in self.fluents:
            fl = self.fluents[name]
            if fl.relational:
                raise ResolveError(f"`{name}` is a relational fluent: it is true or false, not a value", e.span)
            sorts = tuple(v.sort for v in fl.params)
            self.check_arity(name, sorts, args or (), e.span)
            return ir.FluentVal(fl, tuple(self.typed_term(a, s, scope) for a, s in zip(args or (), sorts)), e.span), fl.sort
        if args is None and isinstance(scope, _AutoScope) and name not in self.declared_at:
            var = scope.auto(name, expect, e.span)
            return ir.VarRef(var, e.span), var.sort
        if args is not None and scope.lookup(name) is not None:
            raise ResolveError(f"`{name}` is a variable; it cannot be applied to arguments", e.span)
        what = self.kind_of(name)
        if what:
            raise ResolveError(f"`{name}` is a{'n' if what[0] in 'aeiou' else ''} {what}, not a term", e.span)
        raise ResolveError(f"unknown name `{name}`", e.span,
                           hint=self.suggest(name, {**self.constants, **self.functions, **self.fluents, **self.ctors}, scope.names()))

    # ------------------------------------------------------------------ helpers
    def check_arity(self, name: str, sorts: tuple, args, span) -> None:
        if len(args) != len(sorts):
            raise ResolveError(f"`{name}` takes {len(sorts)} argument{'s' if len(sorts) != 1 else ''}, given {len(args)}", span,
                               hint=f"{name}({', '.join(sorts)})" if sorts else None)

    def kind_of(self, name: str) -> str | None:
        for kind, table in (("sort", self.sorts), ("relation", self.relations), ("function", self.functions),
                            ("fluent", self.fluents), ("action", self.actions), ("procedure", self.procs),
                            ("object", self.constants), ("constructor", self.ctors)):
            if name in table:
                return kind
        return None

    def suggest(self, name: str, *pools) -> str | None:
        names: set[str] = set()
        for pool in pools:
            names |= set(pool)
        close = difflib.get_close_matches(name, sorted(names), n=3, cutoff=0.6)
        return f"did you mean {' or '.join(f'`{c}`' for c in close)}?" if close else None


class _AutoScope(_Scope):
    """A scope in which unknown bare names become fresh variables (table rules, effect patterns)."""

    def __init__(self, auto: dict[str, ir.Var], parent: _Scope | None = None):
        super().__init__({}, parent)
        self.vars = auto

    def auto(self, name: str, sort: str | None, span) -> ir.Var:
        if sort is None:
            raise ResolveError(f"unknown name `{name}`", span)
        var = ir.Var(name, sort, "bound", span)
        self.vars[name] = var
        return var


def _covering(first, last, fallback):
    """The span from the start of `first` to the end of `last`."""
    if first is None or last is None:
        return fallback
    return Span(first.file, first.line, first.column, last.end_line, last.end_column)


def _children(node):
    for value in vars(node).values():
        if isinstance(value, tuple):
            yield from (v for v in value if isinstance(v, ast.Node))
        elif isinstance(value, ast.Node):
            yield value


def _describe(e: ast.Expr) -> str:
    if isinstance(e, ast.App):
        return f"`{e.name}`" if e.args is None else f"`{e.name}(...)`"
    if isinstance(e, ast.Num):
        return f"`{e.value}`"
    return "this expression"
