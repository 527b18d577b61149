"""The one operational semantics of temporal GOLOG (Reiter, KR'98), as its Prolog interpreter runs it.

A configuration is a program continuation, variable bindings and a situation. `successors` gives the
configurations one transition away, in the paper's search order (left branch of `|` first, `*` and
`while` try to stop first, relation tuples in source order, sorts in declaration order). Temporal
constraints are collected as exact linear constraints for the store. Formulas are evaluated the way
the paper's `holds` does (Lloyd-Topor, negation as failure under the closed world), with negation
pushed to the atoms so that it is exact also for linear constraints: by the evaluator the compiler's
grounding shares (compiler/semantics/evaluate.py), here over a situation.

The interpreter (search for executions) and the checker (search restricted to a given schedule)
both drive `Search`, so there is one semantics.
"""
from __future__ import annotations

import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property, partial
from itertools import product

from tgolc.compiler.errors import ExecutionError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.evaluate import Env, Evaluator, free_vars, walk
from tgolc.compiler.semantics.ir import GroundAction
from tgolc.compiler.semantics.linear import Lin, constraint, ground_truth
from tgolc.compiler.semantics.tables import Undefined  # a function outside its table: the atom is false
from tgolc.runtime.store import Store
from tgolc.runtime.trace import parse_number

Value = ir.Obj | Lin


class TimeUp(Exception):
    """The search's deadline passed (`--time-limit`)."""


@dataclass(frozen=True, eq=False)
class Situation:
    """do(action, parent) with the fluent values that hold in it (relational: set of true tuples)."""

    parent: Situation | None
    action: GroundAction | None
    values: dict  # fluent name -> frozenset of tuples | dict tuple -> value
    length: int
    start: Lin  # start(s): the time of the last action, or the start of S0

    @cached_property
    def state(self) -> tuple | None:
        """What the rest of a program can observe of this situation: its length (the `--max-steps`
        bound), start and fluent values, hashable; None when any of them is an unknown of the store
        (then the constraints on it matter too)."""
        if not self.start.is_const:
            return None
        values = []
        for name, v in self.values.items():
            if isinstance(v, frozenset):
                values.append((name, v))
                continue
            if any(isinstance(x, Lin) and not x.is_const for x in v.values()):
                return None
            values.append((name, frozenset((k, x.const if isinstance(x, Lin) else x) for k, x in v.items())))
        return self.length, self.start.const, frozenset(values)

    def actions(self) -> list[GroundAction]:
        out, s = [], self
        while s is not None and s.action is not None:
            out.append(s.action)
            s = s.parent
        return out[::-1]


def initial_situation(model: ir.Model) -> Situation:
    values: dict = {}
    for fl in model.fluents.values():
        keys = list(product(*(model.domain(v.sort) for v in fl.params)))
        if fl.relational:
            values[fl.name] = frozenset(k for k in keys if fl.initial.get(k, fl.default))
        else:
            values[fl.name] = {k: _as_value(fl.initial.get(k, fl.default)) for k in keys}
    return Situation(None, None, values, 0, Lin.num(model.start))


def _as_value(v) -> Value:
    return v if isinstance(v, ir.Obj) else Lin.num(v)


# ---------------------------------------------------------------------------------------------
# reasons a branch fails: the checker reports the one that got furthest through the schedule
@dataclass(frozen=True)
class Why:
    kind: str  # "test", "precondition", "time", "mismatch", "constraint", "unfinished", "finished-early", "limit"
    message: str
    span: object = None


# the interpreter's choice among failures as deep: the more specific explanation first; a search bound
# before a false test, which is often routine (every `if` and `while` tries both of its tests)
WHY_ORDER = ("time", "precondition", "constraint", "finished-early", "unfinished", "mismatch", "limit", "test")


@dataclass(frozen=True)
class Failure:
    """Where the search failed: the situation it had reached, and why it could not go on there."""

    sit: Situation
    why: Why

    @property
    def depth(self) -> int:
        return self.sit.length

    def outranks(self, other: Failure | None) -> bool:
        """Deeper (more actions performed), or as deep and more specific."""
        return other is None or (self.depth, -WHY_ORDER.index(self.why.kind)) > (other.depth, -WHY_ORDER.index(other.why.kind))


@dataclass
class Limits:
    max_steps: int = 10_000  # actions in one execution
    max_unfold: int = 2_000  # procedure calls and loop iterations between two actions


@dataclass
class Config:
    stack: tuple | None  # (prog | ("restore", env), env-or-None, next) linked list
    env: Env
    sit: Situation
    unfold: int = 0


def _push(prog, rest):
    return (prog, rest)


