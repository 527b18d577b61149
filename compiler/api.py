"""The Python API: load a program, interpret it, check a schedule, compile it."""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from tgolc.compiler.deadline import Deadline
from tgolc.compiler.errors import InternalError, TimeLimitReached, UsageError
from tgolc.compiler.frontend.parser import parse_file, parse_string
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.resolve import resolve


def load_model(path: str | Path) -> ir.Model:
    """Parse and resolve a .gol file (with its includes)."""
    return resolve(parse_file(path), str(path))


def load_model_text(text: str, name: str = "<string>") -> ir.Model:
    return resolve(parse_string(text, name), name)


# ---------------------------------------------------------------------------------------------
# compile -> solve -> decode -> exact times -> check: the pipeline, written once, top to bottom
OBJECTIVES = ("makespan", "none", "actions")
MAX_DEEPENING = 1024
DEEPER_AFTER_FIRST = 2  # deepening goes on this many doublings past the first horizon with a schedule, while it improves


@dataclass
class CompileResult:
    status: str  # optimal | feasible | infeasible | unbounded | unknown
    horizon: int | None  # the most actions considered; None: every execution (the bound is provable)
    objective_name: str
    objective: object = None  # exact value (Fraction) of the schedule's objective
    schedule: object = None  # runtime.trace.Schedule
    gap: float | None = None
    bound_active: bool = False
    provably_bounded: bool = False  # every execution has at most `horizon` actions
    stats: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)
    check: object = None  # runtime.checker.CheckResult
    message: str = ""
    attained: bool = True  # False: the optimum is an infimum (supremum) no schedule reaches
    bound_proven: bool = True  # False: the model's time bound is assumed (passes/timebounds.py)
    bound_note: str = ""  # why it is not proven
    longer_checked: bool = False  # deepening: no execution longer than `horizon` can beat this one
    longer_note: str = ""
    milp_objective: float | None = None  # the solver's value (floating point), for comparing horizons
    unproven_infeasible: bool = False  # `unknown`: the model is infeasible, but its time bound is assumed

    def _repr_html_(self) -> str:
        """Status, objective and model size, then the schedule's table (notebooks)."""
        from html import escape

        value = "" if self.objective is None else f" = {self.objective}"
        head = f"<b>{escape(self.status)}</b>: {escape(self.objective_name + value)}"
        if self.message and self.message != self.status:
            head += f" ({escape(self.message)})"
        s = self.stats
        size = (f"{s['variables']} variables ({s.get('binaries')} binary), {s.get('rows')} rows; "
                f"solved in {self.seconds.get('solve', 0):.2f} s" if s.get("variables") is not None else "")
        if self.check is not None:
            size += f"; checked: {'valid' if self.check.valid else 'INVALID'}"
        table = self.schedule._repr_html_() if self.schedule is not None else ""
        return f'<div class="tgolc-result"><p>{head}</p>' + (f"<p>model: {escape(size)}</p>" if size else "") + f"{table}</div>"

    def _repr_svg_(self) -> str | None:
        """The schedule's Gantt chart (notebooks); None without a schedule."""
        return None if self.schedule is None else self.schedule._repr_svg_()


def _objective(model: ir.Model, spec: str | None, path: str | Path | None, text: str | None):
    """('makespan'|'none'|'actions', None) or ('expr', ir.Objective), and the model to use."""
    if spec is None:
        return (("expr", model.objective) if model.objective else ("makespan", None)), model
    spec = spec.strip()
    if spec in OBJECTIVES:
        return (spec, None), model
    sense, _, expr = spec.partition(" ")
    if sense not in ("minimize", "maximize") or not expr.strip():
        raise UsageError(f"unknown objective {spec!r}",
                         hint="use makespan, none, actions, 'minimize EXPR' or 'maximize EXPR'")
    decls = parse_file(path) if path is not None else parse_string(text or "")
    from tgolc.compiler.frontend import ast
    extra = parse_string(f"{sense} {expr};", "<--objective>")
    decls = tuple(d for d in decls if not isinstance(d, ast.ObjectiveDecl)) + extra
    model = resolve(decls, model.path)
    return ("expr", model.objective), model


def compile_file(path: str | Path, **options) -> CompileResult:
    """Compile a .gol file to one MILP, solve it, and return its schedule checked by the runtime."""
    return compile_model(load_model(path), path=path, **options)


