"""Ground the program into a finite control automaton: the form the MILP encoding unrolls.

In: an `ir.Model`. Out: an `Automaton` whose nodes are program positions (continuation, object
bindings, numeric registers in scope, and the values of the finite-sorted functional fluents) and
whose edges are
  - `Eps`: a move without an action, guarded by a residual formula (what is left of a test once
    everything static -- relations, functions, object bindings -- is evaluated),
  - `ActEdge`: a ground action at a linear time, guarded by the residual of its precondition,
  - final edges (`Node.final`): the program may end here.
Residual formulas mention only relational-fluent literals and linear constraints over `now`,
numeric registers (real-valued pi variables and numeric parameters) and numeric fluents.

Procedure calls in tail position become jumps (so tail recursion is finite); other calls push a
return frame; a program whose grounding does not stay finite within the node limit is refused.
A numeric argument is a constant of the control state when it is one, except where it changes along
a tail recursion: there (`proc q(T) a(T); {nil | q(T + 4)} endproc`, called as `q(0)`) it is a
register, for parameters whose value only flows into action times and such parameters
(`linear_params`) at once, for the others (which tests decide on: `countdown(n - 1)` under
`if n > 0`) after MAX_UNROLLED_VALUES constants, so that a recursion that ends stays unrolled and
one that does not stays finite.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product

from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.errors import CompileError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin, constraint, ground_truth
from tgolc.compiler.semantics.normal import COMPLEMENT, nnf
from tgolc.compiler.semantics.tables import Undefined as _Undefined

NOW = ("now",)
MAX_RETURN_FRAMES = 64  # return frames of non-tail calls on one control state
MAX_UNROLLED_VALUES = 64  # constants one tail-recursive call gives a parameter before it becomes a register


# ---- residual formulas
@dataclass(frozen=True)
class RLit:
    fluent: str
    key: tuple
    positive: bool


@dataclass(frozen=True)
class RLin:
    lin: Lin  # lin op 0
    op: str  # <= < = !=


@dataclass(frozen=True)
class RAnd:
    args: tuple


@dataclass(frozen=True)
class ROr:
    args: tuple


TRUE = RAnd(())
FALSE = ROr(())


def r_and(parts) -> object:
    flat = []
    for p in parts:
        if p == FALSE:
            return FALSE
        flat.extend(p.args if isinstance(p, RAnd) else (p,))
    return flat[0] if len(flat) == 1 else RAnd(tuple(dict.fromkeys(flat)))


def r_or(parts) -> object:
    flat = []
    for p in parts:
        if p == TRUE:
            return TRUE
        flat.extend(p.args if isinstance(p, ROr) else (p,))
    return flat[0] if len(flat) == 1 else ROr(tuple(dict.fromkeys(flat)))


# ---- the automaton
@dataclass(frozen=True)
class GroundAction:
    name: str
    args: tuple[ir.Obj, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(map(str, self.args))})" if self.args else self.name


@dataclass
class Eps:
    src: int
    dst: int
    guard: object
    binds: tuple[tuple[object, Lin], ...]  # register := value, evaluated at the source
    span: object = None
    fresh: tuple = ()  # registers given a new, unconstrained value here (real-valued pi variables)
    where: tuple = ()  # a test's edge: (variable name, object or number) of its own variables (explanations)


@dataclass
class ActEdge:
    """One action (as grounded) or, after `chains.compress`, a chain of actions taken in one step."""

    src: int
    dst: int
    action: GroundAction  # the first action
    time: Lin  # the time of the last action
    guard: object
    span: object = None
    chain: tuple = ()  # all actions, in order (compressed edges)
    effects: Effects | None = None  # net effects of the chain (compressed edges)
    binds: tuple = ()  # register bindings made along the chain (compressed edges), to the chain's own copies
    outs: tuple = ()  # (register, value): what the registers the chain defines hold at its end (compressed edges)

    @property
    def actions(self) -> tuple:
        return self.chain or (self.action,)


@dataclass
class Node:
    index: int
    registers: frozenset  # registers in scope (kept across an action into this node)
    ostate: tuple  # values of the finite-sorted functional fluents
    final: bool = False
    eps: list[Eps] = field(default_factory=list)
    acts: list[ActEdge] = field(default_factory=list)
    label: str = ""


@dataclass
class Effects:
    """The successor state axioms instantiated for one ground action."""

    adds: list[tuple[str, tuple]]
    dels: list[tuple[str, tuple]]
    numeric: list[tuple[str, tuple, Lin]]  # fluent, key, new value over pre-state symbols and ("time",)


@dataclass
class Automaton:
    model: ir.Model
    nodes: list[Node]
    root: int
    effects: dict[GroundAction, Effects]
    registers: dict[object, str]  # register -> readable name
    constants: list[Fraction]  # every number of the program and its data (for bounds)
    # the analyses of this automaton (compiler/passes/horizon.py), each computed once: an automaton is
    # complete when it is built (every pass builds a new one), so what is read off it never changes
    analyses: dict = field(default_factory=dict, compare=False, repr=False)


def ground(model: ir.Model, max_nodes: int = 200_000, deadline: Deadline = NO_DEADLINE) -> Automaton:
    refuse_concurrency(model)
    return _Grounder(model, max_nodes, deadline).run()


_CONCURRENT_NAMES = {ir.Conc: "||", ir.PConc: ">>", ir.ConcStar: "||*", ir.Interrupts: "prioritized_interrupts"}


def refuse_concurrency(model: ir.Model) -> None:
    """Refuse, at the first one the main program reaches (through its procedures), a construct of
    ConGolog's concurrency: the automaton has one control position, not one per branch."""
    stack: list = [model.main]
    seen: set[int] = set()
    while stack:
        prog = stack.pop()
        if id(prog) in seen:
            continue
        seen.add(id(prog))
        if isinstance(prog, ir.CONCURRENT):
            name = _CONCURRENT_NAMES[type(prog)]
            raise CompileError(f"the compiler does not yet encode concurrency (`{name}`); `tgolc interpret` runs it",
                               prog.span, hint="interpret the program, or check a schedule of it with `tgolc check`")
        if isinstance(prog, ir.Call) and prog.proc.body is not None:
            stack.append(prog.proc.body)
        for name in prog.__dataclass_fields__:
            child = getattr(prog, name)
            children = child if isinstance(child, tuple) else (child,)
            stack.extend(c for c in reversed(children) if isinstance(c, _PROGRAMS))