# ---------------------------------------------------------------------------------------------
class Semantics(Evaluator):
    """Evaluation of terms, formulas, actions and program transitions for one model: the shared
    rules (compiler/semantics/evaluate.py) over a situation, numbers exact over the store's
    unknowns, a residual the tuple of linear constraints that must hold."""

    name_times = True  # see `name_time`
    error_class = ExecutionError
    TRUE: tuple = ()

    def __init__(self, model: ir.Model, store: Store, limits: Limits, trace: list | None = None,
                 guided: bool = False):
        super().__init__(model)
        self.store = store
        self.limits = limits
        self.trace = trace  # for checking: [(name, args, time Fraction)], else None
        # the trace's next action prunes the branches that cannot perform it before they are tried (see
        # `next_given`): the same executions, found sooner; the failures of the pruned branches are not
        # recorded, so a search that explains a rejection (the checker's) runs unguided
        self.guided = guided and trace is not None
        self.cut = False  # a limit cut some branch: "no more executions" would be a lie
        self.failures: list[tuple[int, Why]] = []  # under a schedule: every failure (the checker picks)
        self.deepest: Failure | None = None  # otherwise: the one that got furthest (the interpreter reports it)
        self.deadline: float | None = None  # time.monotonic() at which the search gives up (search.explore sets it)
        self.moves_made = 0

    def fail(self, sit: Situation, why: Why) -> None:
        if self.trace is not None:
            self.failures.append((sit.length, why))
            return
        failure = Failure(sit, why)
        if failure.outranks(self.deepest):
            self.deepest = failure

    def config_key(self, cfg: Config) -> tuple | None:
        """A hashable key such that configurations with equal keys have the same futures (the same
        executions after them, the same failures at the same depths), or None when that is not
        known: when a time, a fluent value or a binding is an unknown of the store (its constraints,
        which the key leaves out, matter then), or the continuation is long (the key would cost more
        than it saves). Used to prune configurations already explored without an execution."""
        if self.trace is not None or cfg.sit.state is None:
            return None
        try:
            stack = _stack_key(cfg.stack, [_KEY_BUDGET])
            return stack, _env_key(cfg.env), cfg.sit.state, cfg.unfold
        except (_NoKey, TypeError):  # TypeError: a value that is not hashable
            return None

    # ----------------------------------------------------------------- the state: a situation
    def now(self, sit: Situation) -> Lin:
        return sit.start

    def fluent_value(self, fluent: ir.Fluent, key: tuple, sit: Situation) -> Value:
        return sit.values[fluent.name][key]

    def fluent_atom(self, a: ir.Atom, env: Env, sit: Situation) -> Iterator[tuple[Env, tuple]]:
        yield from self.table_atom(a, env, sit, lambda: sit.values[a.symbol.name], lambda: self.rows(a, sit))

    def fresh(self, var: ir.Var, site) -> Lin:
        return self.store.new_var(var.name)

    def rows(self, a: ir.Atom, sit: Situation):
        """A fluent's true tuples in declaration order of its sorts."""
        sym = a.symbol
        true = sit.values[sym.name]
        if len(true) <= 1:
            return true
        order = self.memo("order", sym, lambda: {k: i for i, k in enumerate(
            product(*(self.model.domain(v.sort) for v in sym.params)))})
        return sorted(true, key=order.__getitem__)

    # ----------------------------------------------------------------- residuals: tuples of constraints
    def constrained(self, c) -> tuple:
        return (c,)

    def constraints(self, cs: tuple) -> tuple:
        return cs

    def both(self, a: tuple, b: tuple) -> tuple:
        return a + b

    def is_true(self, r: tuple) -> bool:
        return not r

    def negation(self, alternatives: list, span) -> tuple | None:
        if not alternatives:
            return ()
        if all(cs for cs in alternatives):
            if len(alternatives) == 1 and len(alternatives[0]) == 1:
                lin, _ = alternatives[0][0]
                return ((lin, "!="),)
            raise ExecutionError("negation of an atom over unknown numbers is not supported", span)
        return None

    def every(self, cases: list[Env], f: ir.Formula, env0: Env, sit: Situation, i: int = 0, acc: tuple = ()):
        """Each answer: one way f holds in every case (the constraints of each way, once per case)."""
        if i == len(cases):
            yield env0, acc
            return
        seen = set()
        for _, cs in self._holds(f, cases[i], sit):
            if cs in seen:
                continue
            seen.add(cs)
            yield from self.every(cases, f, env0, sit, i + 1, acc + cs)


    # ----------------------------------------------------------------- actions
    def do_action(self, ga: GroundAction, sit: Situation, decided: dict | None = None) -> Situation:
        """The successor situation under the successor state axioms (effects evaluated in `sit`).
        `decided`: the truth of the effect conditions that depend on unknowns (see `outcomes`)."""
        values = dict(sit.values)
        for fl in self.model.fluents.values():
            effects = [e for e in fl.effects if e.action is ga.action]
            if effects:
                values[fl.name] = self.apply_effects(fl, effects, ga, sit, decided or {})
        return Situation(sit, ga, values, sit.length + 1, ga.time)

    def outcomes(self, ga: GroundAction, sit: Situation, context: tuple = ()) -> Iterator[tuple[Situation, tuple]]:
        """The successor situations and the constraints under which each is the one: an effect
        condition over unknowns (`when t >= 5`, with t a pi variable) holds on some branches and not
        on others, so each of its cases is a branch with its constraints, exactly as a test's.
        With several such conditions, a case whose constraints cannot hold together with the store
        and `context` (the branch's own: the time, the precondition) is no branch: two value
        effects with complementary conditions (`when d > 3`, `when d <= 3`) never both apply."""
        open_conditions = list(self.open_conditions(ga, sit))
        if not open_conditions:
            yield self.do_action(ga, sit), ()
            return
        for choice in product((True, False), repeat=len(open_conditions)):
            cases = [(e.when if holds else ir.NotF(e.when, e.span), env) for (e, env), holds in zip(open_conditions, choice)]
            decided = {(id(e), _freeze_env(env)): holds for (e, env), holds in zip(open_conditions, choice)}
            for cs in self.all_hold(cases, sit):
                if len(open_conditions) > 1 and cs and not self.store.feasible_with(context + cs):
                    continue
                yield self.do_action(ga, sit, decided), cs

    def open_conditions(self, ga: GroundAction, sit: Situation) -> Iterator[tuple[ir.Effect, Env]]:
        """The effect instances of this action whose condition depends on unknowns of the store."""
        for fl in self.model.fluents.values():
            for e in fl.effects:
                if e.action is not ga.action or isinstance(e.when, ir.TrueF):
                    continue
                for env in self.effect_instances(fl, e, ga, sit):
                    if any(cs for _, cs in self.holds(e.when, env, sit)):
                        yield e, env

    def effect_instances(self, fl: ir.Fluent, e: ir.Effect, ga: GroundAction, sit: Situation) -> Iterator[Env]:
        m = self.match_row(e.pattern, ga.args, {e.time: ga.time}, sit)  # a numeric argument binds its fresh variable
        if m is not None:
            yield from self.ground_vars(fl.params, m[0])

    def all_hold(self, cases: list, sit: Situation, i: int = 0, acc: tuple = ()) -> Iterator[tuple]:
        """Every way all the (formula, bindings) cases hold together: their constraints."""
        if i == len(cases):
            yield acc
            return
        f, env = cases[i]
        for _, cs in self.holds(f, env, sit):
            yield from self.all_hold(cases, sit, i + 1, acc + cs)

    def apply_effects(self, fl: ir.Fluent, effects, ga: GroundAction, sit: Situation, decided: dict):
        plus, minus, assigned = set(), set(), {}
        for e in effects:
            for env in self.effect_instances(fl, e, ga, sit):
                applies = decided.get((id(e), _freeze_env(env)))
                if applies is None:
                    applies = self.deterministic(e.when, env, sit)
                if not applies:
                    continue
                key = tuple(env[v] for v in fl.params)
                if e.kind == "true":
                    plus.add(key)
                elif e.kind == "false":
                    minus.add(key)
                else:
                    val = self.value(e.value, env, sit)
                    if key in assigned and assigned[key][0] != val:
                        raise ExecutionError(
                            f"two effects give {fl.name}{_args(key)} different values after {ga.name}", e.span,
                            notes=[f"the other effect is at {assigned[key][1].location}"])
                    assigned[key] = (val, e.span)
        if fl.relational:
            return frozenset(plus | (sit.values[fl.name] - minus))
        new = dict(sit.values[fl.name])
        new.update({k: v for k, (v, _) in assigned.items()})
        return new

    def deterministic(self, f: ir.Formula, env: Env, sit: Situation) -> bool:
        """Does a condition that the state decides (no unknowns: `outcomes` splits the others) hold?"""
        for _, cs in self.holds(f, env, sit):
            if cs:
                raise ExecutionError("an effect condition over unknown times is decided only where the action is "
                                     "performed", getattr(f, "span", None))
            return True
        return False

    # ----------------------------------------------------------------- program transitions
    def successors(self, cfg: Config) -> Iterator[tuple[Config, tuple, Why | None]]:
        world = self.exogenous_next(cfg.sit)
        if world is not None:  # the world acts first; the program goes on from the situation it leaves
            yield from self.world_acts(world, cfg)
            return
        (prog, rest), env, sit = cfg.stack, cfg.env, cfg.sit
        match prog:
            case ("restore", saved):
                yield Config(rest, saved, sit, cfg.unfold), (), None
            case ir.Nil():
                yield Config(rest, env, sit, cfg.unfold), (), None
            case ir.Seq(items=items):
                stack = rest
                for item in reversed(items):
                    stack = _push(item, stack)
                yield Config(stack, env, sit, cfg.unfold), (), None
            case ir.Choice(items=items):
                given = self.next_given(sit)
                for item in items:
                    if given is None or self.may_lead(item, given, env, sit):
                        yield Config(_push(item, rest), env, sit, cfg.unfold), (), None
            case ir.Test(cond=c):
                found = False
                for env2, cs in self.holds(c, env, sit):
                    found = True
                    yield Config(rest, env2, sit, cfg.unfold), cs, Why("constraint", "the times violate this test", prog.span)
                if not found:
                    self.fail(sit, Why("test", "this test is false here", prog.span))
            case ir.If(then=t, orelse=e):
                yes, no = self.memo("tests", prog, lambda: _tests(prog))
                yield Config(_push(yes, _push(t, rest)), env, sit, cfg.unfold), (), None
                yield Config(_push(no, _push(e, rest)), env, sit, cfg.unfold), (), None
            case ir.While(body=b):
                yes, no = self.memo("tests", prog, lambda: _tests(prog))
                yield Config(_push(no, rest), env, sit, cfg.unfold), (), None
                if self.unfold_ok(cfg):
                    again = _push(yes, _push(b, _push(prog, rest)))
                    yield Config(again, env, sit, cfg.unfold + 1), (), None
            case ir.Star(body=b):
                yield Config(rest, env, sit, cfg.unfold), (), None
                if self.unfold_ok(cfg):
                    yield Config(_push(b, _push(prog, rest)), env, sit, cfg.unfold + 1), (), None
            case ir.Pi(vars=vs, body=b):
                inner = self.bind_fresh(vs, env, prog)
                given = self.next_given(sit)
                fixed = self.fixed_by_trace(prog, given, inner, sit) if given is not None else {}
                inner.update((v, x) for v, x in fixed.items() if v.role != "enum")  # the test matches these only
                enum = [v for v in vs if v.role == "enum"]
                for vals in product(*((fixed[v],) if v in fixed else self.model.domain(v.sort) for v in enum)):
                    yield Config(_push(b, rest), {**inner, **dict(zip(enum, vals))}, sit, cfg.unfold), (), None
            case ir.Call(proc=p, args=args):
                if not self.unfold_ok(cfg):
                    return
                for env2 in self.ground(prog, env):
                    try:
                        vals = [self.value(a, env2, sit) for a in args]
                    except Undefined:
                        self.fail(sit, Why("test", f"an argument of {p.name} is undefined here", prog.span))
                        continue
                    callee = dict(zip(p.params, vals))
                    yield Config(_push(p.body, _push(("restore", env2), rest)), callee, sit, cfg.unfold + 1), (), None
            case ir.Act():
                yield from self.act(prog, rest, env, sit)
            case ConcFrame() | ir.Conc() | ir.PConc() | ir.ConcStar() | ir.Interrupts():
                for nxt, cs, why, _ in self.concurrent_moves(cfg):
                    yield nxt, cs, why
            case _:
                raise AssertionError(prog)  # pragma: no cover

    # ----------------------------------------------------------------- a guided search: the trace's next action
    # A program that makes no choice before its first action (a sequence of tests and calls ending in an
    # action: its Lead) can perform the trace's next action only with that action's name and objects. A
    # choice's alternative whose Lead cannot is pruned, and a pi variable that the Lead's arguments name
    # is bound to the trace's object (every other value leads to a mismatch), so that its test matches
    # that object only. Exact: what is pruned fails at the action; and no other action comes between
    # (no exogenous one next in the trace, no concurrency in the model).
    def next_given(self, sit: Situation) -> tuple[str, tuple] | None:
        """The trace's next action as (name, given arguments) when the search is guided by it, else None."""
        trace = self.trace  # None while `can_step` judges a branch without the schedule
        if not self.guided or trace is None or sit.length >= len(trace) \
                or not self.memo("sequential", self.model, self._sequential):
            return None
        name, args, _ = trace[sit.length]
        act = self.model.actions.get(name)
        if act is None or act.exogenous:
            return None
        given = _given_args(act, args)
        return None if given is None else (name, given)

    def _sequential(self) -> bool:
        programs = [self.model.main, *(p.body for p in self.model.procs.values())]
        return not any(isinstance(n, ir.CONCURRENT) for prog in programs for n in walk(prog))

    def lead(self, prog) -> Lead | None:
        return self.memo("lead", prog, lambda: _lead(prog, None, 0))

    def may_lead(self, prog, given: tuple[str, tuple], env: Env, sit: Situation) -> bool:
        """Can prog's first action be the trace's next one, as far as its Lead tells (True: not known)?"""
        lead = self.lead(prog)
        if not isinstance(lead, Lead):
            return True
        name, args = given
        if lead.act.action.name != name:
            return False
        for term, text in zip(lead.args, args):
            if term is not None and isinstance(text, str):
                value = self.known_object(term, env, sit)
                if value is not None and str(value) != text:
                    return False
        return True

    def known_object(self, term, env: Env, sit: Situation) -> ir.Obj | None:
        """The object a Lead's argument term takes, when the bindings and the situation here decide it."""
        if not self.free_vars(term) <= env.keys():
            return None
        try:
            value = self.value(term, env, sit)
        except (Undefined, ExecutionError):  # the branch decides, when it gets there
            return None
        return value if isinstance(value, ir.Obj) else None

    def fixed_by_trace(self, pi: ir.Pi, given: tuple[str, tuple], env: Env, sit: Situation) -> dict:
        """The pi's object variables that its body's Lead passes to the trace's next action: each bound to
        the object the trace gives there ({} when the Lead is not known or cannot match anyway)."""
        lead = self.lead(pi.body)
        if not isinstance(lead, Lead) or not self.may_lead(pi.body, given, env, sit):
            return {}
        objects = self.memo("objects", self.model, lambda: {str(o): o for o in self.model.objects})
        fixed: dict = {}
        for term, text in zip(lead.args, given[1]):
            if type(term) is ir.VarRef and term.var in pi.vars and term.var.sort != ir.NUMBER and isinstance(text, str):
                obj = objects.get(text)
                if obj is None or obj not in self.model.domain(term.var.sort) or fixed.get(term.var, obj) is not obj:
                    return {}  # no object of its sort, or two of them: the search finds the mismatch itself
                fixed[term.var] = obj
        return fixed

    # ----------------------------------------------------------------- concurrency (ConGolog)
    # A running `||`, `>>`, `||*` or `prioritized_interrupts` is a ConcFrame on the stack: each
    # branch is a thread with its own continuation and bindings, and the situation is shared. A
    # *step* of a thread is ConGolog's Trans: the moves without an action that lead to a primitive
    # action or a test `?(c)`, and that action or test (the condition of an `if` or `while` is taken
    # with the first step of its branch, as ConGolog's synchronised conditionals are). A thread is
    # *final* (ConGolog's Final) when moves without an action and without a test end it.
    def moves(self, cfg: Config, finals: bool = False) -> Iterator[tuple[Config, tuple, Why | None, bool]]:
        """`successors`, each flagged True when it completes a step (an action, a test, a branch's
        step); with `finals`, only the moves that complete no step."""
        prog = cfg.stack[0]
        if isinstance(prog, (ConcFrame, *ir.CONCURRENT)):
            for move in self.concurrent_moves(cfg, finals):
                if not (finals and move[3]):
                    yield move
            return
        atomic = isinstance(prog, (ir.Act, _Firing)) or (type(prog) is ir.Test and self.reads_situation(prog.cond))
        if finals and atomic:
            return
        for nxt, cs, why in self.successors(cfg):
            yield nxt, cs, why, atomic

    def reads_situation(self, f: ir.Formula) -> bool:
        """Does the formula read a fluent or `now`? A test that does not holds or fails alike at every
        point of an interleaving, so it is taken with the branch's next step rather than as a step of
        its own: one derivation for each order of the actions, not one per place of the test."""
        return self.memo("reads", f, lambda: _reads_situation(f))

    def closure(self, cfg: Config, acc: tuple = (), finals: bool = False) -> Iterator[tuple[Config, tuple, Why | None, bool]]:
        """A thread's steps (flag False) and its ways to end without one (flag True: the Config's
        stack is None), each with the constraints gathered on the way, in search order; with
        `finals`, only the ways to end (no step is tried)."""
        if cfg.stack is None:
            yield cfg, acc, None, True
            return
        todo = [(self.moves(cfg, finals), acc)]
        while todo:
            self.tick()
            it, base = todo[-1]
            move = next(it, None)
            if move is None:
                todo.pop()
                continue
            nxt, cs, why, atomic = move
            both = base + cs
            if cs and not self.store.feasible_with(both):
                if why is not None:
                    self.fail(nxt.sit if why.kind != "constraint" or nxt.sit.parent is None else nxt.sit.parent, why)
                continue
            if atomic:
                yield nxt, both, why, False
            elif nxt.stack is None:
                yield nxt, both, why, True
            else:
                todo.append((self.moves(nxt, finals), both))

    def tick(self) -> None:
        """Count a move; past the deadline, stop the search (every 256 moves: a clock read is dearer)."""
        self.moves_made += 1
        if self.deadline is not None and self.moves_made % 256 == 0 and time.monotonic() > self.deadline:
            raise TimeUp()

    def steps(self, thread: Thread, sit: Situation, unfold: int, acc: tuple = ()):
        return ((c, cs, why) for c, cs, why, done in self.closure(Config(thread.stack, thread.env, sit, unfold), acc)
                if not done)

    def finals(self, thread: Thread, sit: Situation, unfold: int, acc: tuple = ()) -> list[tuple]:
        """The constraints of each way the thread can end without a step (none: it cannot)."""
        out: list[tuple] = []
        for _, cs, _, done in self.closure(Config(thread.stack, thread.env, sit, unfold), acc, finals=True):
            if done and cs not in out:
                out.append(cs)
        return out

    def can_step(self, steps) -> bool:
        """Has a branch a step here (`steps()` gives its steps), whatever the schedule being checked
        says next? A step is possible when its constraints are consistent with those so far; when
        they also bind unknowns from before this point, another choice of those times could make it
        impossible, which a search that relies on it does not try: then `cut` is set (the search's
        "no more executions" would not be proven)."""
        saved, self.trace = self.trace, None  # a higher-priority branch's steps, judged without the schedule
        mark = len(getattr(self.store, "names", ()))
        try:
            found = next(iter(steps()), None)
        finally:
            self.trace = saved
        if found is not None and any(ground_truth(c) is None and any(k < mark for k in c[0].coeffs) for c in found[1]):
            self.cut = True
        return found is not None

    def concurrent_moves(self, cfg: Config, finals: bool = False):
        """The moves of a concurrent program or frame (with `finals`, its ways to end first; the
        steps may be left out)."""
        (prog, rest), env, sit = cfg.stack, cfg.env, cfg.sit
        match prog:
            case ir.Conc(items=items) | ir.PConc(items=items):
                prog = ConcFrame(prog, tuple(Thread((i, None), env) for i in items), ">>" if isinstance(prog, ir.PConc) else "||", env)
            case ir.Interrupts(items=items):
                prog = ConcFrame(prog, (None,) * len(items), "interrupts", env)
            case ir.ConcStar():
                prog = ConcFrame(prog, (), "||*", env)
        if prog.kind == "interrupts":
            if not finals:  # while they run, the interrupts never end without a step (`stop` is one)
                yield from self.interrupts_moves(prog, rest, env, sit, cfg.unfold)
        else:
            yield from self.frame_moves(prog, rest, env, sit, cfg.unfold, finals)

    def frame_moves(self, frame: ConcFrame, rest, env: Env, sit: Situation, unfold: int, finals: bool = False):
        """ConGolog's Final first (every branch ends: the program goes on after the frame), then the
        steps of branch 1, 2, ...; under `>>` branch i only if no branch before it has a step; under
        `||*` the running copies' steps, then a new copy's."""
        for cs in self.all_final(frame.threads, sit, unfold):
            yield Config(rest, env, sit, unfold), cs, None, False
        if finals:
            return
        for i, thread in enumerate(frame.threads):
            if thread is None or (frame.kind == "||*" and _same_as_earlier(frame.threads, i)):
                continue  # a copy just like an earlier one: its steps lead where the earlier one's did
            for c, cs, why in self.steps(thread, sit, unfold):
                yield Config((frame.replace(i, c), rest), env, c.sit, c.unfold), cs, why, True
            if frame.kind == ">>" and self.can_step(partial(self.steps, thread, sit, unfold)):
                return
        if frame.kind == "||*":
            yield from self.new_copy_moves(frame, rest, env, sit, unfold)

    def all_final(self, threads, sit: Situation, unfold: int) -> list[tuple]:
        combos: list[tuple] = [()]
        for thread in threads:
            if thread is not None:
                combos = list(dict.fromkeys(a + b for a in combos for b in self.finals(thread, sit, unfold)))
        return combos

    def new_copy_moves(self, frame: ConcFrame, rest, env: Env, sit: Situation, unfold: int):
        """`δ ||*`'s other step: a step of a new copy of δ, which then runs beside the copies already
        running. The copies are the threads of one frame, so that a long run keeps one frame (in
        ConGolog's terms, `δ' || δ ||*` nests a new `||*` per step; the order of the steps is the same)."""
        if not self.unfold_ok(Config(None, env, sit, unfold)):
            return
        for c, cs, why in self.steps(Thread((frame.node.body, None), frame.env), sit, unfold + 1):
            yield Config((frame.add(c), rest), env, c.sit, c.unfold), cs, why, True

    def interrupts_moves(self, frame: ConcFrame, rest, env: Env, sit: Situation, unfold: int):
        """Interrupt 1's steps (its running body's, then, where that body can end, a new firing),
        interrupt 2's only if interrupt 1 has none, ...; when none has a step, the step `stop`: the
        loops end, and the bodies still running go on under `>>` in the interrupts' order."""
        for i, (interrupt, thread) in enumerate(zip(frame.node.items, frame.threads)):
            for c, cs, why in self.interrupt_steps(interrupt, thread, sit, unfold, frame.env):
                yield Config((frame.replace(i, c), rest), env, c.sit, c.unfold), cs, why, True
            if self.can_step(partial(self.interrupt_steps, interrupt, thread, sit, unfold, frame.env)):
                return
        running = tuple(t for t in frame.threads if t is not None)
        after = (ConcFrame(frame.node, running, ">>", frame.env), rest) if running else rest
        yield Config(after, env, sit, unfold), (), None, True

    def interrupt_steps(self, interrupt: ir.Interrupt, thread: Thread | None, sit: Situation, unfold: int, env: Env):
        """The steps of one interrupt: of its running body, and, where that can end (or none runs),
        of `pi vars [?(cond); body]` anew (ConGolog's `while running do ...`)."""
        ends = [()] if thread is None else []
        if thread is not None:
            for c, cs, why, done in self.closure(Config(thread.stack, thread.env, sit, unfold)):
                if done:
                    ends.append(cs)
                else:
                    yield c, cs, why
        if not ends or not self.unfold_ok(Config(None, env, sit, unfold)):
            return
        fire = self.memo("fire", interrupt, lambda: _firing(interrupt))
        for acc in dict.fromkeys(ends):
            yield from self.steps(Thread((fire, None), env), sit, unfold + 1, acc)

    def unfold_ok(self, cfg: Config) -> bool:
        if cfg.unfold >= self.limits.max_unfold:
            self.cut = True
            self.fail(cfg.sit, Why("limit", f"more than {self.limits.max_unfold} procedure calls or loop iterations without an action", None))
            return False
        return True

    def act(self, prog: ir.Act, rest, env: Env, sit: Situation):
        if sit.length >= self.limits.max_steps:
            self.cut = True
            self.fail(sit, Why("limit", f"the search bound of {self.limits.max_steps} actions", prog.span))
            return
        for env2 in self.ground(prog, env):
            try:
                args = tuple(self.value(a, env2, sit) for a in prog.args)
                time = self.value(prog.time, env2, sit)
            except Undefined:
                self.fail(sit, Why("test", f"an argument of {prog.action.name} is undefined here", prog.span))
                continue
            ga = GroundAction(prog.action, args, time)
            cs: tuple = ()
            if self.trace is not None:
                m = self.trace_match(ga, sit, prog)
                if m is None:
                    continue
                cs = m
            yield from self.perform(ga, sit, rest, env2, cs, prog)

    def trace_match(self, ga: GroundAction, sit: Situation, prog: ir.Act) -> tuple | None:
        k = sit.length
        if k >= len(self.trace):
            self.fail(sit, Why("unfinished", f"the schedule ends but the program has not finished: it can continue with {_show(ga)}", prog.span))
            return None
        name, args, time = self.trace[k]
        given = _given_args(ga.action, args) if name == ga.name else None
        if given is None or any(isinstance(g, str) and g != str(a) for g, a in zip(given, ga.args)):
            self.fail(sit, Why("mismatch", f"the program cannot perform {name}({_args_text(args)}) here; it can do {_show(ga)}", prog.span))
            return None
        # a numeric argument is the schedule's number exactly, as the time is
        cs = tuple(constraint(a, "=", g) for g, a in zip(given, ga.args) if isinstance(g, Lin))
        if any(ground_truth(c) is False for c in cs):
            self.fail(sit, Why("mismatch", f"the program cannot perform {name}({_args_text(args)}) here; it can do {_show(ga)}", prog.span))
            return None
        return cs + ((constraint(ga.time, "=", Lin.num(time)),) if time is not None else ())

    def perform(self, ga: GroundAction, sit: Situation, rest, env: Env, cs: tuple, prog: ir.Act):
        ga, cs = self.name_time(ga, cs)
        pre = {v: a for v, a in zip(ga.action.params, ga.args)}
        pre[ga.action.time] = ga.time
        temporal = constraint(sit.start, "<=", ga.time)
        # under a schedule, a branch whose given time is not possible here is told apart (the message says which
        # failure it is) before the precondition; a guided search records no failure: its push decides alone
        explained = self.trace is not None and not self.guided
        if ground_truth(temporal) is False or (explained and not self.store.feasible_with(cs + (temporal,))):
            if self.trace is not None and self.store.feasible_with(cs):
                self.fail(sit, Why("time", f"time goes backwards: {self.given(ga, sit)} starts before now = {self.show_now(sit)}", prog.span))
                return
            if self.trace is not None:
                given = "time or arguments violate" if numeric_args(ga) else "time violates"
                self.fail(sit, Why("constraint", f"{self.given(ga, sit)}: the given {given} the program's temporal constraints", prog.span))
                return
            self.fail(sit, Why("time", f"time goes backwards: {_show(ga)} starts before now = {self.show_now(sit)}", prog.span))
            return
        found = False
        for _, pcs in self.holds(ga.action.poss, pre, sit):
            found = True
            what = "time or arguments violate" if numeric_args(ga) else "time violates"
            why = Why("constraint", f"{self.given(ga, sit) if self.trace else _show(ga)}: the {what} the program's temporal constraints or the precondition", prog.span)
            for nxt, ecs in self.outcomes(ga, sit, cs + (temporal,) + pcs):
                yield Config(rest, env, nxt, 0), cs + (temporal,) + pcs + ecs, why
        if not found:
            self.fail(sit, Why("precondition", f"the precondition of {self.given(ga, sit) if self.trace else _show(ga)} is false", ga.action.poss.span or ga.action.span))

    def given(self, ga: GroundAction, sit: Situation) -> str:
        """The action as the trace gives it at this point (its arguments and its time, if given)."""
        name, args, time = self.trace[sit.length]
        if not name:  # a free action beyond an open trace's end (runtime/timeline.py): the program's own
            return _show(ga)
        parts = [*("_" if a is None else a for a in args), *([str(time)] if time is not None else [])]
        return f"{name}({', '.join(parts)})" if parts else name

    # ----------------------------------------------------------------- exogenous actions
    def exogenous_next(self, sit: Situation) -> ir.Action | None:
        """The exogenous action a given trace (a schedule, the monitor's history) has next, if any.
        The world performed it there: the program does not, and it takes place as soon as the
        action before it has (ConGolog's exogenous actions, for the one interleaving the trace shows)."""
        if self.trace is None or sit.length >= len(self.trace):
            return None
        act = self.model.actions.get(self.trace[sit.length][0])
        return act if act is not None and act.exogenous else None

    def world_acts(self, act: ir.Action, cfg: Config) -> Iterator[tuple[Config, tuple, Why | None]]:
        """The trace's exogenous action performed in cfg's situation: its precondition and `now <=
        its time` must hold (else the history is not one the domain allows), its effects apply, and
        the program's continuation and bindings are unchanged."""
        name, args, time = self.trace[cfg.sit.length]
        objects = self.memo("objects", self.model, lambda: {str(o): o for o in self.model.objects})
        given = _given_args(act, args)
        values = None if given is None else tuple(objects.get(g) if isinstance(g, str) else g for g in given)
        if values is None or any(v is None or (isinstance(v, ir.Obj) and self.model.objects[v] != p.sort)
                                 for v, p in zip(values, act.params)):
            self.fail(cfg.sit, Why("mismatch", f"{name}({_args_text(args)}) is no instance of the exogenous action {name}", act.span))
            return
        ga = GroundAction(act, values, Lin.num(time) if time is not None else self.store.new_var(f"time({name})"))
        # the action as a statement, for the places and labels `perform` reports (it does not evaluate it)
        prog = ir.Act(act, tuple(ir.Const(v, act.span) if isinstance(v, ir.Obj) else ir.Num(v.const, act.span)
                                 for v in values),
                      ir.Num(time, act.span) if time is not None else ir.Now(act.span), act.span)
        yield from self.perform(ga, cfg.sit, cfg.stack, cfg.env, (), prog)

    def name_time(self, ga: GroundAction, cs: tuple) -> tuple[GroundAction, tuple]:
        """The action at a new unknown T, and cs with T = its time, when its time is a sum of
        unknowns (`t + wait`): the terms built from start(s) later stay short, and the store sees
        the constraints on this point in time as bounds and differences of T (runtime/store.py)."""
        if not self.name_times or len(ga.time.coeffs) < 2:
            return ga, cs
        named = self.store.new_var(f"time({ga.name})")
        return GroundAction(ga.action, ga.args, named), cs + (constraint(named, "=", ga.time),)

    def show_now(self, sit: Situation) -> str:
        """start(s) for a message: its value, or under a schedule the time the schedule gives the
        last action (the store's unknown is fixed to it)."""
        if sit.start.is_const:
            return str(sit.start.const)
        if self.trace is not None and 0 < sit.length <= len(self.trace) and self.trace[sit.length - 1][2] is not None:
            return str(self.trace[sit.length - 1][2])
        return _show_lin(sit.start)