def compile_model(model: ir.Model, *, horizon: int | None = None, objective: str | None = None,
                  solver: str = "HIGHS", time_limit: float | None = None, gap: float = 0.0,
                  threads: int | None = None, emit_model: str | None = None, check: bool = True,
                  path: str | Path | None = None, text: str | None = None, encoding: str = "auto",
                  deadline: Deadline | None = None) -> CompileResult:
    """`time_limit` (seconds) bounds every phase; `deadline` instead, when the caller's clock started
    earlier (the command line starts it before it reads the program)."""
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground

    deadline = deadline or Deadline.after(time_limit)
    seconds: dict[str, float] = {}
    t0 = _time.monotonic()
    obj, model = _objective(model, objective, path, text)
    try:
        aut = compress(ground(model, deadline=deadline), deadline=deadline)
        seconds["ground"] = _time.monotonic() - t0
        exact = _Executable(model, obj, str(path or model.path), deadline)
        result, actions = _solve_automaton(aut, obj, horizon, solver, deadline, gap, threads, emit_model, seconds,
                                           encoding, exact)
    except TimeLimitReached as e:
        seconds["total"] = _time.monotonic() - t0
        return CompileResult("unknown", horizon, _obj_name(obj), seconds=seconds, message=f"unknown: {e.message}")
    if actions is not None:
        _finish(result, model, actions, obj, exact, check, deadline)
    if exact.rejected:
        _report_rejected(result, exact.rejected)
    seconds["total"] = _time.monotonic() - t0
    return result


@dataclass
class Continuation:
    """What `continue_model` found: the whole action sequence (the prefix, then the rest), untimed."""

    status: str  # optimal | feasible | infeasible | unknown | unsupported
    steps: list[tuple[str, tuple[str, ...]]] | None
    provably_bounded: bool
    message: str
    stats: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)


def continue_model(model: ir.Model, executed: list, objective: tuple = ("makespan", None), *,
                   solver: str = "HIGHS", time_limit: float | None = None, horizon: int | None = None,
                   max_actions: int | None = None) -> Continuation:
    """The best continuation of an executed prefix (actions with observed times): the MILP of every
    continuation, with the prefix fixed (compiler/passes/prefix.py), solved once. The caller times
    and checks the sequence (runtime/monitor.py does, deviations included). `unsupported` when the
    prefix walk meets something it does not model: use the interpreter's search then.
    `max_actions`: the most actions the continuation may add (the monitor's --max-extra): the
    horizon when the continuations are not provably that short."""
    from tgolc.compiler.passes.chains import compress
    from tgolc.compiler.passes.ground import ground
    from tgolc.compiler.passes.horizon import action_bounds
    from tgolc.compiler.passes.prefix import after_prefix

    deadline = Deadline.after(time_limit)
    seconds: dict[str, float] = {}
    t0 = _time.monotonic()
    try:
        rest = after_prefix(ground(model, deadline=deadline), executed)
        if rest is None:
            return Continuation("unsupported", None, False, "the prefix walk does not model this program's state")
        aut = compress(rest, deadline=deadline)
        seconds["ground"] = _time.monotonic() - t0
        if max_actions is not None and horizon is None:
            _, most = action_bounds(aut, "actions")
            horizon = None if most is not None and most <= max_actions else max_actions
        result, actions = _solve_automaton(aut, objective, horizon, solver, deadline, 0.0, None, None, seconds)
    except TimeLimitReached as e:
        return Continuation("unknown", None, False, f"unknown: {e.message}", seconds=seconds)
    steps = None
    if actions is not None:
        steps = [(a.name, tuple(map(str, a.args))) for a in executed] + \
                [(a.name, tuple(map(str, a.args))) for a in actions]
    seconds["total"] = _time.monotonic() - t0
    return Continuation(result.status, steps, result.provably_bounded, result.message, result.stats, seconds)


ENCODINGS = ("auto", "steps", "arcs")
AUTO_ORDER = ("arcs", "steps")
_ENCODING_NAMES = {"arcs": "arc", "steps": "step"}  # `auto`: the first encoding that supports the program and its objective


