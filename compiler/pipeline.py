"""The compile, pass by pass, read top to bottom. Each pass is a function from one form to the next:

  1. parse       a path or a text                -> declarations (ast)             once per compile
  2. resolve     declarations, --objective       -> ir.Model and its Objective     once per compile
  3. ground      ir.Model, horizon               -> Automaton (compiler/passes/ground.py); return stacks deeper
                 than 64 frames only as deep as executions of at most --horizon (else DEEP_STACK_HORIZON)
                 actions reach: the Automaton says so (`within`), and 8 claims no more than that
  4. compress    Automaton                       -> Automaton whose edges are chains of actions
                 (compiler/passes/chains.py); back-map: every edge keeps its chain's actions
  5. analyse     Automaton                       -> Bounds: fewest/most steps, most actions (passes/horizon.py)
  6. choose      Automaton, Objective            -> the encoding (each encoder's `supports`)
  7. encode      Automaton, Objective, horizon   -> MilpModel (backends/milp/encode.py, arcs.py);
                 back-map: MilpModel.decode, solver values -> edges -> their actions
  8. solve       MilpModel                       -> SolveResult (backends/milp/backend.py), with the
                 proofs that make its status honest: an assumed time bound, the strict inequalities'
                 margin (the closure model), deepening over horizons and the argument that longer
                 executions cannot win
  9. map back    SolveResult                     -> the action sequence (through 7's and 4's back-maps)
 10. re-time     action sequence                 -> exact Schedule (runtime/retime.py), its objective value
                 and whether the optimum is attained; the same re-timing judges every solver answer,
                 following the objects the answer binds pi and test variables to (the decoded edges'
                 scopes) and searching every branch when those fail or give another value
 11. times       Schedule, --times, --slack      -> the same sequence timed by policy, per-action slack
                 (runtime/slack.py: one timeline of the sequence for both)
 12. check       the schedule shown              -> CheckResult (runtime/checker.py)

The reference semantics runs once to re-time (10), once more for 11 when asked, and once to check
(12), along the derivation 10 recorded (the search only if that path fails). compiler/api.py is the public API over these passes; `continue_model` runs 3 to 9 on the
program after an executed prefix (compiler/passes/prefix.py).
"""
from __future__ import annotations

import gc
import time as _time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from tgolc.compiler.deadline import Deadline
from tgolc.compiler.errors import InternalError, TimeLimitReached, UsageError
from tgolc.compiler.result import OBJECTIVE_WORDS, SENSES, CompileResult, Objective, ObjectiveKind, Status
from tgolc.compiler.semantics import ir

MAX_DEEPENING = 1024
DEEP_STACK_HORIZON = 256  # without --horizon: return stacks deeper than 64 frames are grounded for executions this long
DEEPER_AFTER_FIRST = 2  # deepening goes on this many doublings past the first horizon with a schedule, while it improves
ENCODINGS = ("auto", "steps", "arcs")
AUTO_ORDER = ("arcs", "steps")  # `auto`: the first encoding that supports the program and its objective
_ENCODING_NAMES = {"arcs": "arc", "steps": "step"}
TIMES = ("earliest", "latest", "robust")  # --times: the policies of runtime/slack.py
# The cyclic garbage collector's thresholds while a compile runs. With the defaults (700, 10, 10) the collector
# traverses every live object ever more often as a large compile builds its model (grounding keeps millions
# alive, few in cycles): a tenth of the CPU time of TSPTW n40. A collection every 100,000 allocations still
# frees cyclic garbage; refcounting frees the rest at once, as before. (Freezing the automaton after grounding,
# gc.freeze, gains nothing more: with these thresholds no full collection runs at n40 or n60.)
COLLECTOR_THRESHOLDS = (100_000, 20, 20)


@dataclass(frozen=True)
class Options:
    """How to compile: the command line's options (compiler/commands.py) and the API's keywords."""

    horizon: int | None = None
    solver: str = "HIGHS"
    gap: float = 0.0
    threads: int | None = None
    emit_model: str | None = None
    check: bool = True
    encoding: str = "auto"
    times: str = "earliest"
    slack: bool = False
    exact_search: bool = True  # False: the arc model's MILP answers even where the exact search proves (labels.py)


# ---------------------------------------------------------------------------------------------
# 1-2. parse and resolve, once: the --objective option's declaration takes the place of the program's
def parse(path: str | Path | None = None, text: str | None = None, name: str = "<string>"):
    from tgolc.compiler.frontend.parser import parse_file, parse_string
    return parse_file(path) if path is not None else parse_string(text or "", name)


def resolve_program(decls, name: str, spec: str | None = None) -> tuple[ir.Model, Objective]:
    """The resolved model and its objective: `spec` (makespan, none, actions, 'minimize EXPR',
    'maximize EXPR') or, without one, the program's own declaration (else the makespan)."""
    from tgolc.compiler.semantics.resolve import resolve

    word, extra = _objective_spec(spec)
    if extra is not None:
        from tgolc.compiler.frontend import ast
        decls = tuple(d for d in decls if not isinstance(d, ast.ObjectiveDecl)) + extra
    model = resolve(decls, name)
    return model, (word if word is not None else Objective.of_model(model))


def load(path: str | Path, spec: str | None = None) -> tuple[ir.Model, Objective]:
    """Passes 1 and 2 for a .gol file (with its includes)."""
    with few_collections():
        return resolve_program(parse(path), str(path), spec)


def objective_for(model: ir.Model, spec, path: str | Path | None = None,
                  text: str | None = None) -> tuple[ir.Model, Objective]:
    """The objective for a model resolved already (the API's compile_model): an Objective as it is; a
    plain word or None without further work; an expression by resolving the program again with it
    (from `path` or `text`: the model does not keep its declarations)."""
    if isinstance(spec, tuple):
        return model, Objective.of(spec)
    word, extra = _objective_spec(spec)
    if word is not None:
        return model, word
    if extra is None:
        return model, Objective.of_model(model)
    return resolve_program(parse(path, text), model.path, spec)