@dataclass(frozen=True, eq=False)
class Thread:
    """One branch of a running concurrent program: its continuation and its variable bindings."""

    stack: tuple | None
    env: Env


@dataclass(frozen=True, eq=False)
class ConcFrame:
    """A running `||`, `>>`, `||*` or `prioritized_interrupts` (`node`): one thread per branch (for
    interrupts: per interrupt, None while its body is not running; for `||*`: per running copy, in
    the order they started), and the bindings it began with."""

    node: object
    threads: tuple[Thread | None, ...]
    kind: str  # "||"; ">>" (also the bodies still running after interrupts stop); "||*"; "interrupts"
    env: Env

    @property
    def span(self):
        return self.node.span

    def replace(self, i: int, cfg: Config) -> ConcFrame:
        """This frame with thread i continued as `cfg` says (None when it has ended; a copy of `||*`
        that has ended is dropped)."""
        thread = Thread(cfg.stack, cfg.env) if cfg.stack is not None else None
        kept = (thread,) if thread is not None or self.kind != "||*" else ()
        if thread is not None and self.kind in ("||", "||*") and _ends_in_interleaving(thread.stack):
            kept = tuple(t for t in thread.stack[0].threads if t is not None)
        return ConcFrame(self.node, self.threads[:i] + kept + self.threads[i + 1:], self.kind, self.env)

    def add(self, cfg: Config) -> ConcFrame:
        """This `||*` frame with a new copy, continued as `cfg` says, after the others."""
        new = (Thread(cfg.stack, cfg.env),) if cfg.stack is not None else ()
        return ConcFrame(self.node, self.threads + new, self.kind, self.env)