def _supports(name: str):
    """The encoding's `supports(aut, objective) -> None | why not` (each encoder states what it serves)."""
    from tgolc.compiler.backends.milp import arcs, encode
    return {"arcs": arcs.supports, "steps": encode.supports}[name]


def choose_encoding(aut, obj, encoding: str) -> str:
    """The encoding to use: the one asked for if it can serve the program and the objective (else a
    UsageError naming why), or for `auto` the first of AUTO_ORDER that can."""
    if encoding not in ENCODINGS:
        raise UsageError(f"unknown encoding {encoding!r}", hint=f"use one of {', '.join(ENCODINGS)}")
    if encoding != "auto":
        why = _supports(encoding)(aut, obj)
        if why is not None:
            raise UsageError(f"the {_ENCODING_NAMES[encoding]} encoding does not apply: {why}",
                             hint="use --encoding steps or auto")
        return encoding
    return next(name for name in AUTO_ORDER if _supports(name)(aut, obj) is None)


def _solve_automaton(aut, obj, horizon, solver, deadline: Deadline, gap, threads, emit_model, seconds, encoding="auto",
                     executable=None):
    """Unroll, solve and decode, deepening the horizon when no bound is provable: (result, actions).
    `encoding`: `steps` (the step-indexed unrolling, for every program), `arcs` (one selector per edge,
    for programs that visit every control state at most once: compiler/backends/milp/arcs.py), `auto`
    (the first that supports the program and the objective)."""
    from tgolc.compiler.passes.horizon import action_bounds

    if choose_encoding(aut, obj, encoding) == "arcs":
        return _solve_arcs(aut, obj, horizon, solver, deadline, gap, threads, emit_model, seconds, executable)
    shortest, longest = action_bounds(aut)  # in steps: one step is a chain of actions between choices
    _, most_actions = action_bounds(aut, "actions")
    if shortest is None:
        return CompileResult("infeasible", None, _obj_name(obj), provably_bounded=True, seconds=seconds,
                             message="no execution: the program can never finish (no path of its control graph ends)"), None
    run = _Run(aut, obj, solver, gap, threads, emit_model, seconds, deadline, executable)
    if horizon is not None or longest is not None:
        h, most = (horizon, horizon) if horizon is not None else (max(longest, 0), None)
        result, actions = run.solve(h, most, most is None or (most_actions is not None and most >= most_actions))
        result.message = _message(result, [(h, most)])
        return result, actions
    return _deepen(run, max(shortest, 1), most_actions)


@dataclass
class _Run:
    """What every solve of one compile shares."""

    aut: object
    obj: tuple
    solver: str
    gap: float
    threads: int | None
    emit_model: str | None
    seconds: dict
    deadline: Deadline
    executable: object = None  # the exact check of an answer's action sequence (_Executable), or None

    def expired(self) -> bool:
        return self.deadline.expired()

    def milp(self, milp, emit: bool = False):
        """Solve one MILP; `emit`: the program's own model (written to --emit-model, and its answers checked
        by `executable`), not a check's."""
        from tgolc.compiler.backends.milp import backend
        if milp.stats.get("active_states", 1) == 0:  # no control state can finish within h steps: nothing to solve
            return backend.SolveResult("infeasible", None, None, None, None, 0.0, self.solver)
        solved = backend.solve(milp, self.solver, self.deadline.rest("encoding"), self.gap, self.threads,
                               self.emit_model if emit else None, self.executable if emit else None)
        self.seconds["solve"] = self.seconds.get("solve", 0) + solved.seconds
        return solved

    def solve(self, h: int, most: int | None, bounded: bool):
        """The step MILP over h steps (and at most `most` actions): (result, actions); the solver's value
        goes in result.milp_objective."""
        from tgolc.compiler.backends.milp.encode import encode
        t1 = _time.monotonic()
        milp = encode(self.aut, h, self.obj, most, deadline=self.deadline)
        self.seconds["encode"] = self.seconds.get("encode", 0) + _time.monotonic() - t1
        solved = self.milp(milp, emit=True)
        result = CompileResult(solved.status, most, _obj_name(self.obj), gap=solved.gap,
                               stats=milp.stats, seconds=self.seconds, provably_bounded=bounded)
        _assumed_bound(result, milp)
        if result.status == "infeasible" and not milp.margin_proven and _margin_matters(
                lambda: self.milp(encode(self.aut, h, self.obj, most, 0.0, deadline=self.deadline))):
            _margin_unproven(result)
        actions = None
        if solved.values is not None:
            result.bound_active = milp.bound_active(solved.values)
            actions = milp.decode(solved.values)
        result.milp_objective = solved.objective
        return result, actions