def _objective_spec(spec: str | None):
    """(Objective, None) for a plain word, (None, declarations) for an expression, (None, None) for none."""
    if spec is None:
        return None, None
    spec = spec.strip()
    if spec in OBJECTIVE_WORDS:
        return Objective.word(spec), None
    sense, _, expr = spec.partition(" ")
    if sense not in SENSES or not expr.strip():
        raise UsageError(f"unknown objective {spec!r}",
                         hint="use makespan, none, actions, 'minimize EXPR' or 'maximize EXPR'")
    from tgolc.compiler.frontend.parser import parse_string
    return None, parse_string(f"{sense} {expr};", "<--objective>")


@contextmanager
def few_collections():
    """Run the enclosed work with the collector's thresholds at least COLLECTOR_THRESHOLDS, then put back
    the caller's. Nested or concurrent uses (threads share the collector) change nothing more: only the
    outermost raises them, and it restores them only if they are still what it set (a caller that changed
    them meanwhile keeps its own). A disabled collector (threshold 0) stays disabled."""
    before = gc.get_threshold()
    raised = tuple(max(mine, theirs) for mine, theirs in zip(COLLECTOR_THRESHOLDS, before))
    if before[0] == 0 or raised == before:
        yield
        return
    gc.set_threshold(*raised)
    try:
        yield
    finally:
        if gc.get_threshold() == raised:
            gc.set_threshold(*before)


# ---------------------------------------------------------------------------------------------
# the whole compile of a resolved model: passes 3 to 12
def compile_resolved(model: ir.Model, goal: Objective, options: Options, deadline: Deadline,
                     program: str) -> CompileResult:
    with few_collections():
        return _compile_resolved(model, goal, options, deadline, program)


def _compile_resolved(model: ir.Model, goal: Objective, options: Options, deadline: Deadline,
                      program: str) -> CompileResult:
    seconds: dict[str, float] = {}
    t0 = _time.monotonic()
    exact = Executable(model, goal, program, deadline)
    try:
        aut = automaton(model, deadline, horizon=grounding_horizon(options))  # 3, 4
        seconds["ground"] = _time.monotonic() - t0
        result, actions = solve_automaton(aut, goal, options, deadline, seconds, exact)  # 5 to 9
    except TimeLimitReached as e:
        seconds["total"] = _time.monotonic() - t0
        return CompileResult(Status.UNKNOWN, options.horizon, goal.name, seconds=seconds, message=f"unknown: {e.message}",
                             model=model, goal=goal)
    result.model, result.goal = model, goal
    if actions is not None and retime(result, actions, exact, deadline):  # 10
        shown = times(result, options)  # 11
        if options.check:
            check(result, deadline, options.times if shown else None)  # 12
    if exact.rejected:
        _report_rejected(result, exact.rejected)
    seconds["total"] = _time.monotonic() - t0
    return result


# ---------------------------------------------------------------------------------------------
# 3-4. ground and compress chains
def grounding_horizon(options: Options) -> int:
    """The most actions of the executions whose return stacks grounding unrolls beyond 64 frames: --horizon,
    else DEEP_STACK_HORIZON (the cost of grounding and compressing such a stack grows with its depth)."""
    return options.horizon if options.horizon is not None else DEEP_STACK_HORIZON


def automaton(model: ir.Model, deadline: Deadline, prefix=None, horizon: int | None = None):
    """The program's automaton with its chains compressed; with `prefix` (executed actions), the automaton
    of its continuations (None when the prefix walk does not model the program's state). `horizon`: the
    executions that matter have at most that many actions (deep return stacks are cut by it)."""
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground, world_actions

    world = world_actions(model, prefix or [])  # the exogenous actions that happened
    if world is None:
        return None
    aut = ground(model, deadline=deadline, world=world, horizon=horizon)
    if prefix is not None:
        from tgolc.compiler.passes.prefix import after_prefix
        aut = after_prefix(aut, prefix, world)
        if aut is None:
            return None
    return compress(aut, deadline=deadline)


# ---------------------------------------------------------------------------------------------
# 5. analyses
@dataclass(frozen=True)
class Bounds:
    """Execution lengths: in steps (a step is a chain of actions between choices) and in actions; None: none
    (shortest: no path ends; longest and most_actions: unbounded)."""

    shortest: int | None
    longest: int | None
    most_actions: int | None


def analyse(aut) -> Bounds:
    from tgolc.compiler.passes.horizon import action_bounds
    shortest, longest = action_bounds(aut)
    _, most_actions = action_bounds(aut, "actions")
    return Bounds(shortest, longest, most_actions)


# ---------------------------------------------------------------------------------------------
# 6. choose the encoding
def _supports(name: str):
    """The encoding's `supports(aut, objective) -> None | why not` (each encoder states what it serves)."""
    if name == "arcs":  # the arc form's module imports no numeric library (the exact search may need no MILP)
        from tgolc.compiler.backends.milp.arcform import supports
        return supports
    from tgolc.compiler.backends.milp.encode import supports
    return supports


def choose_encoding(aut, goal: Objective, encoding: str) -> str:
    """The encoding to use: the one asked for if it can serve the program and the objective (else a
    UsageError naming why), or for `auto` the first of AUTO_ORDER that can."""
    if encoding not in ENCODINGS:
        raise UsageError(f"unknown encoding {encoding!r}", hint=f"use one of {', '.join(ENCODINGS)}")
    if encoding != "auto":
        why = _supports(encoding)(aut, goal)
        if why is not None:
            raise UsageError(f"the {_ENCODING_NAMES[encoding]} encoding does not apply: {why}",
                             hint="use --encoding steps or auto")
        return encoding
    return next(name for name in AUTO_ORDER if _supports(name)(aut, goal) is None)