@dataclass(frozen=True)
class _Firing(ir.Test):
    """The test that fires an interrupt: always a step of its own, as in ConGolog."""


def _firing(interrupt: ir.Interrupt) -> ir.Prog:
    """`pi vars [?(cond); body]`: one firing of an interrupt."""
    guarded = ir.Seq((_Firing(interrupt.cond, interrupt.span), interrupt.body), interrupt.span)
    return ir.Pi(interrupt.vars, guarded, interrupt.span) if interrupt.vars else guarded


@dataclass(frozen=True)
class _Condition(ir.Test):
    """The test of an `if` or `while` condition: not a step of its own under concurrency (ConGolog's
    conditionals and loops test their condition together with the first step of the branch)."""


def _ends_in_interleaving(stack) -> bool:
    """Is this thread a running `||` and nothing after it but restored bindings? Then its branches
    are the frame's own: `d1 || (d2 || d3)` steps d1, d2, d3 in this order and ends when all three
    can, as `d1 || d2 || d3` does, so a procedure that recurses through `||` keeps one frame."""
    frame, rest = stack
    if not isinstance(frame, ConcFrame) or frame.kind != "||":
        return False
    while rest is not None:
        if not (isinstance(rest[0], tuple) and rest[0][0] == "restore"):
            return False
        rest = rest[1]
    return True


