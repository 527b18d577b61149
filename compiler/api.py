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


@dataclass
class CompileResult:
    status: str  # optimal | feasible | infeasible | unknown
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


def _solve_automaton(aut, obj, horizon, solver, deadline: Deadline, gap, threads, emit_model, seconds, encoding="auto",
                     executable=None):
    """Unroll, solve and decode, deepening the horizon when no bound is provable: (result, actions).
    `encoding`: `steps` (the step-indexed unrolling, for every program), `arcs` (one selector per edge,
    for programs that visit every control state at most once: compiler/backends/milp/arcs.py), `auto`
    (arcs where they apply)."""
    from tgolc.compiler.backends.milp import backend
    from tgolc.compiler.backends.milp.arcs import arc_form
    from tgolc.compiler.backends.milp.encode import encode
    from tgolc.compiler.passes.horizon import action_bounds

    if encoding not in ENCODINGS:
        raise UsageError(f"unknown encoding {encoding!r}", hint=f"use one of {', '.join(ENCODINGS)}")
    if encoding != "steps":
        why = arc_form(aut)
        if why is None:
            return _solve_arcs(aut, obj, horizon, solver, deadline, gap, threads, emit_model, seconds, executable)
        if encoding == "arcs":
            raise UsageError(f"the arc encoding does not apply: {why}", hint="use --encoding steps or auto")

    shortest, longest = action_bounds(aut)  # in steps: one step is a chain of actions between choices
    _, most_actions = action_bounds(aut, "actions")
    if shortest is None:
        return CompileResult("infeasible", None, _obj_name(obj), provably_bounded=True, seconds=seconds,
                             message="no execution: the program can never finish (no path of its control graph ends)"), None
    if horizon is not None:
        horizons = [(horizon, horizon)]  # (steps, most actions)
    elif longest is not None:
        horizons = [(max(longest, 0), None)]
    else:
        horizons, h = [], max(shortest, 1)
        while h <= MAX_DEEPENING:
            horizons.append((h, h))
            h *= 2
    result, actions = None, None
    for h, most in horizons:
        t1 = _time.monotonic()
        milp = encode(aut, h, obj, most, deadline)
        seconds["encode"] = seconds.get("encode", 0) + _time.monotonic() - t1
        if milp.stats["active_states"] == 0:  # no control state can finish within h steps: nothing to solve
            solved = backend.SolveResult("infeasible", None, None, None, None, 0.0, solver)
        else:
            deadline.check("encoding")  # nothing left for the solver
            solved = backend.solve(milp, solver, deadline.left(), gap, threads, emit_model, executable)
        seconds["solve"] = seconds.get("solve", 0) + solved.seconds
        result = CompileResult(solved.status, most, _obj_name(obj), gap=solved.gap, stats=milp.stats, seconds=seconds,
                               provably_bounded=most is None or (most_actions is not None and most >= most_actions))
        if solved.values is not None:
            result.bound_active = milp.bound_active(solved.values)
            actions = milp.decode(solved.values)
            break
        if solved.status == "unknown" or deadline.expired():
            break
    result.message = _message(result, horizons)
    return result, actions


def _solve_arcs(aut, obj, horizon, solver, deadline: Deadline, gap, threads, emit_model, seconds, executable=None):
    from tgolc.compiler.backends.milp import backend
    from tgolc.compiler.backends.milp.arcs import encode_arcs
    from tgolc.compiler.passes.horizon import action_bounds

    _, most_actions = action_bounds(aut, "actions")
    t1 = _time.monotonic()
    milp = encode_arcs(aut, obj, horizon, deadline)
    seconds["encode"] = seconds.get("encode", 0) + _time.monotonic() - t1
    deadline.check("encoding")  # nothing left for the solver
    solved = backend.solve(milp, solver, deadline.left(), gap, threads, emit_model, executable)
    seconds["solve"] = seconds.get("solve", 0) + solved.seconds
    bounded = horizon is None or (most_actions is not None and horizon >= most_actions)
    result = CompileResult(solved.status, horizon, _obj_name(obj), gap=solved.gap, stats=milp.stats, seconds=seconds,
                           provably_bounded=bounded)
    actions = None
    if solved.values is not None:
        result.bound_active = milp.bound_active(solved.values)
        actions = milp.decode(solved.values)
    result.message = _message(result, [(horizon, horizon)] if horizon is not None else [])
    return result, actions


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
    if not retimed.attained and result.status == "optimal":
        kind = "infimum" if _sense(obj) == "min" else "supremum"
        what = f"the {kind} {retimed.bound}" if retimed.bound is not None else f"the {kind}"
        result.message = (f"{what} is not attained (a strict inequality leaves it open), so no schedule is "
                          f"optimal; this one has {retimed.objective}")
        result.attained = False
        result.status = sched.status = "feasible"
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


def _message(r: CompileResult, horizons) -> str:
    if r.status == "optimal":
        within = "" if r.provably_bounded else f" among executions of at most {r.horizon} actions"
        return f"optimal{within}" + (" (the time bound of the model was reached: a better schedule may need later times)" if r.bound_active else "")
    if r.status == "feasible":
        return f"feasible, gap {r.gap:.3g}" if r.gap is not None else "feasible (stopped before optimality was proven)"
    if r.status == "infeasible":
        if r.provably_bounded:
            return "infeasible: the program has no execution (its executions are provably bounded, and none fits)"
        tried = [m for _, m in horizons if m is not None and m <= (r.horizon or 0)]
        return (f"no execution within horizon {r.horizon} (at most {r.horizon} actions; tried {', '.join(map(str, tried))}); "
                "longer executions may exist")
    return "unknown: the time limit was reached before any schedule was found"