# ---------------------------------------------------------------------------------------------
# 7-9. encode, solve, map back
def solve_automaton(aut, goal: Objective, options: Options, deadline: Deadline, seconds: dict, executable=None):
    """Unroll, solve and decode, deepening the horizon when no bound is provable: (result, actions).
    `encoding`: `steps` (the step-indexed unrolling, for every program), `arcs` (one selector per edge,
    for programs that visit every control state at most once: compiler/backends/milp/arcs.py), `auto`
    (the first that supports the program and the objective)."""
    bounds = analyse(aut)
    run = _Run(aut, goal, options, seconds, deadline, executable)
    if choose_encoding(aut, goal, options.encoding) == "arcs":
        return run.arcs(bounds)
    if bounds.shortest is None and aut.within is not None:
        return CompileResult(Status.INFEASIBLE, aut.within, goal.name, seconds=seconds,
                             message=f"no execution within horizon {aut.within} (at most {aut.within} actions): no path "
                                     "of its control graph within it ends; longer executions may exist"), None
    if bounds.shortest is None:
        return CompileResult(Status.INFEASIBLE, None, goal.name, provably_bounded=True, seconds=seconds,
                             message="no execution: the program can never finish (no path of its control graph ends)"), None
    horizon, longest, most_actions = options.horizon, bounds.longest, bounds.most_actions
    if aut.within is not None and horizon is None:  # cut at deepening's last horizon: its longest path proves little
        longest = None
    if horizon is not None or longest is not None:
        h, most = (horizon, horizon) if horizon is not None else (max(longest, 0), None)
        result, actions = run.steps(h, most, most is None or (most_actions is not None and most >= most_actions))
        result.message = _message(result, [(h, most)])
        return result, actions
    return _deepen(run, max(bounds.shortest, 1), most_actions)


AFTER_SOLVE_SHARE = 0.1  # of --time-limit, kept from the solver for re-timing and checking its schedule (10, 12)
AFTER_SOLVE_LEAST = 1.0  # seconds: that reserve at least
# ... and at least this share of the seconds the command has spent before the solve: re-timing and checking
# a TSPTW tour take ~10% of the compile before them (n40-n60, 1.7 s of 17 s at load 4), so twice that
AFTER_SOLVE_PER_SPENT = 0.2


def _reserve(deadline: Deadline, left: float) -> float:
    """Seconds kept back, of `left`, for timing an answer exactly and checking it (the constants above)."""
    limit = deadline.seconds or left
    return min(max(AFTER_SOLVE_SHARE * limit, AFTER_SOLVE_LEAST, AFTER_SOLVE_PER_SPENT * (limit - left)), left / 2)


def _reserving(deadline: Deadline) -> Deadline:
    """The deadline less the reserve (_reserve) from now: what a phase may spend that must leave time for an
    answer already found to be timed and checked."""
    left = deadline.left()
    if left is None or deadline.at is None or type(deadline) is not Deadline:  # no limit, or a test's own deadline
        return deadline
    return Deadline(deadline.seconds, deadline.at - _reserve(deadline, max(left, 0.0)))


def solver_seconds(deadline: Deadline, phase: str) -> float | None:
    """The solver's time limit: what is left of the command's, less a reserve for timing its answer exactly
    and checking it. A solver given all of it stops at the deadline with an incumbent that then cannot be
    re-timed, and a schedule it found is reported `unknown` instead of `feasible` with its value. The
    reserve (the constants above) is never more than half the rest."""
    left = deadline.rest(phase)
    if left is None:
        return None
    return left - _reserve(deadline, left)