def _assumed_bound(result: CompileResult, milp) -> None:
    """A model whose time bound is not proven proves nothing: no `optimal`, no `infeasible`."""
    result.bound_proven = milp.bound_proven
    if milp.bound_proven:
        return
    result.bound_note = milp.bound_why
    if result.status == "optimal":
        result.status = "feasible"
    elif result.status == "infeasible":
        result.status = "unknown"
        result.unproven_infeasible = True


def _deepen(run: _Run, h: int, most_actions: int | None):
    """Iterative deepening over h, 2h, 4h, ... actions. After the first horizon with a schedule, deepen
    while the best value improves, at most DEEPER_AFTER_FIRST more times; `optimal` only where an argument
    covers every longer execution (`_longer_cannot_win`), else `feasible`, best within the last horizon."""
    best, best_actions, tried, last, first = None, None, [], None, None
    while h <= MAX_DEEPENING:
        result, actions = run.solve(h, h, most_actions is not None and h >= most_actions)
        tried.append(h)
        last = result
        if actions is not None:
            improved = best is None or _better(result.milp_objective, best.milp_objective, run.obj)
            if improved:
                best, best_actions = result, actions
            first = first or h
            best.horizon = h
            best.provably_bounded = best.provably_bounded or result.provably_bounded  # h covers every execution
            if best.status == "optimal" and (best.provably_bounded or _longer_cannot_win(run, h, best)):
                break
            if not improved or run.expired() or h >= first * 2 ** DEEPER_AFTER_FIRST:
                break
        elif run.expired() or (result.status == "unknown" and not result.unproven_infeasible):  # the time limit
            break
        h *= 2
    if best is None:
        last.message = _message(last, [(t, t) for t in tried])
        return last, None
    if best.status == "optimal" and not (best.provably_bounded or best.longer_checked):
        best.status = "feasible"
        best.message = (f"best within horizon {best.horizon}: no proof covers executions of more than "
                        f"{best.horizon} actions, which may be better")
    else:
        best.message = _message(best, [(t, t) for t in tried])
    return best, best_actions


def _better(a: float | None, b: float | None, obj) -> bool:
    if a is None or b is None:
        return False
    tol = 1e-9 * max(1.0, abs(a), abs(b))
    return a > b + tol if _sense(obj) == "max" else a < b - tol


def _longer_cannot_win(run: _Run, h: int, best: CompileResult) -> bool:
    """Can no execution with more than h actions beat `best`? `actions`: it has more actions than `best`;
    `none`: every execution is as good; makespan (or minimising `now` plus a constant): time never goes back,
    so such an execution ends no earlier than the least end time of a run of h + 1 actions (a relaxation:
    encode_prefixes), and if that is no earlier than `best`'s, it cannot win."""
    from tgolc.compiler.backends.milp.encode import encode_prefixes
    if run.obj[0] in ("actions", "none"):
        best.longer_checked = True
        return True
    scale = _end_time_objective(run)
    if scale is None:
        return False
    t1 = _time.monotonic()
    milp = encode_prefixes(run.aut, h + 1, h + 1, deadline=run.deadline)
    run.seconds["encode"] = run.seconds.get("encode", 0) + _time.monotonic() - t1
    solved = run.milp(milp)
    if not milp.bound_proven or solved.status not in ("optimal", "infeasible"):
        return False
    if solved.status == "infeasible":  # no run has h + 1 actions: every execution has at most h
        best.provably_bounded = True
        return True
    a, c = scale
    reachable = a * solved.objective + c  # the best value an execution of more than h actions can have
    if not _better(reachable, best.milp_objective, run.obj):
        best.longer_checked = True
        best.longer_note = f"executions of more than {h} actions end no earlier than {solved.objective:.6g}"
        return True
    return False