_PROGRAMS = (ir.Test, ir.Act, ir.Call, ir.Pi, ir.Seq, ir.Choice, ir.If, ir.While, ir.Star, ir.Nil, ir.Interrupt, *ir.CONCURRENT)


def objective_lin(model: ir.Model, obj: ir.Objective) -> Lin:
    """The objective's expression as a Lin over `now` and numeric-fluent symbols (the encoders' form).
    An undefined function entry or an object-valued fluent has no number: refused at the objective."""
    try:
        return _Grounder(model, max_nodes=0).value(obj.expr, {}, ())
    except (_Undefined, KeyError):
        raise CompileError("an objective may use numbers, numeric fluents and `now` only", obj.span) from None


def _freeze(env: dict) -> tuple:
    return tuple(sorted(((id(k), k, v) for k, v in env.items()), key=lambda x: x[0]))


class _Grounder:
    def __init__(self, model: ir.Model, max_nodes: int, deadline: Deadline = NO_DEADLINE):
        self.model = model
        self.max_nodes = max_nodes
        self.deadline = deadline
        self.nodes: list[Node] = []
        self.index: dict[tuple, int] = {}
        self.configs: list[tuple] = []
        self.effects: dict[GroundAction, Effects] = {}
        self.registers: dict[object, str] = {}
        self.memo: dict = {}
        self.linear_params = linear_params(model)
        self.recursive_calls = recursive_calls(model)
        self.unrolled: dict[tuple[int, ir.Var], set] = {}  # (tail-recursive call, parameter) -> constants given
        self.nontail_recursion = False  # a recursive call not in tail position was grounded
        self.object_fluents = [f for f in model.fluents.values() if not f.relational and f.sort != ir.NUMBER]
        for f in model.fluents.values():
            for e in f.effects:
                if not isinstance(e.when, ir.TrueF) and not self.static_formula(e.when):
                    raise CompileError(f"the compiler does not yet encode effect conditions over fluents or times "
                                       f"(`when` on an effect of {f.name})", e.span)

    def static_formula(self, f) -> bool:
        return not any(isinstance(x, (ir.FluentVal, ir.Now)) or (isinstance(x, ir.Atom) and isinstance(x.symbol, ir.Fluent))
                       for x in _walk(f))

    # ------------------------------------------------------------------ driver
    def run(self) -> Automaton:
        ostate = tuple((f.name, tuple(sorted(((k, f.initial.get(k, f.default)) for k in product(
            *(self.model.domain(v.sort) for v in f.params))), key=str))) for f in self.object_fluents)
        root = self.node(((self.model.main, None), {}, ostate))
        work = [root]
        done = set()
        while work:
            self.deadline.check("grounding")
            n = work.pop()
            if n in done:
                continue
            done.add(n)
            for succ in self.expand(n):
                if succ not in done:
                    work.append(succ)
        self.check_eps_acyclic()
        _simplify_static(self.nodes, self.effects, self.model, self.deadline)
        _liveness(self.nodes)
        constants = sorted({abs(c) for c in _numbers(self.model)} | _edge_constants(self.nodes))
        return Automaton(self.model, self.nodes, root, self.effects, self.registers, constants)

    def node(self, config) -> int:
        stack, env, ostate = config
        skey = _stack_key(stack)
        depth = sum(1 for item in skey if isinstance(item, tuple))
        if depth > MAX_RETURN_FRAMES:
            raise CompileError(f"a procedure call that is not in tail position recurses more than {MAX_RETURN_FRAMES} "
                               "levels deep: the compiler cannot unroll a growing return stack",
                               getattr(stack[0], "span", None) if stack else None,
                               hint=f"at {_label(stack)}; make the recursive call the last statement of its procedure "
                                    "(tail recursion), or use the interpreter")
        key = (skey, _freeze(env), ostate)
        if key in self.index:
            return self.index[key]
        if len(self.nodes) >= self.max_nodes:
            raise CompileError(f"grounding the program gives more than {self.max_nodes} control states", None,
                               hint=self.size_hint())
        i = len(self.nodes)
        self.index[key] = i
        regs = frozenset(v for frame_env in _envs(stack, env) for v in frame_env.values() if isinstance(v, _Reg))
        self.nodes.append(Node(i, regs, ostate, label=_label(stack)))
        self.configs.append(config)
        return i

    def expand(self, n: int) -> list[int]:
        stack, env, ostate = self.configs[n]
        node = self.nodes[n]
        out = []
        if stack is None:
            node.final = True
            return out
        prog, rest = stack
        add_eps = lambda st, e, guard=TRUE, binds=(), span=None, where=(): out.append(
            self._eps(n, (st, e, ostate), guard, binds, span, where))
        match prog:
            case ("restore", saved):
                add_eps(rest, saved)
            case ir.Nil():
                add_eps(rest, env)
            case ir.Seq(items=items):
                st = rest
                for item in reversed(items):
                    st = (item, st)
                add_eps(st, env)
            case ir.Choice(items=items):
                for item in items:
                    add_eps((item, rest), env)
            case ir.Test(cond=c):
                for env2, guard in self.holds(nnf(c), env, ostate):
                    add_eps(rest, env2, guard, span=prog.span, where=_bindings(c, env2))
            case ir.If(cond=c, then=t, orelse=e):
                yes, no = self.tests(prog)
                add_eps((yes, (t, rest)), env)
                add_eps((no, (e, rest)), env)
            case ir.While(body=b):
                yes, no = self.tests(prog)
                add_eps((no, rest), env)
                add_eps((yes, (b, (prog, rest))), env)
            case ir.Star(body=b):
                add_eps(rest, env)
                add_eps((b, (prog, rest)), env)
            case ir.Pi(vars=vs):
                inner = {k: v for k, v in env.items() if k not in vs}
                for v in vs:
                    if v.role == "real":
                        inner[v] = self.register(v, prog)
                enum = [v for v in vs if v.role == "enum"]
                fresh = tuple(inner[v] for v in vs if v.role == "real")
                for vals in product(*(self.model.domain(v.sort) for v in enum)):
                    dst = self.node(((prog.body, rest), {**inner, **dict(zip(enum, vals))}, ostate))
                    self.nodes[n].eps.append(Eps(n, dst, TRUE, (), prog.span, fresh))
                    out.append(dst)
            case ir.Call(proc=p, args=args):
                tail = _is_tail(rest)
                self.nontail_recursion |= not tail and id(prog) in self.recursive_calls
                for env2 in self.ground_vars(prog, env):
                    try:
                        vals = [self.value(a, env2, ostate) for a in args]
                    except _Undefined:
                        continue
                    callee, binds = {}, []
                    for param, val in zip(p.params, vals):
                        if isinstance(val, Lin) and (not val.is_const or (tail and self.widen(prog, param, val))):
                            reg = self.register(param, prog)
                            if reg in val.coeffs:  # count(n - 1) from count itself: use the other of two
                                reg = self.register(param, prog, alternate=not reg.alternate)
                            callee[param] = reg
                            binds.append((reg, val))
                        else:
                            callee[param] = val.const if isinstance(val, Lin) else val
                    add_eps((p.body, _restore(env2, rest)), callee, TRUE, tuple(binds), prog.span)
            case ir.Act():
                out.extend(self.act(n, prog, rest, env, ostate))
            case _:
                raise AssertionError(prog)  # pragma: no cover
        return out

    def widen(self, call: ir.Call, param: ir.Var, val: Lin) -> bool:
        """Does a constant argument of this tail call become a register? Yes on a recursion, for a
        parameter that only flows into times (a constant decides nothing there) at once, else after
        MAX_UNROLLED_VALUES different constants (a recursion that tests it and does not end)."""
        if id(call) not in self.recursive_calls:
            return False
        if (call.proc.name, param) in self.linear_params:
            return True
        seen = self.unrolled.setdefault((id(call), param), set())
        seen.add(val.const)
        return len(seen) > MAX_UNROLLED_VALUES

    def size_hint(self) -> str:
        if self.nontail_recursion:
            return ("a recursive call that is not in tail position multiplies the control states by its return "
                    "frames; make it the last statement of its procedure, or use the interpreter")
        return ("every control state holds the object bindings in scope and the values of the finite-sorted "
                "functional fluents, so many objects or fluent values multiply them; the interpreter can run "
                "the program")

    def _eps(self, src, config, guard, binds, span, where=()) -> int:
        dst = self.node(config)
        if guard != FALSE:
            self.nodes[src].eps.append(Eps(src, dst, guard, binds, span, where=where))
        return dst

    def tests(self, prog):
        key = ("tests", id(prog))
        if key not in self.memo:
            self.memo[key] = (prog, (ir.Test(prog.cond, prog.span), ir.Test(ir.NotF(prog.cond, prog.span), prog.span)))
        return self.memo[key][1]

    def register(self, var: ir.Var, site, alternate: bool = False) -> _Reg:
        reg = _Reg(var, id(site), alternate)
        self.registers.setdefault(reg, f"{var.name}@{getattr(site, 'span', None)}")
        self.memo.setdefault(("site", id(site)), site)
        return reg

    # ------------------------------------------------------------------ actions
    def act(self, n, prog: ir.Act, rest, env, ostate) -> list[int]:
        out = []
        for env2 in self.ground_vars(prog, env):
            try:
                args = tuple(self.value(a, env2, ostate) for a in prog.args)
                time = self.value(prog.time, env2, ostate)
            except _Undefined:
                continue
            act = prog.action
            ga = GroundAction(act.name, args)
            pre = {**dict(zip(act.params, args)), act.time: _TimeSym()}
            poss = self.memo.setdefault(("poss", id(act)), (act, nnf(act.poss)))[1]  # one formula per action: memo keys
            alternatives = [g for _, g in self.holds(poss, pre, ostate, time)]
            guard = r_or(alternatives)
            if guard == FALSE:
                continue
            new_ostate = self.apply_object_effects(ga, act, ostate)
            self.effects.setdefault(ga, self.instantiate_effects(ga, act, ostate))
            dst = self.node((rest, env2, new_ostate))
            self.nodes[n].acts.append(ActEdge(n, dst, ga, time, guard, prog.span))
            out.append(dst)
        return out

    def matches(self, e: ir.Effect, ga: GroundAction):
        env: dict = {}
        for t, v in zip(e.pattern, ga.args):
            m = self.match(t, v, env, ())
            if m is None:
                return
            env = m
        yield from self.ground_params(e.fluent, env)

    def ground_params(self, fl: ir.Fluent, env):
        unbound = [v for v in fl.params if v not in env]
        for vals in product(*(self.model.domain(v.sort) for v in unbound)):
            yield {**env, **dict(zip(unbound, vals))}

    def apply_object_effects(self, ga, act, ostate) -> tuple:
        out = []
        for (name, table), fl in zip(ostate, self.object_fluents):
            table = dict(table)
            new = {}
            for e in fl.effects:
                if e.action is not act:
                    continue
                for env in self.matches(e, ga):
                    if not self.static_true(e.when, env, ostate):
                        continue
                    key = tuple(env[v] for v in fl.params)
                    val = self.value(e.value, {**env, e.time: _TimeSym()}, ostate)
                    if not isinstance(val, ir.Obj):
                        raise CompileError(f"the new value of {fl.name} must be an object known when the action is chosen", e.span)
                    if key in new and new[key] != val:
                        raise CompileError(f"two effects give {fl.name} different values after {ga}", e.span)
                    new[key] = val
            table.update(new)
            out.append((name, tuple(sorted(table.items(), key=str))))
        return tuple(out)

    def instantiate_effects(self, ga, act, ostate) -> Effects:
        eff = Effects([], [], [])
        for fl in self.model.fluents.values():
            if fl in self.object_fluents:
                continue
            for e in fl.effects:
                if e.action is not act:
                    continue
                for env in self.matches(e, ga):
                    if not self.static_true(e.when, env, ostate):
                        continue
                    key = tuple(env[v] for v in fl.params)
                    if e.kind == "true":
                        eff.adds.append((fl.name, key))
                    elif e.kind == "false":
                        eff.dels.append((fl.name, key))
                    else:
                        val = self.value(e.value, {**env, e.time: _TimeSym()}, ostate)
                        eff.numeric.append((fl.name, key, val))
        return eff

    def static_true(self, f, env, ostate) -> bool:
        return any(g == TRUE for _, g in self.holds(nnf(f), env, ostate))

    # ------------------------------------------------------------------ terms
    def value(self, t: ir.Term, env, ostate, time: Lin | None = None):
        """An object, or a Lin over ("now",), registers, ("time",) and numeric-fluent symbols."""
        match t:
            case ir.Const(value=v):
                return v
            case ir.Num(value=v):
                return Lin.num(v)
            case ir.VarRef(var=v):
                val = env.get(v, _MISSING)
                if val is _MISSING:
                    raise CompileError(f"`{v.name}` is used before anything binds it", t.span)
                if isinstance(val, _Reg):
                    return Lin.var(val)
                if isinstance(val, _TimeSym):
                    return time if time is not None else Lin.var(("time",))
                if isinstance(val, Lin):
                    return val
                return Lin.num(val) if isinstance(val, (Fraction, int)) else val
            case ir.Now():
                return Lin.var(NOW)
            case ir.Ctor(name=name, args=args):
                return ir.Obj(name, tuple(self.value(a, env, ostate, time) for a in args))
            case ir.FunApp(function=f, args=args):
                key = tuple(self.value(a, env, ostate, time) for a in args)
                if key not in f.table:
                    raise _Undefined()
                v = f.table[key]
                return v if isinstance(v, ir.Obj) else Lin.num(v)
            case ir.FluentVal(fluent=f, args=args):
                key = tuple(self.value(a, env, ostate, time) for a in args)
                if f.sort == ir.NUMBER:
                    return Lin.var(("fl", f.name, key))
                return dict(dict(ostate)[f.name])[key]
            case ir.Add(left=l, right=r):
                return self.value(l, env, ostate, time) + self.value(r, env, ostate, time)
            case ir.Neg(arg=a):
                return -self.value(a, env, ostate, time)
            case ir.Mul(left=l, right=r):
                a, b = self.value(l, env, ostate, time), self.value(r, env, ostate, time)
                if a.is_const:
                    return b.scale(a.const)
                if b.is_const:
                    return a.scale(b.const)
                raise CompileError("non-linear product", t.span)
            case ir.Div(left=l, right=r):
                a, b = self.value(l, env, ostate, time), self.value(r, env, ostate, time)
                if not b.is_const or b.const == 0:
                    raise CompileError("division by zero or by an unknown", t.span)
                return a.scale(1 / b.const)
        raise AssertionError(t)  # pragma: no cover

    def ground_vars(self, node, env):
        unbound = [v for v in _free(node) if v not in env and v.sort != ir.NUMBER]
        unbound = list(dict.fromkeys(unbound))
        for vals in product(*(self.model.domain(v.sort) for v in unbound)):
            yield {**env, **dict(zip(unbound, vals))}

    def match(self, t, val, env, ostate):
        if isinstance(t, ir.VarRef) and t.var not in env:
            return {**env, t.var: val.const if isinstance(val, Lin) and val.is_const else val}
        if isinstance(t, ir.Ctor):
            if not isinstance(val, ir.Obj) or val.name != t.name or len(val.args) != len(t.args):
                return None
            for a, v in zip(t.args, val.args):
                env = self.match(a, v, env, ostate)
                if env is None:
                    return None
            return env
        mine = self.value(t, env, ostate)
        if isinstance(mine, ir.Obj) or isinstance(val, ir.Obj):
            return env if mine == val else None
        other = val if isinstance(val, Lin) else Lin.num(val)
        if mine.is_const:
            return env if mine.const == other.const else None
        return ("constraint", env, constraint(mine, "=", other))

    # ------------------------------------------------------------------ formulas (partial evaluation)
    def holds(self, f, env, ostate, time: Lin | None = None):
        """(bindings, residual) for every way f can hold; the residual is what the MILP must enforce."""
        try:
            yield from self._holds(f, env, ostate, time)
        except _Undefined:
            return

    def _holds(self, f, env, ostate, time):
        match f:
            case ir.TrueF():
                yield env, TRUE
            case ir.FalseF():
                return
            case ir.Atom(symbol=ir.Relation() as rel, args=args):
                for row in rel.rows:
                    m = self.match_row(args, row, env, ostate, time)
                    if m is not None:
                        yield m
            case ir.Atom(symbol=ir.Fluent() as fl, args=args):
                for env2 in self.ground_vars(f, env):
                    key = tuple(self.value(a, env2, ostate, time) for a in args)
                    yield env2, RLit(fl.name, key, True)
            case ir.NotF(arg=ir.Atom(symbol=ir.Fluent() as fl, args=args)):
                for env2 in self.ground_vars(f, env):
                    key = tuple(self.value(a, env2, ostate, time) for a in args)
                    yield env2, RLit(fl.name, key, False)
            case ir.NotF(arg=ir.Atom(symbol=ir.Relation()) as a):
                for env2 in self.ground_vars(a, env):
                    alts = list(self._holds(a, env2, ostate, time))
                    yield env2, r_and([_negate(g) for _, g in alts])
            case ir.NotF(arg=ir.Exists() as q):
                yield from self.none_of(q, env, ostate, time)
            case ir.Eq(left=l, right=r, negated=neg):
                lf, rf = not (_free(l) <= env.keys()), not (_free(r) <= env.keys())
                if not neg and lf != rf:
                    pattern, other = (l, r) if lf else (r, l)
                    m = self.match(pattern, self.value(other, env, ostate, time), env, ostate)
                    if isinstance(m, tuple):
                        yield m[1], RLin(*m[2])
                    elif m is not None:
                        yield m, TRUE
                    return
                for env2 in self.ground_vars(f, env):
                    if (self.value(l, env2, ostate, time) == self.value(r, env2, ostate, time)) != neg:
                        yield env2, TRUE
            case ir.NotF(arg=ir.Eq(left=l, right=r, negated=neg) as e):
                for env2 in self.ground_vars(e, env):
                    try:
                        same = self.value(l, env2, ostate, time) == self.value(r, env2, ostate, time)
                    except _Undefined:
                        yield env2, TRUE  # the atom fails, so its negation holds
                        continue
                    if same == neg:
                        yield env2, TRUE
            case ir.NotF(arg=ir.Cmp(op=op, left=l, right=r) as c):
                yield from self.compare(c, COMPLEMENT[op], l, r, env, ostate, time, undefined=True)
            case ir.Cmp(op=op, left=l, right=r):
                yield from self.compare(f, op, l, r, env, ostate, time, undefined=False)
            case ir.AndF(args=args):
                yield from self.conj(args, 0, env, ostate, time, [])
            case ir.OrF(args=args):
                for a in args:
                    yield from self._holds(a, env, ostate, time)
            case ir.Exists(vars=vs, body=b):
                inner = {k: v for k, v in env.items() if k not in vs}
                for v in vs:
                    if v.role == "real":
                        inner[v] = self.register(v, f)
                yield from self._holds(b, inner, ostate, time)
            case _:
                raise AssertionError(f)  # pragma: no cover

    def compare(self, node, op, l, r, env, ostate, time, undefined: bool):
        for env2 in self.ground_vars(node, env):
            try:
                c = constraint(self.value(l, env2, ostate, time), op, self.value(r, env2, ostate, time))
            except _Undefined:
                if undefined:
                    yield env2, TRUE
                continue
            truth = ground_truth(c)
            if truth is None:
                yield env2, RLin(*c)
            elif truth:
                yield env2, TRUE

    def match_row(self, args, row, env, ostate, time):
        guards = []
        for t, v in zip(args, row):
            m = self.match(t, v, env, ostate)
            if m is None:
                return None
            if isinstance(m, tuple):
                _, env, c = m
                guards.append(RLin(*c))
            else:
                env = m
        return env, r_and(guards)

    def conj(self, args, i, env, ostate, time, acc):
        if i == len(args):
            yield env, r_and(acc)
            return
        for env2, g in self._holds(args[i], env, ostate, time):
            if g != FALSE:
                yield from self.conj(args, i + 1, env2, ostate, time, acc + [g])

    def none_of(self, q: ir.Exists, env, ostate, time):
        """`not some vs (body)`: one residual per binding of q's free variables (memoised: preconditions such
        as `not some l, l' (going(l, l'))` are met at every step and have (locations)^2 cases)."""
        try:
            free = tuple((id(v), env[v]) for v in _free(q) if v in env)
            timed = any(isinstance(val, _TimeSym) for _, val in free)
            key = ("none_of", id(q), free, ostate, time if timed else None)
            hash(key)
        except TypeError:
            yield from self._none_of(q, env, ostate, time)
            return
        if key not in self.memo:
            self.memo[key] = [({k: v for k, v in env0.items() if k not in env or env[k] is not v}, g)
                              for env0, g in self._none_of(q, env, ostate, time)]
        for delta, g in self.memo[key]:
            yield {**env, **delta}, g

    def _none_of(self, q: ir.Exists, env, ostate, time):
        if any(v.role == "real" for v in q.vars):
            raise CompileError("a universal quantifier (or `not some`) over a real-valued variable is not supported", q.span)
        parts = list(q.body.args) if isinstance(q.body, ir.AndF) else [q.body]
        guard = tuple(p for p in parts if isinstance(p, ir.Atom) and isinstance(p.symbol, ir.Relation))
        rest = ir.AndF(tuple(p for p in parts if p not in guard), q.span)
        negated = nnf(rest, False)
        for env0 in self.ground_vars(q, env):
            inner = {k: v for k, v in env0.items() if k not in q.vars}
            cases = []
            for env1, g in self.conj(guard, 0, inner, ostate, time, []):
                if g != TRUE:
                    raise CompileError("a universally quantified relation atom over unknown numbers", q.span)
                for env2 in self.ground_vars(rest, env1):
                    cases.append(r_or([g2 for _, g2 in self._holds(negated, env2, ostate, time)]))
            yield env0, r_and(cases)

    # ------------------------------------------------------------------ checks
    def check_eps_acyclic(self) -> None:
        color = [0] * len(self.nodes)
        for start in range(len(self.nodes)):
            if color[start]:
                continue
            stack = [(start, iter(self.nodes[start].eps))]
            color[start] = 1
            while stack:
                n, it = stack[-1]
                e = next(it, None)
                if e is None:
                    color[n] = 2
                    stack.pop()
                    continue
                if color[e.dst] == 1:
                    stack = self.configs[e.dst][0]
                    span = e.span or (getattr(stack[0], "span", None) if stack else None)
                    raise CompileError("a loop or recursion can repeat without performing any action; "
                                       "the compiler needs every cycle of the program to perform an action", span,
                                       hint="the interpreter can run it; for the compiler, let every repetition act")
                if color[e.dst] == 0:
                    color[e.dst] = 1
                    stack.append((e.dst, iter(self.nodes[e.dst].eps)))