class _NoKey(Exception):
    """A configuration has no key (`Semantics.config_key`)."""


_KEY_BUDGET = 1000  # most continuation entries (all threads' together) a key is built from


def _stack_key(stack, budget: list) -> tuple:
    """The continuation as a hashable key: program nodes by identity (the model's, and the memoised
    tests and firings, live as long as the search), running concurrent programs by their threads
    (the copies of a `||*` as a multiset: which copy started first changes the order of the
    search, not its results), saved bindings by their values."""
    out = []
    while stack is not None:
        budget[0] -= 1
        if budget[0] < 0:
            raise _NoKey()
        item, stack = stack
        match item:
            case ("restore", saved):
                out.append(("restore", _env_key(saved)))
            case ConcFrame(node=node, threads=threads, kind=kind, env=env):
                keys = [None if t is None else (_stack_key(t.stack, budget), _env_key(t.env)) for t in threads]
                shape = frozenset(Counter(keys).items()) if kind == "||*" else tuple(keys)
                out.append((id(node), kind, _env_key(env), shape))
            case _:
                out.append(id(item))
    return tuple(out)


def _env_key(env: Env) -> frozenset:
    out = []
    for var, v in env.items():
        if isinstance(v, Lin):
            if not v.is_const:
                raise _NoKey()
            v = v.const
        out.append((id(var), v))
    return frozenset(out)