def _end_time_objective(run: _Run) -> tuple[float, float] | None:
    """(a, c) when the objective is a * (end time) + c and a later end is worse (makespan: (1, 0)), else None."""
    kind, obj = run.obj
    if kind == "makespan":
        return 1.0, 0.0
    if kind != "expr":
        return None
    from tgolc.compiler.backends.milp.encode import objective_expression
    from tgolc.compiler.semantics.automaton import NOW
    lin = objective_expression(run.aut, obj)
    if set(lin.coeffs) != {NOW} or (lin.coeffs[NOW] > 0) != (obj.sense == "minimize"):
        return None
    return float(lin.coeffs[NOW]), float(lin.const)


def _solve_arcs(aut, obj, horizon, solver, deadline: Deadline, gap, threads, emit_model, seconds, executable=None):
    from tgolc.compiler.backends.milp import backend
    from tgolc.compiler.backends.milp.arcs import encode_arcs
    from tgolc.compiler.passes.horizon import action_bounds

    _, most_actions = action_bounds(aut, "actions")
    t1 = _time.monotonic()
    milp = encode_arcs(aut, obj, horizon, deadline=deadline)
    seconds["encode"] = seconds.get("encode", 0) + _time.monotonic() - t1
    solved = backend.solve(milp, solver, deadline.rest("encoding"), gap, threads, emit_model, executable)
    seconds["solve"] = seconds.get("solve", 0) + solved.seconds
    bounded = horizon is None or (most_actions is not None and horizon >= most_actions)
    result = CompileResult(solved.status, horizon, _obj_name(obj), gap=solved.gap, stats=milp.stats, seconds=seconds,
                           provably_bounded=bounded)
    _assumed_bound(result, milp)
    if result.status == "infeasible" and not milp.margin_proven and _margin_matters(
            lambda: backend.solve(encode_arcs(aut, obj, horizon, 0.0, deadline=deadline), solver,
                                  deadline.rest("encoding"), gap, threads)):
        _margin_unproven(result)
    actions = None
    if solved.values is not None:
        result.bound_active = milp.bound_active(solved.values)
        actions = milp.decode(solved.values)
    result.message = _message(result, [(horizon, horizon)] if horizon is not None else [])
    return result, actions


def _margin_matters(relaxed) -> bool:
    """Strict inequalities are encoded with a margin (encode.EPS): where it is not proven to lose nothing
    (TimeBound.margin), an infeasible model proves nothing unless the relaxation without it (`relaxed()`,
    solved) is infeasible too."""
    return relaxed().status != "infeasible"


def _margin_unproven(result: CompileResult) -> None:
    from tgolc.compiler.backends.milp.encode import EPS
    result.status = "unknown"
    result.unproven_infeasible = True
    result.bound_note = (f"no execution keeps its strict inequalities {EPS:g} apart, but without that margin the "
                         "model has one: strict inequalities closer than that may allow an execution")


def _sense(obj) -> str:
    return "max" if obj[0] == "expr" and obj[1].sense == "maximize" else "min"


def _obj_name(obj) -> str:
    return obj[0] if obj[0] != "expr" else obj[1].sense


class _Executable:
    """The exact check of a solver's answer (runtime/retime.py: can the reference semantics execute its
    action sequence?), given to the backend, which excludes a rejected answer by a cut and solves
    again. It keeps the last re-timing (so `_finish` does not repeat it) and the rejected sequences."""

    def __init__(self, model, obj, program: str, deadline: Deadline | None = None):
        self.model, self.obj, self.program, self.deadline = model, obj, program, deadline
        self.rejected: list[str] = []
        self.last: tuple | None = None
        self.seconds = 0.0

    def retime(self, actions):
        from tgolc.runtime.retime import retime

        seq = [(a.name, tuple(map(str, a.args))) for a in actions]
        if self.last is None or self.last[0] != seq:
            t = _time.monotonic()
            at = self.deadline.at if self.deadline is not None else None
            self.last = (seq, retime(self.model, seq, self.obj, self.program, deadline=at))
            self.seconds += _time.monotonic() - t
        return self.last[1]

    def __call__(self, actions) -> bool:
        from tgolc.runtime.search import TimeUp

        try:
            if self.retime(actions) is not None:
                return True
        except TimeUp:  # no time left to judge it: `_finish` reports the answer as unknown
            return True
        self.rejected.append(", ".join(map(str, actions)) or "no action")
        return False