@dataclass(frozen=True)
class _Reg:
    var: ir.Var
    site: int
    alternate: bool = False

    def __repr__(self) -> str:
        return f"{self.var.name}#{self.site % 10007}"


class _TimeSym:
    """Stands for an action's own time argument inside its precondition and effects."""

    def __eq__(self, other):
        return isinstance(other, _TimeSym)

    def __hash__(self):
        return 17


_MISSING = object()


def _edge_constants(nodes: list[Node]) -> set:
    """The sizes of the linear expressions the MILP will see (`a(1 + 1 + ... + 1)` has time 10, though
    its largest literal is 1): each one's constant plus its coefficients, so the model's time bound
    covers every time a program can state."""
    out = set()

    def add(lin: Lin) -> None:
        out.add(abs(lin.const) + sum(abs(c) for c in lin.coeffs.values()))

    def walk(r) -> None:
        if isinstance(r, RLin):
            add(r.lin)
        elif isinstance(r, (RAnd, ROr)):
            for a in r.args:
                walk(a)

    for n in nodes:
        for e in (*n.eps, *n.acts):
            walk(e.guard)
            for _, v in e.binds:
                add(v)
            if isinstance(e, ActEdge):
                add(e.time)
    return out


def _simplify_static(nodes: list[Node], effects: dict, model: ir.Model, deadline: Deadline = NO_DEADLINE) -> None:
    """Decide the literals of fluent instances that no ground action changes (they keep their initial
    values in every execution: `not some l, l' (going(l, l'))` leaves only the pairs the robot can
    travel between), and drop the edges whose guard becomes false."""
    changed = {g for eff in effects.values() for g in (*eff.adds, *eff.dels)}
    memo: dict[int, tuple] = {}

    def simplify(r):
        hit = memo.get(id(r))
        if hit is not None and hit[0] is r:
            return hit[1]
        match r:
            case RLit(fluent=f, key=key, positive=pos) if (f, key) not in changed:
                fl = model.fluents[f]
                out = TRUE if bool(fl.initial.get(key, fl.default)) == pos else FALSE
            case RAnd(args=args):
                out = r_and([simplify(a) for a in args])
            case ROr(args=args):
                out = r_or([simplify(a) for a in args])
            case _:
                out = r
        memo[id(r)] = (r, out)
        return out

    for n in nodes:
        deadline.check("grounding")
        for e in (*n.eps, *n.acts):
            e.guard = simplify(e.guard)
        n.eps = [e for e in n.eps if e.guard != FALSE]
        n.acts = [e for e in n.acts if e.guard != FALSE]