def _same_as_earlier(threads: tuple, i: int) -> bool:
    """Is copy i of a `||*` at the same point with the same bindings as a copy before it?"""
    t = threads[i]
    return any(u.stack == t.stack and u.env == t.env for u in threads[:i])


def _freeze_env(env: Env) -> frozenset:
    return frozenset((id(k), v) for k, v in env.items() if not isinstance(v, Lin))


def _tests(prog: ir.If | ir.While) -> tuple[ir.Test, ir.Test]:
    """`if c` and `while c` as the tests `?(c)` and `?(not c)` (the paper's macro expansions)."""
    return _Condition(prog.cond, prog.span), _Condition(ir.NotF(prog.cond, prog.span), prog.span)


def _show_lin(lin: Lin) -> str:
    return str(lin.const) if lin.is_const else "an unknown time"


def _args(key) -> str:
    return f"({', '.join(map(str, key))})" if key else ""


def _show(ga: GroundAction, time=None) -> str:
    t = time if time is not None else (ga.time.const if ga.time.is_const else None)
    parts = [show_arg(a) for a in ga.args] + ([str(t)] if t is not None else [])
    return f"{ga.name}({', '.join(parts)})" if parts else ga.name


def show_arg(a: Value) -> str:
    """An action argument for a message: an object, a known number, or `_` for a number the
    constraints have not fixed yet (chooseTimes fixes it with the times)."""
    if isinstance(a, Lin):
        return _fmt(a.const) if a.is_const else "_"
    return str(a)