@dataclass
class _Run:
    """What every solve of one compile shares."""

    aut: object
    goal: Objective
    options: Options
    seconds: dict
    deadline: Deadline
    executable: object = None  # the exact check of an answer's action sequence (Executable), or None

    def expired(self) -> bool:
        return self.deadline.expired()

    @property
    def pruning(self) -> bool:
        """Prune the model by the time-bound LPs' float bounds? Not for an exact solver, whose `optimal`
        and `infeasible` rest on exact reasoning only (encode.exact_times)."""
        from tgolc.compiler.backends.milp.backend import EXACT_SOLVERS
        return self.options.solver.upper() not in EXACT_SOLVERS

    def milp(self, milp, emit: bool = False, judge=None):
        """Solve one MILP; `emit`: the program's own model (written to --emit-model, and its answers checked
        by `executable`), not a check's, whose answers `judge` checks if given (backend.solve's `executable`)."""
        from tgolc.compiler.backends.milp import backend
        if milp.stats.get("active_states", 1) == 0:  # no control state can finish within h steps: nothing to solve
            return backend.SolveResult(Status.INFEASIBLE, None, None, None, None, 0.0, self.options.solver)
        o = self.options
        solved = backend.solve(milp, o.solver, solver_seconds(self.deadline, "encoding"), o.gap, o.threads,
                               o.emit_model if emit else None, self.executable if emit else judge)
        self.seconds["solve"] = self.seconds.get("solve", 0) + solved.seconds
        return solved

    def encoded(self, encode, *args, deadline: Deadline | None = None, **kwargs):
        t1 = _time.monotonic()
        milp = encode(*args, deadline=deadline or self.deadline, pruning=self.pruning, **kwargs)
        self.seconds["encode"] = self.seconds.get("encode", 0) + _time.monotonic() - t1
        return milp

    def steps(self, h: int, most: int | None, bounded: bool):
        """The step MILP over h steps (and at most `most` actions): (result, actions); the solver's value
        goes in result.milp_objective."""
        from tgolc.compiler.backends.milp.encode import encode
        milp = self.encoded(encode, self.aut, h, self.goal, most)
        return self.answer(milp, most, bounded, lambda: encode(self.aut, h, self.goal, most, 0.0, deadline=self.deadline,
                                                               pruning=self.pruning))

    def arcs(self, bounds: Bounds):
        horizon = self.options.horizon
        bounded = horizon is None or (bounds.most_actions is not None and horizon >= bounds.most_actions)
        outcome = self.exact_search() if self.options.exact_search else None
        proven = self.proven_answer(outcome, horizon, bounded) if outcome is not None else None
        if proven is None and outcome is not None and outcome.why_stopped == "deadline":  # no time left for a MILP
            from tgolc.compiler.backends.milp.labels import PHASE
            proven = self.searched_answer(outcome, horizon, bounded, self.deadline.reached(PHASE).message)
        if proven is not None:
            result, actions = proven
        else:
            result, actions = self.arc_milp(outcome, horizon, bounded)
        if self.aut.within is not None:  # every path of the automaton: every execution of at most `within` actions
            result.horizon = horizon if horizon is not None else self.aut.within
        result.message = _message(result, [(result.horizon, result.horizon)] if result.horizon is not None else [])
        if "proof" in result.stats or "searched" in result.stats:
            result.message += f"; {result.stats.get('proof') or result.stats['searched']}"
        return result, actions

    def arc_milp(self, outcome, horizon: int | None, bounded: bool):
        """The arc MILP's answer, from the exact search's best path (if any) as its start. With such a path,
        the MILP is built under a deadline that keeps the reserve for re-timing and checking an answer
        (solver_seconds), and a MILP that runs out of time answers with the path (`feasible`), timed
        exactly and checked as every answer: not `unknown`, when an execution was found."""
        from tgolc.compiler.backends.milp.arcs import encode_arcs

        path = outcome is not None and outcome.path is not None
        try:
            milp = self.encoded(encode_arcs, self.aut, self.goal, horizon, start_path=outcome,
                                deadline=_reserving(self.deadline) if path else self.deadline)
            return self.answer(milp, horizon, bounded,
                               lambda: encode_arcs(self.aut, self.goal, horizon, 0.0, deadline=self.deadline,
                                                   pruning=self.pruning))
        except TimeLimitReached as e:
            why = e.message if self.deadline.expired() else \
                f"the time limit of {self.deadline.seconds:g} s left too little time to build and solve the MILP"
            found = self.searched_answer(outcome, horizon, bounded, why) if path else None
            if found is None:
                raise
            return found

    def exact_search(self):
        """The exact search over the arc model (backends/milp/labels.py): its Outcome, or None where it
        proves nothing (the program or objective is outside it: labels.refusal says why)."""
        from tgolc.compiler.backends.milp import labels
        from tgolc.compiler.backends.milp.arcform import ArcForm  # no MILP, no numeric library, unless it is needed

        t = _time.monotonic()
        found = labels.search(ArcForm(self.aut, self.goal), self.goal, self.options.horizon, self.deadline)
        self.seconds["exact_search"] = _time.monotonic() - t
        return None if isinstance(found, str) else found

    def proven_answer(self, outcome, horizon: int | None, bounded: bool):
        """(result, actions) when the exact search's outcome is a proof the answer can rest on, else None:
        it ran out of budget; --emit-model asks for the model the answer comes from (then the search gives
        only the start); or its schedule, timed exactly by the reference semantics, is not the value the
        search found (a defect of the search: the MILP answers instead, and nothing rests on the search)."""
        from tgolc.compiler.semantics.automaton import ActEdge, Decoded

        if not outcome.proven or self.options.emit_model:
            return None
        status = Status.OPTIMAL if outcome.path is not None else Status.INFEASIBLE
        stats = {"encoding": "arcs", "proof": f"proven by the exact search over the arc model, {outcome.labels} labels",
                 "labels": outcome.labels}
        result = CompileResult(status, horizon, self.goal.name, stats=stats, seconds=self.seconds,
                               provably_bounded=bounded and self.aut.within is None)
        if outcome.path is None:
            return result, None
        actions = Decoded(e for e in outcome.path if isinstance(e, ActEdge))  # as ArcModel.decode gives them
        result.milp_objective = float(outcome.value)
        if self.executable is not None:
            from tgolc.runtime.search import TimeUp
            try:
                retimed = self.executable.retime(actions, result.milp_objective)
            except TimeUp:
                retimed = None
            if retimed is None or (self.goal.kind == ObjectiveKind.MAKESPAN and retimed.objective != outcome.value):
                return None
        return result, actions

    def searched_answer(self, outcome, horizon: int | None, bounded: bool, why: str):
        """(result, actions): the exact search's best path as a `feasible` answer, when the time limit left
        no way to prove more (`why`); its value and status are the re-timing's (pipeline step 10). None when
        the reference semantics cannot execute the path (a defect of the search: nothing rests on it)."""
        from tgolc.compiler.semantics.automaton import ActEdge, Decoded
        from tgolc.runtime.search import TimeUp

        note = (f"{why}: this is the best execution the exact search over the arc model found "
                f"({outcome.labels} labels), not proven optimal")
        stats = {"encoding": "arcs", "searched": note, "labels": outcome.labels}
        result = CompileResult(Status.FEASIBLE, horizon, self.goal.name, stats=stats, seconds=self.seconds,
                               provably_bounded=bounded and self.aut.within is None)
        result.milp_objective = float(outcome.value)
        actions = Decoded(e for e in outcome.path if isinstance(e, ActEdge))  # as ArcModel.decode gives them
        if self.executable is not None:
            try:
                if self.executable.retime(actions, result.milp_objective) is None:  # kept for step 10
                    return None
            except TimeUp:  # no time left to time it: step 10 says so (`unknown`)
                pass
        return result, actions

    def answer(self, milp, horizon: int | None, bounded: bool, closure):
        """Solve the program's MILP and make its status honest; `closure()`: the same model without the
        strict inequalities' margin. (result, the action sequence to report or None)."""
        solved = self.milp(milp, emit=True)
        # an automaton cut by the horizon (`within`) holds no proof about longer executions
        result = CompileResult(solved.status, horizon, self.goal.name, gap=solved.gap, stats=milp.stats,
                               seconds=self.seconds, provably_bounded=bounded and self.aut.within is None)
        _assumed_bound(result, milp)
        exact_strict = milp.margin_proven or solved.strict  # no margin, or one that loses nothing
        actions = None
        if solved.values is not None:
            result.bound_active = milp.bound_active(solved.values)
            actions = milp.decode(solved.values)  # 9: through the encoding's and the chains' back-maps
        result.milp_objective = solved.objective

        def relaxed(judge):
            m = closure()
            return m, self.milp(m, judge=judge)
        if result.status == Status.INFEASIBLE and not exact_strict:
            actions = _behind_margin(result, relaxed, self.executable, self.goal)
        elif result.status == Status.OPTIMAL and not exact_strict:
            actions = _confirm_optimal(result, actions, relaxed, self.executable, self.goal)
        return result, actions


