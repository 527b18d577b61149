"""Timelines: an action sequence run through the reference semantics with its times left free.

In: a model and a ground action sequence, optionally with observed times for a prefix of it. Out:
the branches of the program that perform the sequence, each a set of exact linear constraints over
one time variable per action, every constraint labelled with where it came from (which test, which
action, which window). Slack, chosen times, re-timing, re-planning and failure explanations all
read these constraints, so they are the checker's constraints and no others.

The semantics is `runtime.semantics.Semantics`, unchanged; `LabelledSemantics` only observes and
adds constraints around it:
  * every action k gets its own time variable T_k, tied to the program's time for it (L_k, e.g.
    `t + delta`) by a *link* constraint T_k = L_k; everything after the action reads T_k as `now`;
  * an observed action's T_k is the observed time; when the program had already fixed L_k to
    another value (travel took longer than travelTime says), the link is dropped: a *deviation* of
    the world from the model, recorded, and the program continues from what happened;
  * after the given actions the program may go on freely (`open_end`), for re-planning;
  * an optional bound `T < bound` on every further action prunes a branch-and-bound search.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from tgolc.compiler.errors import ExecutionError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Constraint, Lin, constraint, ground_truth
from tgolc.runtime.search import explore
from tgolc.runtime.semantics import GroundAction, Limits, Semantics, Situation, Undefined, Why
from tgolc.runtime.store import Store
from tgolc.runtime.trace import fmt_time

Step = tuple[str, tuple[str, ...]]  # an action without its time: name, ground arguments in .gol syntax


@dataclass(frozen=True)
class Label:
    """Where a constraint comes from. kind: test | link | order | precondition | bound."""

    kind: str
    step: int  # actions performed before the constraint was added
    span: object = None
    what: str = ""  # e.g. "wantsCoffee(sue, 140, 160)" for a test that reads that tuple

    def describe(self) -> str:
        where = f" at {self.span.location}" if self.span is not None else ""
        if self.kind == "test":
            return f"the test{where}" + (f" for {self.what}" if self.what else "")
        return f"{self.what or self.kind}{where}"


class Tagged(tuple):
    """A store constraint (lin, op) that remembers its label."""

    label: Label

    def __new__(cls, c: Constraint, label: Label) -> Tagged:
        obj = tuple.__new__(cls, c)
        obj.label = label
        return obj


def tag(c: Constraint, label: Label) -> Tagged:
    return c if isinstance(c, Tagged) else Tagged(c, label)


@dataclass(frozen=True)
class LabelledWhy(Why):
    label: Label | None = None


class LabelledStore(Store):
    """The z3 store, also keeping each scope's labelled constraints (to read a branch back)."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple] = []

    def push(self, constraints) -> bool:
        self.tags.append(tuple(c for c in constraints if ground_truth(c) is None))
        return super().push(constraints)

    def pop_to(self, level: int) -> None:
        super().pop_to(level)
        del self.tags[level:]

    def constraints(self) -> list[Tagged]:
        return [c for scope in self.tags for c in scope]


class ReachedEnd(Exception):
    """Some branch of the program has performed every given action (see `stop_at_end`)."""


class _OpenTrace(list):
    """A trace that reads as free actions beyond its end (so the semantics' messages stay defined)."""

    def __getitem__(self, k):
        if isinstance(k, int) and k >= len(self):
            return ("", (), None)
        return super().__getitem__(k)


@dataclass(frozen=True)
class Deviation:
    """An observed time that differs from the time the program had already fixed for the action."""

    index: int  # 0-based action index
    expected: Fraction
    observed: Fraction


@dataclass
class Failure:
    """A branch that the constraints cut: the actions done on it and the label of what failed."""

    path: list[GroundAction]
    why: Why
    constraints: tuple  # the branch's labelled constraints when it failed (for an unsat core)
    failing: tuple  # the constraints that could not be added