def show_action(ga: GroundAction) -> str:
    """The action without its time, as a schedule names it: `move(5/2)`, `goto(cm)`."""
    return f"{ga.name}({', '.join(map(show_arg, ga.args))})" if ga.args else ga.name


def numeric_args(ga: GroundAction) -> list[Lin]:
    """The action's numeric arguments (its `d: number` parameters), in order."""
    return [a for a in ga.args if isinstance(a, Lin)]


def schedule_args(ga: GroundAction, values) -> tuple[str, ...]:
    """The arguments as a schedule writes them, the numeric ones taken in order from `values`
    (their chosen values: exact rationals)."""
    it = iter(values)
    return tuple(_fmt(next(it)) if isinstance(a, Lin) else str(a) for a in ga.args)


def _fmt(v) -> str:
    return str(v.numerator) if v.denominator == 1 else f"{v.numerator}/{v.denominator}"


def _args_text(args) -> str:
    """A trace's argument texts, a free numeric one (None: the re-timing's) as `_`."""
    return ", ".join("_" if a is None else a for a in args)


def _given_args(act: ir.Action, args: tuple[str, ...]) -> tuple | None:
    """A schedule's argument texts for `act`: objects stay text, numbers become constants (None:
    the wrong number of arguments, or a numeric argument that is no rational number)."""
    if len(args) != len(act.params):
        return None
    out: list = []
    for text, p in zip(args, act.params):
        if p.sort != ir.NUMBER:
            out.append(text)
            continue
        if text is None:  # free: the re-timing of a compiler's answer solves the argument with the times
            out.append(None)
            continue
        value = parse_number(text)
        if value is None:
            return None
        out.append(Lin.num(value))
    return tuple(out)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Lead:
    """The first action of a program that makes no choice before it: the action, and per argument the
    term it takes over the program's own bindings (through procedure calls), or None where not known."""

    act: ir.Act
    args: tuple