def _assumed_bound(result: CompileResult, milp) -> None:
    """A model whose time bound is not proven proves nothing: no `optimal`, no `infeasible`."""
    result.bound_proven = milp.bound_proven
    if milp.bound_proven:
        return
    result.bound_note = milp.bound_why
    if result.status == Status.OPTIMAL:
        result.status = Status.FEASIBLE
    elif result.status == Status.INFEASIBLE:
        result.status = Status.UNKNOWN
        result.unproven_infeasible = True


def _margin_unproven(result: CompileResult) -> None:
    from tgolc.compiler.backends.milp.encode import EPS
    result.status = Status.UNKNOWN
    result.unproven_infeasible = True
    result.bound_note = (f"no execution keeps its strict inequalities {EPS:g} apart, but without that margin the "
                         "model has one: strict inequalities closer than that may allow an execution")


def _judged_closure(closure, exact, goal: Objective):
    """Solve the closure (the model with margin 0), `closure(judge)`, its answers judged exactly: an answer
    whose action sequence, re-timed, attains its optimum is accepted; one that is no execution is cut off, and
    one whose optimum is open is cut off too but kept aside with its infimum (supremum). (milp, solved, the
    kept (Retimed, actions) with the best open bound or None, the closure's optimum or None)."""
    opened: list[tuple] = []  # (Retimed, actions) of closure answers whose optimum is open

    def attained(found) -> bool:
        retimed = exact.retime(found)
        if retimed is not None and not retimed.attained and retimed.bound is not None:
            opened.append((retimed, found))
        return retimed is not None and retimed.attained

    milp, solved = closure(attained if exact is not None else None)
    best_open = None
    for retimed, found in opened:
        if best_open is None or (retimed.bound > best_open[0].bound if goal.maximize else retimed.bound < best_open[0].bound):
            best_open = (retimed, found)
    value = solved.objective if solved.status == Status.OPTIMAL and solved.values is not None else None
    return milp, solved, best_open, value


def _behind_margin(result: CompileResult, closure, exact, goal: Objective):
    """An `infeasible` model whose strict inequalities' margin (encode.EPS) is not proven to lose nothing
    (TimeBound.margin) proves nothing alone: the closure (margin 0) holds every execution. Its answers are
    judged exactly (`_judged_closure`: one that is no execution is cut off, one whose optimum is open
    kept aside with its bound). The closure then infeasible with nothing kept aside: `infeasible` stands.
    Its optimum attained by an execution: that is the optimum the margin hid (`optimal`). An open bound
    better than the rest: the infimum (supremum) no execution attains (left `optimal` for `_exact_status`,
    which says so once the schedule is timed). Any other execution found: `feasible`. Else `unknown`.
    Returns the action sequence to report, or None."""
    from tgolc.runtime.search import TimeUp

    try:
        milp, solved, best_open, value = _judged_closure(closure, exact, goal)
        if value is None and best_open is None:
            if solved.status == Status.INFEASIBLE:
                return None  # no execution even without the margin
        elif value is not None and (best_open is None or not _better(float(best_open[0].bound), value, goal)):
            found = milp.decode(solved.values)
            retimed = exact.retime(found, value) if exact is not None else None
            if retimed is not None:
                result.bound_active = milp.bound_active(solved.values)
                result.milp_objective = value
                if retimed.attained and (goal.kind == ObjectiveKind.NONE or _close(retimed.objective, value)):
                    result.status = Status.OPTIMAL  # the closure's optimum, and an execution's (any, with no objective)
                else:
                    result.status = Status.FEASIBLE
                    result.margin_note = _margin_bound_note(goal, value)
                return found
        else:  # an open bound is the best: optimal if the closure was solved to the end, else only feasible
            retimed, found = best_open
            result.milp_objective = float(retimed.bound)
            result.status = Status.OPTIMAL if solved.status in (Status.OPTIMAL, Status.INFEASIBLE) else Status.FEASIBLE
            return found
    except TimeUp:  # no time left to judge the closure's answers
        pass
    _margin_unproven(result)
    return None