def _negate(g):
    if g == TRUE:
        return FALSE
    if isinstance(g, RLit):
        return RLit(g.fluent, g.key, not g.positive)
    if isinstance(g, RLin):
        comp = {"<=": None, "<": None, "=": "!=", "!=": "="}
        if g.op in ("=", "!="):
            return RLin(g.lin, comp[g.op])
        return RLin(-g.lin, "<" if g.op == "<=" else "<=")
    if isinstance(g, RAnd):
        return r_or([_negate(a) for a in g.args])
    return r_and([_negate(a) for a in g.args])


def _lin_regs(lin: Lin) -> set:
    return {s for s in lin.coeffs if isinstance(s, _Reg)}


def _reads(r) -> set:
    if isinstance(r, RLin):
        return _lin_regs(r.lin)
    if isinstance(r, (RAnd, ROr)):
        return set().union(*(_reads(a) for a in r.args)) if r.args else set()
    return set()


def _liveness(nodes: list[Node]) -> None:
    """Node.registers := the registers live there: read on some way on before anything rebinds them.
    Only live registers are carried from one step to the next."""
    uses, defs = {}, {}
    for n in nodes:
        for e in n.eps:
            uses[id(e)] = _reads(e.guard) | set().union(*(_lin_regs(v) for _, v in e.binds)) if e.binds else _reads(e.guard)
            defs[id(e)] = {r for r, _ in e.binds} | set(e.fresh)
        for e in n.acts:
            uses[id(e)] = _reads(e.guard) | _lin_regs(e.time)
            defs[id(e)] = set()
    live = {n.index: set() for n in nodes}
    changed = True
    while changed:
        changed = False
        for n in reversed(nodes):
            new = set()
            for e in (*n.eps, *n.acts):
                new |= uses[id(e)] | (live[e.dst] - defs[id(e)])
            if new != live[n.index]:
                live[n.index] = new
                changed = True
    for n in nodes:
        n.registers = frozenset(live[n.index])


