"""Ground the program into a finite control automaton: the form the MILP encoding unrolls.

In: an `ir.Model`. Out: an `Automaton` whose nodes are program positions (continuation, object
bindings, numeric registers in scope, and the values of the finite-sorted functional fluents) and
whose edges are
  - `Eps`: a move without an action, guarded by a residual formula (what is left of a test once
    everything static -- relations, functions, object bindings -- is evaluated),
  - `ActEdge`: a ground action at a linear time, guarded by the residual of its precondition,
  - final edges (`Node.final`): the program may end here.
Residual formulas mention only relational-fluent literals and linear constraints over `now`,
numeric registers (real-valued pi variables and numeric parameters) and numeric fluents (the IR
and its symbols: compiler/semantics/automaton.py). Tests and preconditions are evaluated by the
evaluator the interpreter uses (compiler/semantics/evaluate.py), over what grounding knows of a
state (`GroundState`). `ground` then runs the passes simplify.py (static literals decided),
dead_ends.py (the ways that cannot end dropped) and liveness.py (the registers live at each state).

Procedure calls in tail position become jumps (so tail recursion is finite); other calls push a
return frame. A return stack of at most MAX_RETURN_FRAMES frames is grounded whatever its depth
costs; a deeper one only within the horizon (`ground(horizon=H)`): each frame stands for the actions
its caller performs before the call and after it (passes/horizon.py, `actions_before_calls` and
`fewest_actions`), and a control state whose stack needs more than H actions is left out (the
automaton then holds every execution of at most H actions: `Automaton.within`). Refused: a deeper
stack without a horizon, inside a concurrent program, or of more than MAX_RETURN_FRAMES frames that
stand for no action (no horizon bounds those); and a grounding beyond the node limit.
A numeric argument is a constant of the control state when it is one, except where it changes along
a tail recursion: there (`proc q(T) a(T); {nil | q(T + 4)} endproc`, called as `q(0)`) it is a
register, for parameters whose value only flows into action times and such parameters
(`linear_params`) at once, for the others (which tests decide on: `countdown(n - 1)` under
`if n > 0`) after MAX_UNROLLED_VALUES constants, so that a recursion that ends stays unrolled and
one that does not stays finite.

ConGolog's concurrency (`||`, `>>`, `||*`, `prioritized_interrupts`) is grounded as the product of
the branches' positions, explored where reachable, with the interpreter's rules for a step and for
Final (runtime/semantics.py); see "concurrency" below and docs/encoding.md, section 1e.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction
from functools import partial
from itertools import count, product
from typing import NamedTuple

from tgolc.compiler.deadline import NO_DEADLINE, Deadline
from tgolc.compiler.errors import CompileError
from tgolc.compiler.passes.dead_ends import without_dead_ends
from tgolc.compiler.passes.horizon import INF, actions_before_calls, fewest_actions, fewest_in
from tgolc.compiler.passes.liveness import live_registers
from tgolc.compiler.passes.numargs import known_numeric_arguments, refuse_numeric_arguments, shown_action
from tgolc.compiler.passes.simplify import static_literals
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import (
    NOW,
    TIME,
    TRUE,
    ActEdge,
    Automaton,
    Effects,
    Eps,
    FluentSymbol,
    GroundAction,
    Node,
    RAnd,
    Register,
    RLin,
    RLit,
    ROr,
    TimeSymbol,
    edge_constants,
    is_false,
    is_true,
    pi_site,
    r_and,
    r_constraint,
    r_not,
    r_or,
    residual_symbols,
    substitute,
    substitute_residual,
)
from tgolc.compiler.semantics.evaluate import Env, Evaluator, free_vars, walk
from tgolc.compiler.semantics.linear import Lin
from tgolc.compiler.semantics.tables import Undefined

MAX_RETURN_FRAMES = 64  # return frames grounded whatever the horizon (deeper: within it), and frames that stand for no action
MAX_EFFECT_CASES = 6  # conditional effects of one ground action that read the state: 2^6 edges at most
MAX_UNROLLED_VALUES = 64  # constants one tail-recursive call gives a parameter before it becomes a register


def ground(model: ir.Model, max_nodes: int = 200_000, deadline: Deadline = NO_DEADLINE,
           world: dict | None = None, horizon: int | None = None) -> Automaton:
    """The automaton, its static literals decided (passes/simplify.py), its dead ends dropped
    (passes/dead_ends.py) and its live registers computed (passes/liveness.py). `world`: the exogenous actions that happened (`world_actions`),
    whose effects count among what may change a fluent. `horizon`: the most actions of the executions that
    matter, by which return stacks deeper than MAX_RETURN_FRAMES are cut (None: such a stack is refused)."""
    refuse_numeric_arguments(model)
    grounder = _Grounder(model, max_nodes, deadline, horizon)
    aut = grounder.run()
    for ga, (_, effects) in (world or {}).items():
        aut.effects.setdefault(ga, effects)
    aut = live_registers(without_dead_ends(static_literals(aut, deadline)))
    constants = sorted(_magnitudes(_numbers(model)) | edge_constants(aut.nodes))
    return Automaton(aut.model, aut.nodes, aut.root, aut.effects, aut.registers, constants,
                     within=horizon if grounder.cut else None, ids_kept=True)


def objective_lin(model: ir.Model, obj: ir.Objective) -> Lin:
    """The objective's expression as a Lin over `now` and numeric-fluent symbols (the encoders' form).
    An undefined function entry or an object-valued fluent has no number: refused at the objective."""
    try:
        return _Grounder(model, max_nodes=0).value(obj.expr, {}, GroundState((), None))
    except (Undefined, KeyError):
        raise CompileError("an objective may use numbers, numeric fluents and `now` only", obj.span) from None


def world_actions(model: ir.Model, steps) -> dict | None:
    """The exogenous actions among `steps` (objects with .name and .args as text) as the world performed
    them: GroundAction -> (the residual of its precondition over the pre-state and TIME, its Effects);
    None when one reads or sets an object-valued fluent or has a condition over the state (the prefix
    walk then gives way to the interpreter's search)."""
    g = _Grounder(model, max_nodes=0)
    objects = {str(o): o for o in model.objects}
    start = GroundState(g.initial_ostate())
    out = {}
    for step in steps:
        act = model.actions.get(step.name)
        if act is None or not act.exogenous:
            continue
        # the object state here is the initial one, not the one the prefix left: nothing may depend on it
        if _reads_object_fluent(act.poss, g) or any(_reads_object_fluent(e, g) for f in model.fluents.values()
                                                     for e in f.effects if e.action is act):
            return None
        ga = GroundAction(act, tuple(objects[a] for a in step.args))
        base, conditional = g.instantiate_effects(ga, act, start)
        if conditional or any(e.action is act for f in g.object_fluents for e in f.effects):
            return None
        pre = {**dict(zip(act.params, ga.args)), act.time: TIME}
        out[ga] = (r_or([r for _, r in g.holds(act.poss, pre, start)]), base)
    return out


_PLAIN = (ir.Obj, Register, Fraction, int)  # bindings whose equal values evaluate alike in every state (GroundState)


def _distinct_variables(pattern: tuple) -> tuple | None:
    """The variables of a pattern that is distinct variables only, else None."""
    if all(isinstance(t, ir.VarRef) for t in pattern) and len({t.var for t in pattern}) == len(pattern):
        return tuple(t.var for t in pattern)
    return None


def _reads_object_fluent(f: ir.Formula, g: _Grounder) -> bool:
    return any(isinstance(x, ir.FluentVal) and x.fluent in g.object_fluents for x in walk(f))


class GroundState(NamedTuple):
    """What grounding knows of a state: the values of the finite-sorted functional fluents; and, inside
    an action's precondition, its time (None: the symbol TIME). (A named tuple: immutable, and made
    for every test and action, cheaper to make than a frozen dataclass.)"""

    ostate: tuple
    time: Lin | None = None


def _freeze(env: dict) -> frozenset:
    return frozenset(env.items())


class _Grounder(Evaluator):
    """Grounding as a state of the shared evaluator (compiler/semantics/evaluate.py): objects known,
    numbers linear over NOW, TIME, registers and numeric-fluent symbols, residuals formulas."""

    error_class = CompileError
    TRUE = TRUE
    merge_disjuncts = False  # alternatives become guards of a disjunction (r_or) or edges: a repeat costs nothing

    def __init__(self, model: ir.Model, max_nodes: int, deadline: Deadline = NO_DEADLINE, horizon: int | None = None):
        super().__init__(model)
        self.max_nodes = max_nodes
        self.horizon = horizon
        self.cut = False  # a control state that an execution of more than `horizon` actions might reach was left out
        self.lower: tuple | None = None  # (fewest_actions, actions_before_calls), once a stack is deep
        # per continuation (by id, the stack kept alive): (its number, its return frames); and what it needs
        self.stack_ids: dict[int, tuple] = {}
        self.interned: dict[tuple, int] = {}
        self.frozen_envs: dict[int, tuple] = {}  # id(bindings) -> (bindings, frozen): `frozen`
        self.ostate_numbers: dict[tuple, int] = {}  # object state -> its number; and by id: `ostate_number`
        self.ostate_ids: dict[int, tuple] = {}
        self.ostates: dict[tuple, tuple] = {}  # object state -> the one tuple of it that actions give
        self.needs: dict[int, tuple] = {}
        self.deadline = deadline
        self.nodes: list[Node] = []
        self.index: dict[tuple, int] = {}
        self.configs: list[tuple] = []
        self.effects: dict[GroundAction, Effects] = {}
        self.registers: dict[object, str] = {}
        self.sites = count()  # program points that introduce registers, numbered as grounding meets them
        self.linear_params = linear_params(model)
        self.recursive_calls = recursive_calls(model)
        self.unrolled: dict[tuple[ir.Call, ir.Var], set] = {}  # (tail-recursive call, parameter) -> constants given
        self.nontail_recursion = False  # a recursive call not in tail position was grounded
        self.atomic: set[int] = set()  # ids of the edges without action that are a step (concurrency)
        self.deferred: dict[int, tuple] = {}  # id(edge) -> (edge, configs of the higher branches' locks)
        self.copies: dict[tuple, Register] = {}  # (register, k) -> its k-th copy for concurrent branches
        self.object_fluents = [f for f in model.fluents.values() if not f.relational and f.sort != ir.NUMBER]
        self.object_tables: dict[int, tuple] = {}  # id(object state) -> (it, fluent name -> its values by key)
        self.bound_terms: dict[int, tuple] = {}  # id(a register or number bound) -> (it, its term): `bound_value`
        self.register_objects: dict[tuple, Register] = {}  # (variable, site, alternate) -> its one Register
        self.symbols: dict[object, Lin] = {}  # symbol -> its term (`symbol`)
        self.now_term = self.symbol(NOW)  # (asked for at every `now`: NOW's hash is a Python call)
        # effects whose condition reads the state or the action's time: each case is an action edge of its own
        self.conditional = {id(e) for f in model.fluents.values() for e in f.effects
                            if not isinstance(e.when, ir.TrueF) and not self.static_formula(e.when, e.time)}
        for f in self.object_fluents:
            for e in f.effects:
                if id(e) in self.conditional:
                    raise CompileError(f"the compiler does not yet encode effect conditions over fluents or times on "
                                       f"an object-valued fluent (`when` on an effect of {f.name}); `tgolc interpret` "
                                       "runs it", e.span)

    def static_formula(self, f, time: ir.Var | None = None) -> bool:
        """Decided by the tables and the object state alone (no fluent, no `now`, not the action's time)."""
        return not any(isinstance(x, (ir.FluentVal, ir.Now)) or (isinstance(x, ir.Atom) and isinstance(x.symbol, ir.Fluent))
                       or (isinstance(x, ir.VarRef) and x.var is time) for x in walk(f))

    # ------------------------------------------------------------------ driver
    def initial_ostate(self) -> tuple:
        return tuple((f.name, tuple(sorted(((k, f.initial.get(k, f.default)) for k in product(
            *(self.model.domain(v.sort) for v in f.params))), key=str))) for f in self.object_fluents)

    def run(self) -> Automaton:
        root = self.node(((self.model.main, None), {}, self.initial_ostate()))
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
        self.resolve_priorities()
        return Automaton(self.model, self.nodes, root, self.effects, self.registers, [])

    def node(self, config) -> int | None:
        """The node of a configuration; None when it is left out (its return stack needs more actions
        than the horizon)."""
        stack, env, ostate = config
        sid, depth = (0, 0) if stack is None else _fold(stack, self.stack_ids, (0, 0), self.push_id)
        key = (sid, self.frozen(env), self.ostate_number(ostate))
        i = len(self.nodes)
        if depth <= MAX_RETURN_FRAMES:  # the common case: a new configuration is a node (one look-up)
            if self.index.setdefault(key, i) != i:
                return self.index[key]
        else:
            if key in self.index:
                return self.index[key]
            if self.beyond_horizon(stack):
                return None
            self.index[key] = i
        if i >= self.max_nodes:
            raise CompileError(f"grounding the program gives more than {self.max_nodes} control states", None,
                               hint=self.size_hint())
        self.nodes.append(Node(i, (), ostate, label=self.label(stack)))  # its registers: passes/liveness.py
        self.configs.append(config)
        return i

    def beyond_horizon(self, stack) -> bool:
        """Does a control state with this return stack (deeper than MAX_RETURN_FRAMES) need more actions
        than the horizon? Refused where no horizon bounds the stack."""
        needs = None if self.horizon is None else self.stack_needs(stack)
        if needs is None or needs[1] > MAX_RETURN_FRAMES:
            span = getattr(stack[0], "span", None) if stack else None
            if self.horizon is None:
                why = "without a horizon the compiler does not unroll a growing return stack"
            elif needs is None:
                why = "the compiler does not unroll a growing return stack inside a concurrent program"
            else:
                why = "with no action between the calls and their returns, so that no horizon bounds its return stack"
            raise CompileError(f"a procedure call that is not in tail position recurses more than {MAX_RETURN_FRAMES} "
                               f"levels deep {why}", span,
                               hint=f"at {_label(stack)}; make the recursive call the last statement of its procedure "
                                    "(tail recursion), let the procedure act around it, or use the interpreter")
        if needs[0] <= self.horizon:
            return False
        self.cut |= needs[0] != INF  # a state that can never end is on no execution: leaving it out loses nothing
        return True

    def stack_needs(self, stack) -> tuple[float, int] | None:
        """(the fewest actions of an execution through a control state with this continuation, the number of
        its return frames that stand for none); None inside a concurrent program. A return frame stands for
        the actions its caller performed before the call (`actions_before_calls`, found by the statement
        the caller goes on with, which follows the frame) and those it performs after it (its statements
        down to the next frame); the statements above the first frame are the running procedure's rest."""
        if self.lower is None:
            fewest = fewest_actions(self.model)
            self.lower = (fewest, actions_before_calls(self.model, fewest))
        summary = _fold(stack, self.needs, (0, 0, 0), self.push_needs)
        return None if summary is None else summary[:2]

    def push_needs(self, stack, below):
        """What `stack` needs, from what its rest needs: (fewest actions, frames that stand for none, fewest
        actions of its statements above its first frame), None inside a concurrent program."""
        item, rest = stack
        if below is None or isinstance(item, (_Frame, _End)):
            return None
        total, free, lead = below
        if isinstance(item, tuple):  # a return frame; its caller goes on with rest[0]
            fewest, before = self.lower
            charge = before.get(id(rest[0]), 0) if rest is not None else 0
            return total + charge, free + (charge + lead == 0), 0
        cost = self.memo("fewest", item, partial(fewest_in, item, self.lower[0]))
        return total + cost, free, lead + cost

    def config_key(self, config) -> tuple:
        stack, env, ostate = config
        return (self.stack_id(stack), self.frozen(env), self.ostate_number(ostate))

    def ostate_number(self, ostate: tuple) -> int:
        """A number per distinct object state, found by the tuple's id when it was seen (the tuple kept
        alive): hashing an object state hashes every value in it."""
        hit = self.ostate_ids.get(id(ostate))
        if hit is not None and hit[0] is ostate:
            return hit[1]
        number = self.ostate_numbers.setdefault(ostate, len(self.ostate_numbers))
        self.ostate_ids[id(ostate)] = (ostate, number)
        return number

    def frozen(self, env: dict) -> frozenset:
        """_freeze(env), once per bindings (by id, the bindings kept alive: never changed once made, and
        a move without bindings of its own passes its source's on)."""
        hit = self.frozen_envs.get(id(env))
        if hit is None:
            hit = self.frozen_envs[id(env)] = (env, _freeze(env))
        return hit[1]

    def stack_id(self, stack) -> int:
        """A number per distinct continuation, hash-consed: the key of a stack is its top item's and the
        number of its rest, so a deep return stack costs one step to key, not its depth."""
        return 0 if stack is None else _fold(stack, self.stack_ids, (0, 0), self.push_id)[0]

    def depth(self, stack) -> int:
        """The return frames on the stack (with those of its concurrent branches, the deepest one's)."""
        return 0 if stack is None else _fold(stack, self.stack_ids, (0, 0), self.push_id)[1]

    def push_id(self, stack, below: tuple[int, int]) -> tuple[int, int]:
        item = stack[0]
        if isinstance(item, tuple):
            key = ("restore", self.frozen(item[1]))
        elif isinstance(item, _Frame):
            key = ("frame", item.kind, id(item.node), item.lock, _freeze(item.env),
                   tuple(None if t is None else (self.stack_id(t[0]), _freeze(t[1])) for t in item.threads))
        elif isinstance(item, _End):
            key = ("end", self.stack_id(item.stack), _freeze(item.env))
        else:
            key = ("at", id(item))
        key = (key, below[0])
        sid = self.interned.get(key)
        if sid is None:
            sid = self.interned[key] = len(self.interned) + 1
        if isinstance(item, _Frame):  # a concurrent program's branches: the deepest one's frames count too
            inner = max((self.depth(t[0]) for t in item.threads if t is not None), default=0)
        else:
            inner = self.depth(item.stack) if isinstance(item, _End) else 0
        return sid, below[1] + isinstance(item, tuple) + inner

    def label(self, stack) -> str:
        """_label, once per program position (formatting a span builds a Path)."""
        if stack is None or isinstance(stack[0], tuple):
            return _label(stack)
        return self.memo("label", stack[0], lambda: _label(stack))

    def expand(self, n: int) -> list[int]:
        stack, env, ostate = self.configs[n]
        if stack is None:
            self.nodes[n].final = True
            return []
        return [dst for dst in (self.emit(n, m) for m in self.moves(self.configs[n])) if dst is not None]

    def emit(self, src: int, m: _Move) -> int | None:
        """The edge of a move, from node src; the index of its destination (None: left out, no edge)."""
        dst = self.node(m.config)
        if dst is None:
            return None
        if m.act is not None:
            ga, time = m.act
            edge = ActEdge(src, dst, ga, time, m.guard, m.span, effects=m.effects, scopes=(self.scope(src),))
            self.nodes[src].acts.append(edge)
        elif not is_false(m.guard):
            edge = Eps(src, dst, m.guard, m.binds, m.span, m.fresh, m.where)
            self.nodes[src].eps.append(edge)
            if m.atomic:
                self.atomic.add(id(edge))
            if m.unless:
                self.deferred[id(edge)] = (edge, m.unless)
        return dst

    def scope(self, n: int) -> tuple:
        """The pi and test variables bound to objects in node n's configuration (ActEdge.scopes)."""
        env = self.configs[n][1]
        return tuple((pi_site(v), str(x)) for v, x in env.items()
                     if isinstance(v, ir.Var) and v.role in ("enum", "bound") and isinstance(x, ir.Obj))

    def moves(self, config, finals: bool = False) -> list[_Move]:
        """The moves from a configuration (not final): each an edge of the automaton. With `finals`,
        only the moves that are no step (ConGolog's Final: no action, no test that reads the state)."""
        stack, env, ostate = config
        prog, rest = stack
        out: list[_Move] = []
        eps = lambda st, e, guard=TRUE, binds=(), span=None, where=(), atomic=False: out.append(
            _Move((st, e, ostate), guard, binds, span, where, atomic=atomic))
        match prog:  # the most frequent first (the cases are of distinct classes: their order is free)
            case ir.Act():
                if not finals:
                    out.extend(self.act(prog, rest, env, ostate))
            case ir.Call(proc=p, args=args):
                tail = _is_tail(rest)
                self.nontail_recursion |= not tail and prog in self.recursive_calls
                state = GroundState(ostate)
                for env2 in self.ground(prog, env):
                    try:
                        vals = [self.value(a, env2, state) for a in args]
                    except Undefined:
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
                    eps((p.body, _restore(env2, rest)), callee, TRUE, tuple(binds), prog.span)
            case ir.Seq(items=items):
                st = rest
                for item in reversed(items):
                    st = (item, st)
                eps(st, env)
            case ir.Test(cond=c):
                atomic = isinstance(prog, _Firing) or (not isinstance(prog, _Condition) and self.reads_state(c))
                if finals and atomic:
                    return out
                for env2, guard in self.holds(c, env, GroundState(ostate)):
                    eps(rest, env2, guard, span=prog.span, where=_bindings(self.test_vars(c), env2), atomic=atomic)
            case ("restore", saved):
                eps(rest, saved)
            case ir.Nil():
                eps(rest, env)
            case ir.Choice(items=items):
                for item in items:
                    eps((item, rest), env)
            case ir.If(cond=c, then=t, orelse=e):
                yes, no = self.tests(prog)
                eps((yes, (t, rest)), env)
                eps((no, (e, rest)), env)
            case ir.While(body=b):
                yes, no = self.tests(prog)
                eps((no, rest), env)
                eps((yes, (b, (prog, rest))), env)
            case ir.Star(body=b):
                eps(rest, env)
                eps((b, (prog, rest)), env)
            case ir.Pi(vars=vs):
                inner = {k: v for k, v in env.items() if k not in vs}
                for v in vs:
                    if v.role == "real":
                        inner[v] = self.register(v, prog)
                enum = [v for v in vs if v.role == "enum"]
                fresh = tuple(inner[v] for v in vs if v.role == "real")
                for vals in product(*(self.model.domain(v.sort) for v in enum)):
                    out.append(_Move(((prog.body, rest), {**inner, **dict(zip(enum, vals))}, ostate),
                                     span=prog.span, fresh=fresh))
            case ir.Conc(items=items) | ir.PConc(items=items):
                kind = ">>" if isinstance(prog, ir.PConc) else "||"
                eps((_Frame(kind, prog, tuple(((i, None), env) for i in items), env), rest), env)
            case ir.Interrupts(items=items):
                if not finals:  # while they run, the interrupts never end without a step (`stop` is one)
                    eps((_Frame("interrupts", prog, (None,) * len(items), env), rest), env)
            case ir.ConcStar(body=b):
                eps(rest, env)
                if not finals:  # p takes a step, then runs concurrently with a new `p ||*`
                    eps((_Frame("||", prog, (((b, None), env), ((prog, None), env)), env, lock=0), rest), env)
            case _End(stack=inner, env=inner_env):
                for m in self.moves((inner, inner_env, ostate), finals=True):
                    st, e2, _ = m.config
                    out.append(m.moved((rest, env, ostate) if st is None else ((_End(st, e2), rest), env, ostate)))
            case _Frame():
                out.extend(self.frame_moves(prog, rest, ostate, finals))
            case _:
                raise AssertionError(prog)  # pragma: no cover
        return out

    # ------------------------------------------------------------------ concurrency (ConGolog)
    # A running `||`, `>>`, `||*` or `prioritized_interrupts` is a _Frame on the stack, one thread
    # (continuation, bindings) per branch: the control state is the tuple of the branches' positions,
    # explored only where reachable (the product of their automata). A branch's *step* is one atomic
    # sequence of moves: the frame is *locked* on the branch (an edge without action), the branch
    # moves without a step, then takes its step (an action, a test that reads the state, an
    # interrupt's firing or `stop`), all in one situation, as the interpreter's closure does
    # (runtime/semantics.py). `>>` and the interrupts' priorities are guards on the edges that lock
    # a lower branch: that no higher branch can step there (`can_step`), computed once grounding
    # is done.
    def frame_moves(self, frame: _Frame, rest, ostate, finals: bool) -> list[_Move]:
        env = frame.env
        out: list[_Move] = []
        if frame.lock is not None:
            if finals:
                return out
            i = frame.lock
            stack, tenv = frame.threads[i]
            for m in self.moves((stack, tenv, ostate)):
                m = self.own_registers(frame, i, m)
                st, e2, o2 = m.config
                wrap = lambda c: ((frame.replace(i, (c[0], c[1]), lock=i), rest), env, c[2])
                if m.atomic:
                    after = frame.replace(i, None if st is None else (st, e2), lock=None)
                    out.append(m.moved(self.settle(after, rest, o2), wrap))
                elif st is not None:  # a branch that ends without a step has not stepped
                    out.append(m.moved(wrap(m.config), wrap))
            return out
        if frame.kind in ("||", ">>"):
            ending = rest if rest is None else (("restore", env), rest)
            for t in reversed(frame.threads):
                if t is not None:
                    ending = (_End(*t), ending)
            out.append(_Move((ending, env, ostate), span=frame.span))  # Final: every branch ends
            if finals:
                return out
            higher: list[tuple] = []
            for i, t in enumerate(frame.threads):
                if t is None:
                    continue
                locked = ((frame.replace(i, t, lock=i), rest), env, ostate)
                out.append(_Move(locked, span=frame.span, unless=tuple(higher) if frame.kind == ">>" else ()))
                higher.append(locked)
            return out
        if finals:
            return out
        higher = []
        for i, (interrupt, t) in enumerate(zip(frame.node.items, frame.threads)):
            fire = self.memo("fire", interrupt, partial(_firing, interrupt))
            entries = [] if t is None else [frame.replace(i, t, lock=i)]  # its body's step, or it ends and fires again
            entries.append(frame.replace(i, ((fire, None), env) if t is None else ((_End(*t), (fire, None)), env), lock=i))
            mine = []
            for f in entries:
                locked = ((f, rest), env, ostate)
                out.append(_Move(locked, span=interrupt.span, unless=tuple(higher)))
                mine.append(locked)
            higher.extend(mine)
        running = tuple(t for t in frame.threads if t is not None)
        after = self.settle(_Frame(">>", frame.node, running, env), rest, ostate)
        out.append(_Move(after, span=frame.span, atomic=True, unless=tuple(higher)))  # `stop`
        return out

    def settle(self, frame: _Frame, rest, ostate):
        """The configuration of an unlocked frame after a step: branches that have ended dropped,
        nested `||` frames of `||` flattened, a frame of one branch replaced by that branch (its
        continuation, then the frame's bindings). Interrupts keep one place per interrupt."""
        env = frame.env
        if frame.kind == "interrupts":
            return ((frame, rest), env, ostate)
        threads: list = []
        for t in frame.threads:
            if t is None:
                continue
            top = t[0][0]
            if frame.kind == "||" and t[0][1] is None and isinstance(top, _Frame) and top.kind == "||" and top.lock is None:
                threads.extend(x for x in top.threads if x is not None)
            else:
                threads.append(t)
        if len(threads) > MAX_THREADS:
            raise CompileError(f"a concurrent program runs more than {MAX_THREADS} branches at once: the compiler "
                               "needs a bound on the branches of `||*`", frame.span,
                               hint="the interpreter can run it; for the compiler, let each copy of the body end")
        if not threads:
            return (rest, env, ostate)
        if len(threads) == 1:
            (stack, tenv), = threads
            # the frame's bindings back after the branch, unless the branch's extend them (as after a
            # `pi`: the program's variables are distinct, so the extra ones are harmless)
            extends = all(k in tenv and tenv[k] == v for k, v in env.items())
            tail = rest if rest is None or extends else (("restore", env), rest)
            items = []
            while stack is not None:
                items.append(stack[0])
                stack = stack[1]
            for item in reversed(items):
                tail = (item, tail)
            return (tail, tenv, ostate)
        return ((_Frame(frame.kind, frame.node, tuple(threads), env), rest), env, ostate)

    def own_registers(self, frame: _Frame, i: int, m: _Move) -> _Move:
        """The move of branch i with the registers it (re)binds renamed where another branch, or what
        follows the frame, still holds them: two copies of one procedure or loop running at once
        (`pi x [...] ||*`) each get their own copy of its registers (`x#3`, `x#7`, ...)."""
        defined = {r for r, _ in m.binds} | set(m.fresh)
        if not defined:
            return m
        others = _registers_in(frame.env)
        for j, t in enumerate(frame.threads):
            if j != i and t is not None:
                others |= _registers_in(t[1]) | _stack_registers(t[0])
        clash = defined & others
        if not clash:
            return m
        mapping = {}
        for r in sorted(clash, key=repr):
            k = 0
            while True:
                k += 1
                copy = self.copies.get((r, k))
                if copy is None:
                    copy = self.copies[(r, k)] = Register(r.var, next(self.sites), r.alternate)
                    self.registers[copy] = f"{self.registers.get(r, r.var.name)}/{k}"
                if copy not in others and copy not in defined:
                    break
            mapping[r] = copy
        st, e2, o2 = m.config
        return replace(m, config=(_renamed_stack(st, mapping), _renamed(e2, mapping), o2),
                       binds=tuple((mapping.get(r, r), v) for r, v in m.binds),
                       fresh=tuple(mapping.get(r, r) for r in m.fresh))

    def resolve_priorities(self) -> None:
        """The guards of the edges that lock a lower-priority branch: no higher branch can step."""
        if not self.deferred:  # no guard changes (`emit` keeps no edge without action whose guard is false)
            return
        memo: dict[int, object] = {}
        for edge, _ in list(self.deferred.values()):
            self.guard_now(edge, memo)
        for node in self.nodes:
            node.eps = [e for e in node.eps if not is_false(e.guard)]

    def guard_now(self, e, memo: dict):
        """An edge's guard with its priority condition, computed on first use (a nested `>>`)."""
        pending = self.deferred.pop(id(e), None)
        if pending is not None:
            blocked = [self.can_step(self.index[self.config_key(c)], memo) for c in pending[1]]
            e.guard = r_and([e.guard, *(r_not(b) for b in blocked)])
        return e.guard

    def can_step(self, n: int, memo: dict):
        """The residual (over node n's state) under which the branch locked at n has a step: some
        way through its moves without a step to one (an action also needs its time >= now)."""
        if n in memo:
            return memo[n]
        node = self.nodes[n]
        parts = [r_and([self.guard_now(e, memo), r_constraint(Lin.var(NOW) - e.time, "<=")]) for e in node.acts]
        for e in node.eps:
            guard = self.guard_now(e, memo)
            if id(e) in self.atomic or is_false(guard):
                parts.append(guard)
                continue
            inner = self.can_step(e.dst, memo)
            if e.binds:
                inner = substitute_residual(inner, dict(e.binds).get)
            for reg in e.fresh:
                inner = _eliminate(inner, reg, e.span)
            parts.append(r_and([guard, inner]))
        memo[n] = r_or(parts)
        return memo[n]

    def reads_state(self, f) -> bool:
        """Does the formula read a fluent or `now`? Only such a test is a step of its own under
        concurrency (the interpreter's rule: runtime/semantics.py `reads_situation`)."""
        return self.memo("reads", f, lambda: not self.static_formula(f))

    def widen(self, call: ir.Call, param: ir.Var, val: Lin) -> bool:
        """Does a constant argument of this tail call become a register? Yes on a recursion, for a
        parameter that only flows into times (a constant decides nothing there) at once, else after
        MAX_UNROLLED_VALUES different constants (a recursion that tests it and does not end)."""
        if call not in self.recursive_calls:
            return False
        if (call.proc.name, param) in self.linear_params:
            return True
        seen = self.unrolled.setdefault((call, param), set())
        seen.add(val.const)
        return len(seen) > MAX_UNROLLED_VALUES

    def size_hint(self) -> str:
        if self.nontail_recursion:
            return ("a recursive call that is not in tail position multiplies the control states by its return "
                    "frames; make it the last statement of its procedure, or use the interpreter")
        return ("every control state holds the object bindings in scope and the values of the finite-sorted "
                "functional fluents, so many objects or fluent values multiply them; the interpreter can run "
                "the program")

    def test_vars(self, cond) -> tuple:
        """The variables a test mentions, in the order it mentions them (once per test, not per edge)."""
        return self.memo("test vars", cond, lambda: tuple(dict.fromkeys(free_vars(cond))))

    def tests(self, prog):
        return self.memo("tests", prog, lambda: (_Condition(prog.cond, prog.span),
                                                 _Condition(ir.NotF(prog.cond, prog.span), prog.span)))

    def register(self, var: ir.Var, site, alternate: bool = False) -> Register:
        """The register of a variable at a site (a pi, a quantifier or a call): the sites are numbered
        in the order grounding first meets them, so names and their order are the same in every run."""
        key = (var, self.memo("site", site, lambda: next(self.sites)), alternate)
        reg = self.register_objects.get(key)
        if reg is None:  # one object per register: bindings to it are then alike by identity (`bound_value`)
            reg = self.register_objects[key] = Register(*key)
            if reg not in self.registers:
                self.registers[reg] = f"{var.name}@{getattr(site, 'span', None)}"
        return reg

    # ------------------------------------------------------------------ actions
    def act(self, prog: ir.Act, rest, env, ostate) -> list[_Move]:
        out = []
        state = GroundState(ostate)
        act = prog.action
        numeric = self.memo("numeric params", act, lambda: any(p.sort == ir.NUMBER for p in act.params))
        for env2 in self.ground(prog, env):
            try:
                args = tuple([self.value(a, env2, state) for a in prog.args])
                time = self.value(prog.time, env2, state)
            except Undefined:
                continue
            if numeric:
                args = known_numeric_arguments(act, args, prog.span)
            ga = GroundAction(act, args)
            pre = dict(zip(act.params, args))
            pre[act.time] = TIME
            guard = r_or([g for _, g in self.holds(act.poss, pre, GroundState(ostate, time))])
            if is_false(guard):
                continue
            new_ostate = self.apply_object_effects(ga, act, state)
            base, conditional = self.instantiate_effects(ga, act, state)
            # the action's effects depend on the object state it is grounded in (a value, a pattern or a
            # condition may read an object-valued fluent): an edge whose effects are not the action's
            # (Automaton.effects, the first state's) carries its own, so every edge's effects are its own
            own = None if self.effects.setdefault(ga, base) == base else base
            for case, effects in self.effect_cases(base, conditional, ostate, time, prog.span):
                edge_guard = guard if is_true(case) else r_and([guard, case])  # (r_and would copy a large guard)
                if not is_false(edge_guard):
                    out.append(_Move((rest, env2, new_ostate), edge_guard, span=prog.span, atomic=True,
                                     act=(ga, time), effects=own if effects is None else effects))
        return out

    def effect_cases(self, base: Effects, conditional: list, ostate, time: Lin, span):
        """(guard, effects) per case of the conditions that read the state or the time: the edge of a
        case holds its guard and makes exactly the effects whose conditions hold (None: no condition,
        the action's effects as they are). The cases exclude one another and cover every state."""
        if not conditional:
            yield TRUE, None
            return
        if len(conditional) > MAX_EFFECT_CASES:
            raise CompileError(f"an action with more than {MAX_EFFECT_CASES} conditional effects that read the state "
                               f"(2^{len(conditional)} cases)", span, hint="`tgolc interpret` runs the program")
        state = GroundState(ostate, time)
        sides = []
        for e, env, effect in conditional:
            env = {**env, e.time: TIME}
            yes = r_or([g for _, g in self.holds(e.when, env, state)])
            no = r_or([g for _, g in self.holds(ir.NotF(e.when, e.span), env, state)])
            sides.append(((yes, effect), (no, None)))
        for choice in product(*sides):
            chosen = [eff for _, eff in choice if eff is not None]
            effects = Effects([*base.adds, *(g for kind, g in chosen if kind == "true")],
                              [*base.dels, *(g for kind, g in chosen if kind == "false")],
                              [*base.numeric, *(g for kind, g in chosen if kind == "value")])
            yield r_and([case for case, _ in choice]), effects

    def matches(self, e: ir.Effect, ga: GroundAction, state: GroundState):
        """The bindings of the fluent's parameters under which the effect applies to the ground action.
        A pattern of distinct variables (`after travel(i, j, t)`, the common case) binds them to the
        arguments as match_row would, without matching term by term."""
        plain = self.memo("plain pattern", e, lambda: _distinct_variables(e.pattern))
        if plain is not None:
            env = {v: a if type(a) is ir.Obj else self.binding(a) for v, a in zip(plain, ga.args)}
            return self.ground_vars(e.fluent.params, env)
        m = self.match_row(e.pattern, ga.args, {}, state)
        return () if m is None else self.ground_vars(e.fluent.params, m[0])

    def effects_of(self, act: ir.Action) -> dict[ir.Fluent, list[ir.Effect]]:
        """The effects of an action, per fluent (in the model's order) that has any."""
        return self.memo("effects of", act, lambda: {fl: mine for fl in self.model.fluents.values()
                                                     if (mine := [e for e in fl.effects if e.action is act])})

    def apply_object_effects(self, ga, act, state: GroundState) -> tuple:
        """The object state after the ground action in `state` (whose time is not read)."""
        out = []
        ostate = state.ostate
        effects = self.effects_of(act)
        for entry, fl in zip(ostate, self.object_fluents):
            if fl not in effects:  # its table as it is (a table is kept sorted)
                out.append(entry)
                continue
            name, table = entry
            table = dict(table)
            new = {}
            for e in effects[fl]:
                for env in self.matches(e, ga, state):
                    decided = self.decided(e.when, env, ostate)
                    if decided is None:  # over a numeric argument that depends on unknowns (passes/numargs.py)
                        raise CompileError(f"the compiler does not yet encode effect conditions over numeric arguments "
                                           f"that depend on unknowns on an object-valued fluent (`when` on an effect "
                                           f"of {fl.name}, for {shown_action(ga)}); `tgolc interpret` runs it", e.span)
                    if not decided:
                        continue
                    key = tuple([env[v] for v in fl.params])
                    val = self.value(e.value, {**env, e.time: TIME}, state)
                    if not isinstance(val, ir.Obj):
                        raise CompileError(f"the new value of {fl.name} must be an object known when the action is chosen", e.span)
                    if key in new and new[key] != val:
                        raise CompileError(f"two effects give {fl.name} different values after {ga}", e.span)
                    new[key] = val
            if new.keys() <= table.keys():  # values changed in place: the table stays in its (sorted) order
                table.update(new)
                out.append((name, tuple(table.items())))
            else:
                table.update(new)
                out.append((name, tuple(sorted(table.items(), key=str))))
        out = tuple(out)
        return self.ostates.setdefault(out, out)  # one tuple per object state: found by id (`ostate_number`)

    def instantiate_effects(self, ga, act, state: GroundState) -> tuple[Effects, list]:
        """The effects that always apply, and the instances of conditional ones (effect, bindings,
        (kind, what it makes)) whose conditions read the state or the time (`effect_cases`), in
        `state` (whose time is not read)."""
        eff = Effects([], [], [])
        conditional = []
        ostate = state.ostate
        for fl, effects in self.effects_of(act).items():
            if fl in self.object_fluents:
                continue
            for e in effects:
                for env in self.matches(e, ga, state):
                    # a condition over a numeric argument that depends on unknowns is decided per edge, as one over the state
                    decided = None if id(e) in self.conditional else self.decided(e.when, env, ostate)
                    if decided is False:
                        continue
                    key = tuple([env[v] for v in fl.params])
                    if e.kind == "value":
                        made = ("value", (fl.name, key, self.value(e.value, {**env, e.time: TIME}, state)))
                    else:
                        made = (e.kind, (fl.name, key))
                    if decided is None:
                        conditional.append((e, env, made))
                    elif e.kind == "true":
                        eff.adds.append(made[1])
                    elif e.kind == "false":
                        eff.dels.append(made[1])
                    else:
                        eff.numeric.append(made[1])
        return eff, conditional

    # ------------------------------------------------------------------ the state (evaluator hooks)
    def symbol(self, x) -> Lin:
        """The term of a symbol (`now`, TIME, a register, a numeric fluent's instance), one per symbol:
        terms are immutable, and a shared one keeps its hash."""
        lin = self.symbols.get(x)
        if lin is None:
            lin = self.symbols[x] = Lin.var(x)
        return lin

    def now(self, state: GroundState) -> Lin:
        return self.now_term

    def fluent_value(self, fluent: ir.Fluent, key: tuple, state: GroundState):
        if fluent.sort == ir.NUMBER:  # its term by (name, key): a FluentSymbol made and hashed once per instance
            lin = self.symbols.get((fluent.name, key))
            if lin is None:
                lin = self.symbols[(fluent.name, key)] = self.symbol(FluentSymbol(fluent.name, key))
            return lin
        ostate = state.ostate
        hit = self.object_tables.get(id(ostate))  # by id (the tuple kept alive): hashing an object state costs more
        if hit is None or hit[0] is not ostate:  # the object state as dictionaries, once per object state
            hit = self.object_tables[id(ostate)] = (ostate, {name: dict(table) for name, table in ostate})
        return hit[1][fluent.name][key]

    def fluent_atom(self, a: ir.Atom, env: Env, state: GroundState):
        try:
            if self.free_vars(a) <= env.keys():
                yield env, RLit(a.symbol.name, tuple(self.value(t, env, state) for t in a.args), True)
                return
            for env2 in self.ground(a, env):
                key = tuple(self.value(t, env2, state) for t in a.args)
                yield env2, RLit(a.symbol.name, key, True)
        except Undefined:
            return

    def fresh(self, var: ir.Var, site) -> Register:
        return self.register(var, site)

    def bound_value(self, val, state: GroundState):
        if type(val) is ir.Obj:  # the common case first
            return val
        if isinstance(val, TimeSymbol):
            return state.time if state.time is not None else self.symbol(TIME)
        # a register's or a number's term by the binding's id (kept alive with it): hashing a Register or a
        # Fraction is a Python call, a Fraction's a modular inverse
        hit = self.bound_terms.get(id(val))
        if hit is not None and hit[0] is val:
            return hit[1]
        if isinstance(val, Register):
            term = self.symbol(val)
        elif isinstance(val, (Fraction, int)):
            term = self.num(val)
        else:
            return val
        self.bound_terms[id(val)] = (val, term)
        return term

    def binding(self, val):
        return val.const if isinstance(val, Lin) and val.is_const else val

    def guard_atom(self, atom: ir.Atom) -> bool:
        return isinstance(atom.symbol, ir.Relation)  # a fluent's true tuples are not known here

    # ------------------------------------------------------------------ residuals: formulas
    def constrained(self, c):
        return RLin(*c)

    def constraints(self, cs: tuple):
        return r_and([RLin(*c) for c in cs])

    def both(self, a, b):
        return b if is_true(a) else a if is_true(b) else r_and((a, b))

    def conjunction(self, acc, parts: list):
        """`both` folded over the parts, in one r_and (it flattens and keeps the first of equal parts,
        so the result is the fold's)."""
        rest = [p for p in parts if not is_true(p)]
        if not is_true(acc):
            rest.insert(0, acc)
        return r_and(rest) if len(rest) > 1 else rest[0] if rest else TRUE

    def negation(self, alternatives: list, span):
        r = r_not(alternatives[0]) if len(alternatives) == 1 else r_and([r_not(g) for g in alternatives])
        return None if is_false(r) else r

    def every(self, cases, f, env0, state):
        r = r_and([r_or([g for _, g in self._holds(f, c, state)]) for c in cases])
        if not is_false(r):
            yield env0, r

    def conj(self, args, i: int, env, state: GroundState, acc):
        """A conjunction whose first conjuncts read neither the object state nor a real-valued
        quantifier's fresh register (`window(c, a, b) and not visited(c)` before a test on
        `dist(loc, c)`): the answers of those are the same in every control state that binds their
        variables alike, so they are enumerated once per binding (bindings and residual) and the
        rest of the conjunction runs on each, in the order the evaluator's own conj gives. Only
        bindings to objects, registers and numbers are a key (_PLAIN): the action's time (TIME) is the
        state's, and an equal linear term may list its symbols in another order."""
        k = self.memo("state-free prefix", args, lambda: self.state_free_prefix(args)) if i == 0 else 0
        if not k:  # (not a generator itself: the evaluator's conj is returned as it is)
            return super().conj(args, i, env, state, acc)
        free = self.memo("prefix vars", args, lambda: tuple(dict.fromkeys(v for a in args[:k] for v in self.free_vars(a))))
        key = tuple((v, env[v]) for v in free if v in env)
        if not all(isinstance(val, _PLAIN) for _, val in key):
            return super().conj(args, i, env, state, acc)
        return self.prefix_conj(args, k, key, env, state, acc)

    def prefix_conj(self, args, k: int, key: tuple, env, state: GroundState, acc):
        """conj with the answers of args[:k] cached under `key` (the bindings of their variables)."""
        cache = self.memo("prefix answers", args, dict)
        hit = cache.get(key)
        if hit is not None and hit[1].isdisjoint(env):
            frozen = self.frozen(env)
            for delta, r in hit[0]:
                env2 = {**env, **delta}
                # its frozen form from its parts' (disjoint): a union keeps their hashes (a Fraction's is slow)
                self.frozen_envs[id(env2)] = (env2, frozen | self.frozen(delta))
                yield from super().conj(args, k, env2, state, self.both(acc, r))
            return
        answers: list | None = []
        bound: set = set()
        n = len(env)
        for env2, r in super().conj(args[:k], 0, env, state, self.TRUE):
            if answers is not None:
                if list(env2)[:n] == list(env) and all(env2[x] is env[x] for x in env):
                    delta = {x: env2[x] for x in list(env2)[n:]}
                    answers.append((delta, r))
                    bound.update(delta)
                else:  # a quantifier rebound a variable of env: not a plain extension, not kept
                    answers = None
            yield from super().conj(args, k, env2, state, self.both(acc, r))
        if answers is not None:
            cache[key] = (answers, frozenset(bound))

    def state_free_prefix(self, args) -> int:
        """How many conjuncts of `args`, from the first, read no object-valued fluent and bind no
        real-valued variable (0 unless they enumerate a relation, or are two or more: caching less
        costs more than it saves)."""
        k = 0
        for a in args:
            if any((isinstance(x, ir.FluentVal) and x.fluent in self.object_fluents)
                   or (isinstance(x, (ir.Exists, ir.Forall)) and any(v.role == "real" for v in x.vars))
                   for x in walk(a)):
                break
            k += 1
        return k if k >= 2 or (k == 1 and isinstance(args[0], ir.Atom) and isinstance(args[0].symbol, ir.Relation)) else 0

    def none_of(self, q: ir.Exists, env, state: GroundState):
        """Memoised per binding of q's free variables, and per object state only when q reads an
        object-valued fluent (preconditions such as `not some l, l' (going(l, l'))` are met at every
        step and have (locations)^2 cases)."""
        free = tuple((v, env[v]) for v in self.free_vars(q) if v in env)
        timed = any(isinstance(val, TimeSymbol) for _, val in free)
        cache = self.memo("none_of cache", q, dict)
        reads_objects = self.memo("reads object fluents", q, lambda: any(
            isinstance(x, ir.FluentVal) and x.fluent in self.object_fluents for x in walk(q)))
        key = (free, state.ostate if reads_objects else None, state.time if timed else None)
        if key not in cache:
            cache[key] = [({k: v for k, v in env0.items() if k not in env or env[k] is not v}, g)
                          for env0, g in super().none_of(q, env, state)]
        for delta, g in cache[key]:
            yield {**env, **delta}, g

    def static_true(self, f, env, ostate) -> bool:
        return any(is_true(g) for _, g in self.holds(f, env, GroundState(ostate)))

    def decided(self, f, env, ostate) -> bool | None:
        """A condition the tables and the object state decide (no fluent, `now` or time in it): True or
        False, or None when it reads a numeric argument over unknowns (a residual over its registers)."""
        if isinstance(f, ir.TrueF):  # most effects have no condition
            return True
        found = [g for _, g in self.holds(f, env, GroundState(ostate))]
        if any(is_true(g) for g in found):
            return True
        return False if all(is_false(g) for g in found) else None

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


MAX_THREADS = 64  # branches of one concurrent program running at once (`||*` starts one per step)


@dataclass(slots=True, eq=False)  # never changed once made (`moved` makes another); not frozen: made per edge, cheaper
class _Move:
    """A move of grounding: an edge (an action when `act` is (action, time)) to `config`. `atomic`:
    it completes a step of a concurrent branch; `unless`: the configurations of the higher-priority
    branches' locks, none of which may have a step for this edge to be taken."""

    config: tuple
    guard: object = TRUE
    binds: tuple = ()
    span: object = None
    where: tuple = ()
    fresh: tuple = ()
    atomic: bool = False
    act: tuple | None = None
    effects: Effects | None = None  # an action's effects in this case of its conditional effects (None: as they are)
    unless: tuple = ()

    def moved(self, config, wrap=None) -> _Move:
        """This move with another destination, the priority configurations wrapped alike."""
        unless = tuple(wrap(c) for c in self.unless) if wrap is not None else self.unless
        return replace(self, config=config, unless=unless)


@dataclass(frozen=True, eq=False)
class _Frame:
    """A running `||`, `>>` (also the bodies left when interrupts stop), `||*` (as `||`) or
    `prioritized_interrupts` (`node`): per branch (per interrupt: None while its body does not run) a
    thread (continuation, bindings); `lock`: the branch taking a step, None between steps."""

    kind: str  # "||" | ">>" | "interrupts"
    node: object
    threads: tuple
    env: dict
    lock: int | None = None

    @property
    def span(self):
        return self.node.span

    def replace(self, i: int, thread, lock: int | None) -> _Frame:
        return _Frame(self.kind, self.node, self.threads[:i] + (thread,) + self.threads[i + 1:], self.env, lock)


@dataclass(frozen=True, eq=False)
class _End:
    """Run a thread to its end without a step (ConGolog's Final), then go on."""

    stack: tuple | None
    env: dict

    @property
    def span(self):
        return getattr(self.stack[0], "span", None) if self.stack else None


@dataclass(frozen=True)
class _Condition(ir.Test):
    """The test of an `if` or `while` condition: under concurrency not a step of its own, taken
    with the branch's next step (as the interpreter's ConGolog conditionals)."""


@dataclass(frozen=True)
class _Firing(ir.Test):
    """The test that fires an interrupt: always a step of its own, as in ConGolog."""


def _firing(interrupt: ir.Interrupt) -> ir.Prog:
    """`pi vars [?(cond); body]`: one firing of an interrupt."""
    guarded = ir.Seq((_Firing(interrupt.cond, interrupt.span), interrupt.body), interrupt.span)
    return ir.Pi(interrupt.vars, guarded, interrupt.span) if interrupt.vars else guarded


def _registers_in(env: dict) -> set:
    out = set()
    for v in env.values():
        if isinstance(v, Register):
            out.add(v)
        elif isinstance(v, Lin):
            out.update(k for k in v.coeffs if isinstance(k, Register))
    return out


def _stack_registers(stack) -> set:
    out: set = set()
    while stack is not None:
        item, stack = stack
        if isinstance(item, tuple):
            out |= _registers_in(item[1])
        elif isinstance(item, _End):
            out |= _registers_in(item.env) | _stack_registers(item.stack)
        elif isinstance(item, _Frame):
            out |= _registers_in(item.env)
            for t in item.threads:
                if t is not None:
                    out |= _registers_in(t[1]) | _stack_registers(t[0])
    return out


def _renamed(env: dict, mapping: dict) -> dict:
    out = {}
    for k, v in env.items():
        if isinstance(v, Register):
            v = mapping.get(v, v)
        elif isinstance(v, Lin) and any(r in mapping for r in v.coeffs):
            v = substitute(v, lambda r: Lin.var(mapping[r]) if r in mapping else None)
        out[k] = v
    return out


def _renamed_stack(stack, mapping: dict):
    items = []
    while stack is not None:
        item, stack = stack
        if isinstance(item, tuple):
            item = ("restore", _renamed(item[1], mapping))
        elif isinstance(item, _End):
            item = _End(_renamed_stack(item.stack, mapping), _renamed(item.env, mapping))
        elif isinstance(item, _Frame):
            threads = tuple(None if t is None else (_renamed_stack(t[0], mapping), _renamed(t[1], mapping))
                            for t in item.threads)
            item = _Frame(item.kind, item.node, threads, _renamed(item.env, mapping), item.lock)
        items.append(item)
    out = None
    for item in reversed(items):
        out = (item, out)
    return out


def _eliminate(r, reg, span):
    """A residual equivalent to `some reg (r)` over the reals (r's constraints on reg: equalities and
    inequalities in conjunctions, eliminated by substitution or Fourier-Motzkin); refused otherwise."""
    if reg not in residual_symbols(r):
        return r
    if isinstance(r, ROr):
        return r_or([_eliminate(a, reg, span) for a in r.args])
    parts = list(r.args) if isinstance(r, RAnd) else [r]
    keep, mine = [], []
    for p in parts:
        if reg not in residual_symbols(p):
            keep.append(p)
        elif isinstance(p, RLin) and p.op in ("<=", "<", "="):
            mine.append(p)
        else:
            raise CompileError("a branch of higher priority steps under a condition on a real-valued variable "
                               "that the compiler cannot decide in advance (a disjunction or `!=` over it): "
                               "the lower branch's turn could not be encoded exactly", span,
                               hint="give the variable's value by an equation, or use the interpreter")
    eq = next((p for p in mine if p.op == "="), None)
    if eq is not None:
        a = eq.lin.coeffs[reg]
        value = (eq.lin - Lin.var(reg).scale(a)).scale(Fraction(-1) / a)
        return r_and(keep + [substitute_residual(p, {reg: value}.get) for p in mine])
    lows, highs = [], []  # reg >= / > bound; reg <= / < bound
    for p in mine:
        a = p.lin.coeffs[reg]
        bound = (p.lin - Lin.var(reg).scale(a)).scale(Fraction(-1) / a)
        (highs if a > 0 else lows).append((bound, p.op == "<"))
    pairs = [r_constraint(lo - hi, "<" if s1 or s2 else "<=") for lo, s1 in lows for hi, s2 in highs]
    return r_and(keep + pairs)


def _is_tail(rest) -> bool:
    """Nothing of the caller follows the call but a return: the caller's bindings are dead."""
    return rest is None or (isinstance(rest[0], tuple) and rest[0][0] == "restore")


def _restore(env, rest):
    """Push a return frame, unless the call is in tail position."""
    return rest if _is_tail(rest) else (("restore", env), rest)


def recursive_calls(model: ir.Model) -> frozenset[ir.Call]:
    """The calls on a cycle of the call graph: in a procedure that the callee reaches."""
    calls = {p.name: [x for x in walk(p.body) if isinstance(x, ir.Call)] for p in model.procs.values()}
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

    return frozenset(c for caller, cs in calls.items() for c in cs if caller in reached(c.proc.name))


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


def _fold(stack, memo: dict, bottom, push):
    """push(stack, the value of its rest) from the bottom up (`bottom` below the last item), memoised per
    stack by id in `memo` (which keeps each stack alive): a continuation shares its rest with the one it
    came from, so a new one costs a step or two, whatever its depth."""
    pending = []
    value = bottom
    while stack is not None:
        hit = memo.get(id(stack))
        if hit is not None:
            value = hit[1]
            break
        pending.append(stack)
        stack = stack[1]
    for st in reversed(pending):
        value = push(st, value)
        memo[id(st)] = (st, value)
    return value


def _label(stack) -> str:
    if stack is None:
        return "end"
    item = stack[0]
    if isinstance(item, tuple):
        return "return"
    span = getattr(item, "span", None)
    return f"{type(item).__name__.lower()}@{span}" if span else type(item).__name__.lower()


def _bindings(variables, env) -> tuple:
    """The objects and numbers the test's own variables (bound by it or by a pi, not parameters; `variables`
    in the order the test mentions them) are bound to, by name: which instance of the test an edge is."""
    out = []
    for v in variables:
        val = env.get(v) if v.role != "param" else None
        if isinstance(val, Lin) and not val.coeffs:
            val = val.const
        if isinstance(val, (ir.Obj, Fraction)):
            out.append((v.name, val))
    return tuple(out)


def _magnitudes(numbers) -> set:
    """{abs(x) for x in numbers}, the whole ones taken as ints (a distance table has thousands, and a
    Fraction's abs and hash cost microseconds each)."""
    whole: set[int] = set()
    other = set()
    for x in numbers:
        if type(x) is Fraction and x.denominator == 1:
            whole.add(abs(x.numerator))
        else:
            other.add(abs(x))
    return other | {Fraction(n) for n in whole}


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
        for x in walk(root):
            if isinstance(x, ir.Num):
                yield x.value