def _confirm_optimal(result: CompileResult, actions, closure, exact, goal: Objective):
    """An `optimal` of a model whose strict inequalities' margin (encode.EPS) is not proven to lose nothing
    (TimeBound.margin) holds only if the closure (the model with margin 0) has no better optimum: the closure's
    optimum bounds every execution's objective. `closure(judge)` solves it, `judge(actions)` accepting an answer
    whose action sequence, re-timed exactly, attains its optimum; a rejected one is cut off and the closure
    solved again, and one whose optimum is open is kept aside with its infimum (supremum). Then: the closure's
    optimum no better than the answer, the answer stands; attained by an accepted sequence and better than
    every open bound, that sequence is the optimum; an open bound better than the rest is the infimum no
    execution attains (`feasible`, with the better of the two schedules); otherwise `feasible`, with the bound
    the closure proves. Returns the action sequence to report."""
    from tgolc.runtime.search import TimeUp

    try:
        milp, solved, best_open, value = _judged_closure(closure, exact, goal)
        if value is not None and (best_open is None or not _better(float(best_open[0].bound), value, goal)):
            if not _better(value, result.milp_objective, goal):
                return actions  # no execution is better than the answer: it is the optimum
            found = milp.decode(solved.values)
            retimed = exact.retime(found, value) if exact is not None else None
            if retimed is not None and retimed.attained and _close(retimed.objective, value):
                result.milp_objective = value  # the closure's optimum is an execution's: the true optimum
                result.bound_active = milp.bound_active(solved.values)
                return found
        elif best_open is not None and (value is not None or solved.status == Status.INFEASIBLE):
            return _open_optimum(result, actions, best_open, exact, goal)
    except TimeUp:  # no time left to judge: the bound alone
        value = None
    result.status = Status.FEASIBLE
    result.margin_note = _margin_bound_note(goal, value)
    return actions


def _open_optimum(result: CompileResult, actions, best_open, exact, goal: Objective):
    """No execution attains `best_open`'s bound, the best over the closure: the answer is `feasible`, shown by
    whichever is better, the answer's schedule or one near the open bound (then `_exact_status` says so)."""
    retimed, found = best_open
    mine = exact.retime(actions)
    if mine is None or not _better(float(mine.objective), float(retimed.objective), goal):
        result.milp_objective = float(retimed.bound)
        return found  # still `optimal` here: `_exact_status` reports the open bound once this schedule is timed
    kind = "infimum" if goal.sense == "min" else "supremum"
    result.status = Status.FEASIBLE
    result.attained = False
    result.margin_note = (f"the {kind} {retimed.bound} is not attained (a strict inequality leaves it open), so no "
                          f"schedule is optimal; this one has {mine.objective}")
    return actions


def _close(exact, value: float | None) -> bool:
    """Is the exact value the solver's (floating point) one, within the solver's tolerances?"""
    if exact is None or value is None:
        return False
    return abs(float(exact) - value) <= 1e-6 * max(1.0, abs(value))


def _margin_bound_note(goal: Objective, bound: float | None) -> str:
    from tgolc.compiler.backends.milp.encode import EPS
    why = f"strict inequalities are kept {EPS:g} apart in the model, and without that margin"
    if bound is None:
        return f"{why} the model was not solved to optimality, so a better execution may exist"
    better = "larger" if goal.maximize else "smaller"
    return f"{why} its optimum is {bound:.6g}: an execution with a {better} {goal.name} (not beyond that) may exist"


def _deepen(run: _Run, h: int, most_actions: int | None):
    """Iterative deepening over h, 2h, 4h, ... actions. After the first horizon with a schedule, deepen
    while the best value improves, at most DEEPER_AFTER_FIRST more times; `optimal` only where an argument
    covers every longer execution (`_longer_cannot_win`), else `feasible`, best within the last horizon."""
    best, best_actions, tried, last, first = None, None, [], None, None
    limit = run.aut.within  # an automaton cut by grounding has no execution of more actions to look for
    h = min(h, limit) if limit is not None else h
    while h <= (limit or MAX_DEEPENING):
        result, actions = run.steps(h, h, most_actions is not None and h >= most_actions)
        tried.append(h)
        last = result
        if actions is not None:
            improved = best is None or _better(result.milp_objective, best.milp_objective, run.goal)
            if improved:
                best, best_actions = result, actions
            first = first or h
            best.horizon = h
            best.provably_bounded = best.provably_bounded or result.provably_bounded  # h covers every execution
            if best.status == Status.OPTIMAL and (best.provably_bounded or _longer_cannot_win(run, h, best)):
                break
            if not improved or run.expired() or h >= first * 2 ** DEEPER_AFTER_FIRST:
                break
        elif run.expired() or (result.status == Status.UNKNOWN and not result.unproven_infeasible):  # the time limit
            break
        if limit is not None and h >= limit:
            break
        h = min(h * 2, limit) if limit is not None else h * 2
    if best is None:
        last.message = _message(last, [(t, t) for t in tried])
        return last, None
    within = run.aut.within
    if within is not None and best.status == Status.OPTIMAL and (best.provably_bounded or best.longer_checked):
        # the proof over longer executions holds on an automaton that has every execution of at most `within`
        best.provably_bounded = best.longer_checked = False
        best.horizon = within
        best.message = _message(best, [(t, t) for t in tried])
    elif best.status == Status.OPTIMAL and not (best.provably_bounded or best.longer_checked):
        best.status = Status.FEASIBLE
        best.message = (f"best within horizon {best.horizon}: no proof covers executions of more than "
                        f"{best.horizon} actions, which may be better")
    else:
        best.message = _message(best, [(t, t) for t in tried])
    return best, best_actions


def _better(a: float | None, b: float | None, goal: Objective) -> bool:
    if a is None or b is None:
        return False
    tol = 1e-9 * max(1.0, abs(a), abs(b))
    return a > b + tol if goal.maximize else a < b - tol