_PASSES = "passes"  # `_lead` of a program that performs no action and makes no choice (a test, nil)
_LEAD_CALLS = 8  # procedure calls followed into, at most, to find a Lead


def _lead(prog, params: dict | None, calls: int) -> Lead | str | None:
    """prog's Lead; _PASSES; or None (a choice, a loop, a pi, concurrency, calls deeper than _LEAD_CALLS).
    `params`: inside a called procedure, its parameters' terms in the caller's scope (None: at the top)."""
    match prog:
        case ir.Act(args=args):
            return Lead(prog, tuple(_in_scope(a, params) for a in args))
        case ir.Test() | ir.Nil():
            return _PASSES
        case ir.Seq(items=items):
            for item in items:
                found = _lead(item, params, calls)
                if found is not _PASSES:
                    return found
            return _PASSES
        case ir.Call(proc=p, args=args) if calls < _LEAD_CALLS and p.body is not None:
            found = _lead(p.body, {v: _in_scope(a, params) for v, a in zip(p.params, args)}, calls + 1)
            return None if found is _PASSES else found  # the caller's next statement leads: not followed
    return None


def _in_scope(term, params: dict | None):
    """A term of a procedure's body in the top program's scope: a parameter is the caller's term; a term
    without variables is itself (no action comes before the Lead: the situation is the same); None: not known."""
    if params is None:
        return term
    if type(term) is ir.VarRef:
        return params.get(term.var)
    return term if next(free_vars(term), None) is None else None


def _reads_situation(node) -> bool:
    if isinstance(node, (ir.Now, ir.FluentVal)) or (isinstance(node, ir.Atom) and isinstance(node.symbol, ir.Fluent)):
        return True
    if isinstance(node, tuple):
        return any(_reads_situation(x) for x in node)
    if not hasattr(node, "__dataclass_fields__") or isinstance(node, (ir.Relation, ir.Function, ir.Fluent, ir.Var, ir.Obj)):
        return False
    return any(_reads_situation(getattr(node, name)) for name in node.__dataclass_fields__ if name != "span")