class LabelledSemantics(Semantics):
    """`Semantics` with labelled constraints, one time variable per action, observed times, an open end."""

    name_times = False  # T_k and its link are this class's own naming of the action times

    def __init__(self, model: ir.Model, store: LabelledStore, steps: list[Step], *,
                 observed: dict[int, Fraction] | None = None, fixed: dict[int, Fraction] | None = None,
                 free_times: bool = False, open_end: bool = False, max_extra: int = 0, stop_at_end: bool = False):
        """observed: times that happened (a deviation drops the program's time for the action);
        fixed: times the checker's way (the program's time must equal them); stop_at_end: raise
        `ReachedEnd` as soon as some branch has performed every given action."""
        fixed = fixed or {}
        trace = _OpenTrace((name, args, fixed.get(k)) for k, (name, args) in enumerate(steps))
        super().__init__(model, store, Limits(max_steps=len(steps) + (max_extra if open_end else 0) + 1), trace)
        self.steps = steps
        self.observed = observed or {}
        self.free_times = free_times
        self.open_end = open_end
        self.stop_at_end = stop_at_end
        self.bound: Fraction | None = None
        self.times: dict[int, Lin] = {}  # per action index on the current branch: T_k
        self.program_times: dict[int, Lin] = {}  # L_k
        self.deviations: dict[int, Deviation] = {}
        self.labelled_failures: list[Failure] = []
        self.reached_end = False  # some branch performed every given action
        self._current = None

    # ------------------------------------------------------------- transitions, labelled
    def successors(self, cfg):
        prog = cfg.stack[0] if cfg.stack is not None else None  # None: the world acts after the program's end
        for nxt, cs, why in super().successors(cfg):
            if cs and isinstance(prog, ir.Test):
                label = Label("test", cfg.sit.length, prog.span, self.windows_text(prog.cond, nxt.env, cfg.sit))
                cs = tuple(tag(c, label) for c in cs)
                why = LabelledWhy(why.kind, why.message, why.span, label)
            self._current = (nxt.sit, None, cs)
            yield nxt, cs, why

    def trace_match(self, ga: GroundAction, sit: Situation, prog: ir.Act):
        if sit.length >= len(self.steps):
            self.reached_end = True
            if self.stop_at_end:
                raise ReachedEnd()
            return () if self.open_end else super().trace_match(ga, sit, prog)
        return super().trace_match(ga, sit, prog)

    def perform(self, ga: GroundAction, sit: Situation, rest, env, cs: tuple, prog: ir.Act):
        k = sit.length
        time, extra = self.actual_time(k, ga, prog)
        actual = GroundAction(ga.action, ga.args, time)
        order = constraint(sit.start, "<=", time)
        self._current = (sit, actual, cs + extra)  # for a failure inside super().perform
        for nxt, pcs, why in super().perform(actual, sit, rest, env, cs + extra, prog):
            labelled = tuple(self.perform_label(c, order, k, ga, prog) for c in pcs)
            self._current = (nxt.sit, None, labelled)
            yield nxt, labelled, why

    def perform_label(self, c, order, k: int, ga: GroundAction, prog: ir.Act) -> Tagged:
        if isinstance(c, Tagged):
            return c
        if c == order:
            return Tagged(c, Label("order", k, prog.span, f"{_name(ga)} after the action before it"))
        return Tagged(c, Label("precondition", k, ga.action.poss.span or ga.action.span, f"the precondition of {_name(ga)}"))

    def actual_time(self, k: int, ga: GroundAction, prog: ir.Act) -> tuple[Lin, tuple]:
        """T_k and the constraints that tie it to the program's time L_k."""
        self.program_times[k] = ga.time
        if k in self.observed:
            time = Lin.num(self.observed[k])
            link = self.link(time, ga, k, prog)
            if self.deviates(k, ga):
                return time, ()
            return time, (link,)
        if self.free_times:
            time = self.store.new_var(f"T{k + 1}")
            self.times[k] = time
            return time, (self.link(time, ga, k, prog),)
        self.times[k] = ga.time
        if self.bound is not None and k >= len(self.steps):
            return ga.time, (Tagged(constraint(ga.time, "<", Lin.num(self.bound)), Label("bound", k, prog.span, "the bound")),)
        return ga.time, ()

    def link(self, time: Lin, ga: GroundAction, k: int, prog: ir.Act) -> Tagged:
        return Tagged(constraint(time, "=", ga.time), Label("link", k, prog.span, f"the time of {_name(ga)}"))

    def deviates(self, k: int, ga: GroundAction) -> bool:
        """The program states this action's time as a function of earlier times alone (here: a
        constant, every earlier time being observed), and the observation gives another value."""
        self.deviations.pop(k, None)
        if not ga.time.is_const or ga.time.const == self.observed[k]:
            return False
        self.deviations[k] = Deviation(k, ga.time.const, self.observed[k])
        return True

    # ------------------------------------------------------------- failures, with their paths
    MAX_FAILURES = 5000

    def fail(self, sit: Situation, why: Why) -> None:
        """Also keep, for explanations, the time-constraint failures after all the given actions."""
        super().fail(sit, why)
        if why.kind != "constraint" or self._current is None or len(self.labelled_failures) >= self.MAX_FAILURES:
            return
        at, action, failing = self._current
        if at.length + (action is not None) < len(self.steps):
            return
        path = at.actions() + ([action] if action is not None else [])
        self.labelled_failures.append(Failure(path, why, tuple(self.store.constraints()) + tuple(failing), failing))

    def windows_text(self, cond: ir.Formula, env, sit: Situation) -> str:
        """The tuples of relations with number columns that a test reads, e.g. wantsCoffee(sue, 140, 160)."""
        shown = []
        for atom in relation_atoms(cond):
            if ir.NUMBER not in atom.symbol.arg_sorts:
                continue
            try:
                args = [self.value(a, env, sit) for a in atom.args]
            except (Undefined, ExecutionError):  # bound only inside a quantifier: not one tuple
                continue
            if all(isinstance(a, ir.Obj) or a.is_const for a in args):
                shown.append(f"{atom.symbol.name}({', '.join(str(a) if isinstance(a, ir.Obj) else fmt_time(a.const) for a in args)})")
        return ", ".join(dict.fromkeys(shown))