def _is_tail(rest) -> bool:
    """Nothing of the caller follows the call but a return: the caller's bindings are dead."""
    return rest is None or (isinstance(rest[0], tuple) and rest[0][0] == "restore")


def _restore(env, rest):
    """Push a return frame, unless the call is in tail position."""
    return rest if _is_tail(rest) else (("restore", env), rest)


def recursive_calls(model: ir.Model) -> frozenset[int]:
    """The calls (by id) on a cycle of the call graph: in a procedure that the callee reaches."""
    calls = {p.name: [x for x in _walk(p.body) if isinstance(x, ir.Call)] for p in model.procs.values()}
    reach: dict[str, set[str]] = {}

    def reached(name: str) -> set[str]:
        if name not in reach:
            reach[name] = seen = {name}
            stack = [name]
            while stack:
                for c in calls.get(stack.pop(), ()):
                    if c.proc.name not in seen:
                        seen.add(c.proc.name)
                        stack.append(c.proc.name)
        return reach[name]

    return frozenset(id(c) for caller, cs in calls.items() for c in cs if caller in reached(c.proc.name))


def linear_params(model: ir.Model) -> frozenset[tuple[str, ir.Var]]:
    """(procedure, numeric parameter) pairs whose value only flows, through sums and constant factors,
    into action times and into arguments of calls for such parameters: a constant there decides no test,
    so it may as well be a register. The greatest such set."""
    uses = {p.name: list(_uses(p.body, None)) for p in model.procs.values()}
    linear = {(p.name, v) for p in model.procs.values() for v in p.params if v.sort == ir.NUMBER}

    def fine(ctx) -> bool:
        return ctx == "time" or (ctx is not None and (ctx[0], model.procs[ctx[0]].params[ctx[1]]) in linear)

    changed = True
    while changed:
        changed = False
        for proc, var in sorted(linear, key=lambda pv: (pv[0], pv[1].name)):
            if any(v is var and not fine(ctx) for v, ctx in uses[proc]):
                linear.discard((proc, var))
                changed = True
    return frozenset(linear)