def _report_rejected(result: CompileResult, rejected: list[str]) -> None:
    """Say in the result which answers of the solver the exact semantics rejected, and what that means."""
    n = len(rejected)
    shown = "; ".join(rejected[:3]) + ("; ..." if n > 3 else "")
    what = (f"the solver's first answer ({shown}) is" if n == 1 else f"{n} answers of the solver ({shown}) are") + \
        " not executable under the exact semantics (a solver tolerance let a row slip)"
    result.stats["rejected_answers"] = n
    if result.status == "unknown":
        result.message = f"unknown: {what}; the compiler gave up after excluding them by cuts and solving again"
    else:
        cut = "it was excluded by a cut" if n == 1 else "they were excluded by cuts"
        result.message += f"; {what}: {cut} and the model solved again with tighter tolerances, so this holds " \
                          "over every execution"


def _finish(result: CompileResult, model, actions, obj, exact: _Executable, check: bool, deadline: Deadline) -> None:
    from tgolc.runtime.checker import check_schedule
    from tgolc.runtime.search import TimeUp

    try:
        retimed = exact.retime(actions)
    except TimeUp:  # the solver's times are floats: no schedule is shown until they are exact
        result.seconds["retime"] = exact.seconds
        result.message = (f"unknown: {deadline.reached('timing exactly the schedule the solver found').message} "
                          f"(the solver called it {result.status})")
        result.status = "unknown"
        return
    if retimed is None:
        shown = ", ".join(str(a) for a in actions)
        raise InternalError("the MILP chose an action sequence that the reference semantics cannot execute", None,
                            notes=[f"sequence: {shown}"])
    sched = retimed.schedule
    sched.status = result.status
    result.schedule, result.objective = sched, retimed.objective
    _exact_status(result, retimed, obj)
    sched.status = result.status
    result.seconds["retime"] = exact.seconds
    if check:
        t = _time.monotonic()
        try:
            verdict = check_schedule(model, sched, deadline=deadline.at)
        except TimeUp:
            result.seconds["check"] = _time.monotonic() - t
            result.message += f"; unchecked: {deadline.reached('checking it').message}"
            return
        result.seconds["check"] = _time.monotonic() - t
        result.check = verdict
        if not verdict.valid:
            raise InternalError("the compiled schedule is rejected by the trace checker (a compiler bug)", None,
                                notes=["compiler: " + ", ".join(str(a) for a in sched.actions),
                                       "checker: " + verdict.render()])


def _exact_status(result: CompileResult, retimed, obj) -> None:
    """The status once the exact semantics has timed the chosen sequence: `unbounded` when the objective
    has no bound on it (a proof, whatever the MILP's box: the schedule is an execution, and its times can
    push the objective past any value); `feasible` when the optimum is an infimum no schedule attains."""
    if retimed.attained:
        return
    result.attained = False
    if obj[0] == "expr" and retimed.bound is None:
        more = "larger" if _sense(obj) == "max" else "smaller"
        result.status = "unbounded"
        result.message = (f"unbounded: the objective has no {'maximum' if _sense(obj) == 'max' else 'minimum'}; "
                          f"this action sequence's times make it arbitrarily {more} (this schedule has {retimed.objective})")
        return
    if result.status == "optimal":
        kind = "infimum" if _sense(obj) == "min" else "supremum"
        what = f"the {kind} {retimed.bound}" if retimed.bound is not None else f"the {kind}"
        result.message = (f"{what} is not attained (a strict inequality leaves it open), so no schedule is "
                          f"optimal; this one has {retimed.objective}")
        result.status = "feasible"


def _message(r: CompileResult, horizons) -> str:
    assumed = "" if r.bound_proven else f" (the model's time bound {r.stats.get('time_bound', 0):g} is assumed, not proven: {r.bound_note})"
    if r.status == "optimal":
        if r.longer_checked and not r.provably_bounded:
            return f"optimal over every execution: none with at most {r.horizon} actions is better, and {r.longer_note}"
        within = "" if r.provably_bounded else f" among executions of at most {r.horizon} actions"
        return f"optimal{within}"  # the time bound is proven: reaching it loses nothing
    if r.status == "feasible":
        if not r.bound_proven and r.gap in (None, 0.0):
            return "best with every time inside the model's bound" + assumed
        return f"feasible, gap {r.gap:.3g}" if r.gap is not None else "feasible (stopped before optimality was proven)"
    if r.status == "infeasible":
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