def _name(ga: GroundAction) -> str:
    return f"{ga.name}({', '.join(map(str, ga.args))})" if ga.args else ga.name


def relation_atoms(node) -> list[ir.Atom]:
    """Relation atoms anywhere in a formula (in source order)."""
    out: list[ir.Atom] = []
    stack = [node]
    while stack:
        x = stack.pop()
        if isinstance(x, ir.Atom):
            if isinstance(x.symbol, ir.Relation):
                out.append(x)
        elif isinstance(x, (ir.AndF, ir.OrF)):
            stack.extend(reversed(x.args))
        elif isinstance(x, ir.NotF):
            stack.append(x.arg)
        elif isinstance(x, (ir.Exists, ir.Forall)):
            stack.append(x.body)
    return out


# ---------------------------------------------------------------------------------------------
@dataclass
class Branch:
    """One way the program performs the sequence: T_k per action, L_k, and the labelled constraints."""

    times: list[Lin]
    program_times: list[Lin]
    constraints: list[Tagged]
    objective: Lin | None  # the objective's value at the end of the branch (None: no objective)
    store: Store = field(repr=False)  # the store whose variables the constraints use


@dataclass
class Timeline:
    model: ir.Model
    steps: list[Step]
    branches: list[Branch]


MAX_BRANCHES = 64


def build_timeline(model: ir.Model, steps: list[Step], objective: tuple | None = None) -> Timeline:
    """Every branch of the program that performs exactly these actions, with free times."""
    store = LabelledStore()
    sem = LabelledSemantics(model, store, steps, free_times=True)
    branches = []
    for sit in explore(sem):
        n = len(steps)
        times = [sem.times[k] for k in range(n)]
        program = [sem.program_times[k] for k in range(n)]
        branches.append(Branch(times, program, store.constraints(), objective_value(sem, sit, objective), store))
        if len(branches) >= MAX_BRANCHES:
            break
    return Timeline(model, steps, branches)


def objective_value(sem: Semantics, sit: Situation, objective: tuple | None) -> Lin | None:
    kind, obj = objective or ("makespan", None)
    if kind == "makespan":
        return sit.start
    if kind == "expr":
        return sem.value(obj.expr, {}, sit)
    return None


def sense(objective: tuple | None) -> str | None:
    """'min' | 'max' | None for an objective spec as compiler/pipeline.py resolves it (objective_for)."""
    kind, obj = objective or ("makespan", None)
    if kind == "makespan":
        return "min"
    if kind == "expr":
        return "min" if obj.sense == "minimize" else "max"
    return None