def _uses(node, ctx):
    """(variable, context) for every variable reference: context "time" inside an action's time,
    (procedure, i) inside the i-th argument of a call, None elsewhere (also under a function, a
    fluent or a constructor, which need the value itself)."""
    if isinstance(node, ir.VarRef):
        yield node.var, ctx
        return
    if isinstance(node, (ir.Relation, ir.Function, ir.Fluent, ir.Action, ir.Proc, ir.Var, ir.Obj)):
        return
    if isinstance(node, ir.Act):
        yield from _uses(node.args, None)
        yield from _uses(node.time, "time")
        return
    if isinstance(node, ir.Call):
        for i, a in enumerate(node.args):
            yield from _uses(a, (node.proc.name, i))
        return
    if isinstance(node, tuple):
        for x in node:
            yield from _uses(x, ctx)
        return
    if isinstance(node, (ir.Mul, ir.Div)):  # linear in a factor only when the other one is a number
        yield from _uses(node.left, ctx if isinstance(node.right, ir.Num) else None)
        yield from _uses(node.right, ctx if isinstance(node, ir.Mul) and isinstance(node.left, ir.Num) else None)
        return
    inner = ctx if isinstance(node, (ir.Add, ir.Neg)) else None
    if hasattr(node, "__dataclass_fields__"):
        for name in node.__dataclass_fields__:
            if name != "span":
                yield from _uses(getattr(node, name), inner)