def _longer_cannot_win(run: _Run, h: int, best: CompileResult) -> bool:
    """Can no execution with more than h actions beat `best`? `actions`: it has more actions than `best`;
    `none`: every execution is as good; makespan (or minimising `now` plus a constant): time never goes back,
    so such an execution ends no earlier than the least end time of a run of h + 1 actions (a relaxation:
    encode_prefixes, without the strict inequalities' margin), and if that is no earlier than `best`'s, it
    cannot win."""
    from tgolc.compiler.backends.milp.encode import encode_prefixes
    if not run.goal.valued:
        best.longer_checked = True
        return True
    scale = _end_time_objective(run)
    if scale is None:
        return False
    milp = run.encoded(encode_prefixes, run.aut, h + 1, h + 1)
    solved = run.milp(milp)
    if not milp.bound_proven or solved.status not in (Status.OPTIMAL, Status.INFEASIBLE):
        return False
    if solved.status == Status.INFEASIBLE:  # no run has h + 1 actions: every execution has at most h
        best.provably_bounded = True
        return True
    a, c = scale
    reachable = a * solved.objective + c  # the best value an execution of more than h actions can have
    if not _better(reachable, best.milp_objective, run.goal):
        best.longer_checked = True
        best.longer_note = f"executions of more than {h} actions end no earlier than {solved.objective:.6g}"
        return True
    return False


def _end_time_objective(run: _Run) -> tuple[float, float] | None:
    """(a, c) when the objective is a * (end time) + c and a later end is worse (makespan: (1, 0)), else None."""
    goal = run.goal
    if goal.kind == ObjectiveKind.MAKESPAN:
        return 1.0, 0.0
    if goal.kind != ObjectiveKind.EXPR:
        return None
    from tgolc.compiler.backends.milp.encode import objective_expression
    from tgolc.compiler.semantics.automaton import NOW
    lin = objective_expression(run.aut, goal.expr)
    if set(lin.coeffs) != {NOW} or (lin.coeffs[NOW] > 0) != (goal.expr.sense == "minimize"):
        return None
    return float(lin.coeffs[NOW]), float(lin.const)


def _message(r: CompileResult, horizons) -> str:
    assumed = "" if r.bound_proven else f" (the model's time bound {r.stats.get('time_bound', 0):g} is assumed, not proven: {r.bound_note})"
    if r.status == Status.OPTIMAL:
        if r.longer_checked and not r.provably_bounded:
            return f"optimal over every execution: none with at most {r.horizon} actions is better, and {r.longer_note}"
        within = "" if r.provably_bounded else f" among executions of at most {r.horizon} actions"
        return f"optimal{within}"  # the time bound is proven: reaching it loses nothing
    if r.status == Status.FEASIBLE:
        if r.margin_note:
            within = "" if r.provably_bounded else f"among executions of at most {r.horizon} actions, "
            return within + r.margin_note
        if not r.bound_proven and r.gap in (None, 0.0):
            return "best with every time inside the model's bound" + assumed
        return f"feasible, gap {r.gap:.3g}" if r.gap is not None else "feasible (stopped before optimality was proven)"
    if r.status == Status.INFEASIBLE:
        if r.provably_bounded:
            return "infeasible: the program has no execution (its executions are provably bounded, and none fits)"
        tried = [m for _, m in horizons if m is not None and m <= (r.horizon or 0)]
        return (f"no execution within horizon {r.horizon} (at most {r.horizon} actions; tried {', '.join(map(str, tried))}); "
                "longer executions may exist")
    if r.unproven_infeasible and not r.bound_proven:
        within = f" of at most {r.horizon} actions" if r.horizon is not None else ""
        return f"unknown: no execution{within} with every time inside the model's bound, which proves nothing" + assumed
    if r.unproven_infeasible:
        return f"unknown: {r.bound_note}"
    return "unknown: the time limit was reached before any schedule was found"


# ---------------------------------------------------------------------------------------------
# 10. exact re-timing: of every solver answer (the backend excludes a rejected one by a cut), then of the one shown
class Executable:
    """The exact check of a solver's answer (runtime/retime.py: can the reference semantics execute its
    action sequence?), given to the backend, which excludes a rejected answer by a cut and solves
    again. It keeps the last re-timing (so `retime` does not repeat it) and the rejected sequences."""

    def __init__(self, model: ir.Model, goal: Objective, program: str, deadline: Deadline | None = None):
        self.model, self.goal, self.program, self.deadline = model, goal, program, deadline
        self.rejected: list[str] = []
        self.last: tuple | None = None
        self.seconds = 0.0

    def retime(self, actions, value: float | None = None):
        """The exact re-timing of the answer's action sequence. A decoded answer (automaton.Decoded) names
        the objects its typed `pi` variables take: the re-timing follows those bindings (the solver's
        derivation, one LP) and searches every branch only if they fail. `value`: the solver's objective
        value for this answer; a hinted re-timing whose value is not the solver's is redone over every
        branch, so that the value reported (and judged against the solver's) is the sequence's best."""
        from tgolc.compiler.passes.numargs import is_unknown_argument

        # a numeric argument over unknowns (a `pi` over reals, `now`, a fluent) is free: the re-timing solves
        # it exactly with the times, as the MILP did with its columns; a computed one is its number
        seq = [(a.name, tuple(None if is_unknown_argument(x) else str(x) for x in a.args)) for a in actions]
        hints = getattr(actions, "scopes", None)
        if self.last is None or self.last[0] != seq:
            self.last = (seq, self._timed(seq, hints))
        found = self.last[1]
        if found is not None and found.hinted and value is not None and self.goal.valued \
                and not _close(found.objective, value):
            self.last = (seq, found := self._timed(seq, None))
        return found

    def _timed(self, seq, hints):
        from tgolc.runtime.retime import retime

        t = _time.monotonic()
        at = self.deadline.at if self.deadline is not None else None
        try:
            return retime(self.model, seq, self.goal, self.program, deadline=at, hints=hints)
        finally:
            self.seconds += _time.monotonic() - t

    def __call__(self, actions) -> bool:
        from tgolc.runtime.search import TimeUp

        try:
            if self.retime(actions) is not None:
                return True
        except TimeUp:  # no time left to judge it: `retime` reports the answer as unknown
            return True
        self.rejected.append(", ".join(map(str, actions)) or "no action")
        return False