def _stack_key(stack):
    out = []
    while stack is not None:
        item, stack = stack
        out.append(("restore", _freeze(item[1])) if isinstance(item, tuple) else id(item))
    return tuple(out)


def _envs(stack, env):
    yield env
    while stack is not None:
        item, stack = stack
        if isinstance(item, tuple):
            yield item[1]


def _label(stack) -> str:
    if stack is None:
        return "end"
    item = stack[0]
    if isinstance(item, tuple):
        return "return"
    span = getattr(item, "span", None)
    return f"{type(item).__name__.lower()}@{span}" if span else type(item).__name__.lower()


def _walk(node):
    yield node
    if isinstance(node, (ir.Relation, ir.Function, ir.Fluent, ir.Action, ir.Proc, ir.Var, ir.Obj)):
        return
    if isinstance(node, tuple):
        for x in node:
            yield from _walk(x)
        return
    if hasattr(node, "__dataclass_fields__"):
        for name in node.__dataclass_fields__:
            if name != "span":
                yield from _walk(getattr(node, name))


_FREE: dict = {}


def _bindings(cond, env) -> tuple:
    """The objects and numbers the test's own variables (bound by it or by a pi, not parameters) are bound
    to, by name: which instance of the test an edge is."""
    out = []
    for v in dict.fromkeys(_free_vars(cond)):  # in the order the test mentions them
        val = env.get(v) if v.role != "param" else None
        if isinstance(val, Lin) and not val.coeffs:
            val = val.const
        if isinstance(val, (ir.Obj, Fraction)):
            out.append((v.name, val))
    return tuple(out)


def _free(node) -> frozenset:
    key = id(node)
    hit = _FREE.get(key)
    if hit is None or hit[0] is not node:
        hit = _FREE[key] = (node, frozenset(_free_vars(node)))
    return hit[1]


def _free_vars(node, bound=frozenset()):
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
            yield from _free_vars(x, bound)
        return
    if hasattr(node, "__dataclass_fields__"):
        for name in node.__dataclass_fields__:
            if name != "span":
                yield from _free_vars(getattr(node, name), bound)


def _numbers(model: ir.Model):
    yield model.start
    for r in model.relations.values():
        for row in r.rows:
            yield from (v for v in row if isinstance(v, Fraction))
    for f in model.functions.values():
        yield from (v for v in f.table.values() if isinstance(v, Fraction))
    for fl in model.fluents.values():
        if fl.sort == ir.NUMBER:
            yield from (v for v in fl.initial.values())
            if fl.default is not None:
                yield fl.default
    stack = [model.main] + [p.body for p in model.procs.values()] + [a.poss for a in model.actions.values()]
    stack += [e.value for f in model.fluents.values() for e in f.effects if e.value is not None]
    for root in stack:
        for x in _walk(root):
            if isinstance(x, ir.Num):
                yield x.value