def retime(result: CompileResult, actions, exact: Executable, deadline: Deadline) -> bool:
    """The schedule of the action sequence, timed exactly, into `result` (False: no time was left for it)."""
    from tgolc.runtime.search import TimeUp

    try:
        retimed = exact.retime(actions, result.milp_objective)
    except TimeUp:  # the solver's times are floats: no schedule is shown until they are exact
        result.seconds["retime"] = exact.seconds
        result.message = (f"unknown: {deadline.reached('timing exactly the schedule the solver found').message} "
                          f"(the solver called it {result.status})")
        result.status = Status.UNKNOWN
        return False
    if retimed is None:
        shown = ", ".join(str(a) for a in actions)
        raise InternalError("the MILP chose an action sequence that the reference semantics cannot execute", None,
                            notes=[f"sequence: {shown}"])
    sched = retimed.schedule
    result.schedule, result.objective = sched, retimed.objective
    _exact_status(result, retimed, exact.goal)
    sched.status = result.status
    result.seconds["retime"] = exact.seconds
    return True


def _exact_status(result: CompileResult, retimed, goal: Objective) -> None:
    """The status once the exact semantics has timed the chosen sequence: `unbounded` when the objective
    has no bound on it (a proof, whatever the MILP's box: the schedule is an execution, and its times can
    push the objective past any value); `feasible` when the optimum is an infimum no schedule attains."""
    if retimed.attained:
        return
    result.attained = False
    if goal.kind == ObjectiveKind.EXPR and retimed.bound is None:
        more = "larger" if goal.maximize else "smaller"
        result.status = Status.UNBOUNDED
        result.message = (f"unbounded: the objective has no {'maximum' if goal.maximize else 'minimum'}; "
                          f"this action sequence's times make it arbitrarily {more} (this schedule has {retimed.objective})")
        return
    if result.status == Status.OPTIMAL:
        kind = "infimum" if goal.sense == "min" else "supremum"
        what = f"the {kind} {retimed.bound}" if retimed.bound is not None else f"the {kind}"
        result.message = (f"{what} is not attained (a strict inequality leaves it open), so no schedule is "
                          f"optimal; this one has {retimed.objective}")
        result.status = Status.FEASIBLE


def _report_rejected(result: CompileResult, rejected: list[str]) -> None:
    """Say in the result which answers of the solver the exact semantics rejected, and what that means."""
    n = len(rejected)
    shown = "; ".join(rejected[:3]) + ("; ..." if n > 3 else "")
    what = (f"the solver's first answer ({shown}) is" if n == 1 else f"{n} answers of the solver ({shown}) are") + \
        " not executable under the exact semantics (a solver tolerance let a row slip)"
    result.stats["rejected_answers"] = n
    if result.status == Status.UNKNOWN:
        result.message = f"unknown: {what}; the compiler gave up after excluding them by cuts and solving again"
    else:
        cut = "it was excluded by a cut" if n == 1 else "they were excluded by cuts"
        result.message += f"; {what}: {cut} and the model solved again with tighter tolerances, so this holds " \
                          "over every execution"


# ---------------------------------------------------------------------------------------------
# 11. times to taste and slack, for the same action sequence (one timeline of it for both)
def times(result: CompileResult, options: Options) -> bool:
    """--times POLICY and --slack on the exact schedule: True when the schedule shown is re-timed."""
    if options.times not in TIMES:
        raise UsageError(f"unknown --times policy {options.times!r}", hint=f"use one of {', '.join(TIMES)}")
    if options.times == "earliest" and not options.slack:
        return False
    from tgolc.runtime.slack import branch_times, retimed, slack

    branches = branch_times(result.model, result.schedule, result.goal)
    if options.times != "earliest":
        new, result.notes = retimed(result.model, result.schedule, result.goal, options.times, branches=branches)
        new.status = result.schedule.status
        new.derivation = result.schedule.derivation  # the same actions, so the same derivation: the checker's hint
        new.hints = result.schedule.hints
        result.schedule = new
    if options.slack:
        result.slack = slack(result.model, result.schedule, result.goal, branches=branches)
    return options.times != "earliest"


# ---------------------------------------------------------------------------------------------
# 12. the trace checker, on the schedule shown
def check(result: CompileResult, deadline: Deadline, policy: str | None = None) -> None:
    """Check the schedule (a rejection is a compiler bug); `policy`: it was re-timed by --times POLICY."""
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.search import TimeUp

    sched = result.schedule
    t = _time.monotonic()
    try:
        verdict = check_schedule(result.model, sched, deadline=deadline.at)
    except TimeUp:
        result.seconds["check"] = _time.monotonic() - t
        result.message += f"; unchecked: {deadline.reached('checking it').message}"
        return
    result.seconds["check"] = _time.monotonic() - t
    result.check = verdict
    if verdict.valid:
        return
    if policy is not None:
        raise InternalError(f"the --times {policy} schedule is rejected by the checker", None, notes=[verdict.render()])
    raise InternalError("the compiled schedule is rejected by the trace checker (a compiler bug)", None,
                        notes=["compiler: " + ", ".join(str(a) for a in sched.actions),
                               "checker: " + verdict.render()])
