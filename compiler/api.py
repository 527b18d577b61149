"""The Python API: load a program, compile it, continue an executed prefix. A thin layer over the
passes of compiler/pipeline.py; the values it returns are compiler/result.py's."""
from __future__ import annotations

import time as _time
from pathlib import Path

from tgolc.compiler import pipeline
from tgolc.compiler.deadline import Deadline
from tgolc.compiler.errors import TimeLimitReached
from tgolc.compiler.pipeline import ENCODINGS, TIMES, Options, choose_encoding
from tgolc.compiler.result import OBJECTIVE_WORDS, CompileResult, Continuation, Objective, ObjectiveKind, Status
from tgolc.compiler.semantics import ir

OBJECTIVES = tuple(str(w) for w in OBJECTIVE_WORDS)  # --objective's plain words; else 'minimize EXPR' / 'maximize EXPR'

__all__ = ["load_model", "load_model_text", "load_program", "compile_file", "compile_model", "continue_model",
           "CompileResult", "Continuation", "Objective", "ObjectiveKind", "Status", "Options", "OBJECTIVES",
           "ENCODINGS", "TIMES", "choose_encoding"]


def load_model(path: str | Path) -> ir.Model:
    """Parse and resolve a .gol file (with its includes)."""
    return pipeline.load(path)[0]


def load_model_text(text: str, name: str = "<string>") -> ir.Model:
    return pipeline.resolve_program(pipeline.parse(text=text, name=name), name)[0]


def load_program(path: str | Path, objective: str | None = None) -> tuple[ir.Model, Objective]:
    """Parse and resolve a .gol file once, with `objective` (makespan, none, actions, 'minimize EXPR',
    'maximize EXPR') in place of its own objective declaration: the model and the objective to compile for."""
    return pipeline.load(path, objective)


def compile_file(path: str | Path, *, objective: str | None = None, **options) -> CompileResult:
    """Compile a .gol file to one MILP, solve it, and return its schedule checked by the runtime."""
    model, goal = load_program(path, objective)
    return compile_model(model, path=path, objective=goal, **options)


def compile_model(model: ir.Model, *, horizon: int | None = None, objective: str | Objective | None = None,
                  solver: str = "HIGHS", time_limit: float | None = None, gap: float = 0.0,
                  threads: int | None = None, emit_model: str | None = None, check: bool = True,
                  path: str | Path | None = None, text: str | None = None, encoding: str = "auto",
                  deadline: Deadline | None = None, times: str = "earliest", slack: bool = False,
                  exact_search: bool = True) -> CompileResult:
    """`time_limit` (seconds) bounds every phase; `deadline` instead, when the caller's clock started
    earlier (the command line starts it before it reads the program). `objective`: an Objective (as
    load_program resolves it), or its text; an expression is resolved against the program's
    declarations, read again from `path` or `text` (a model does not keep them: load_program reads the
    file once). `times`, `slack`: the schedule re-timed by policy (runtime/slack.py) and each action's
    range, in result.notes and result.slack. `exact_search` False: the arc model's MILP answers even where the
    exact search over it would prove the answer (compiler/backends/milp/labels.py; for comparing the two)."""
    deadline = deadline or Deadline.after(time_limit)
    model, goal = pipeline.objective_for(model, objective, path, text)
    options = Options(horizon, solver, gap, threads, emit_model, check, encoding, times, slack, exact_search)
    return pipeline.compile_resolved(model, goal, options, deadline, str(path or model.path))


def explain_model(model: ir.Model, *, horizon: int | None = None, objective=None, solver: str = "HIGHS",
                  time_limit: float | None = None, path: str | Path | None = None, text: str | None = None,
                  deadline: Deadline | None = None):
    """Why the program has no execution: the least relaxation of its tests and preconditions that gives
    one, and the schedule then (compiler/explain.py: an `Explanation`)."""
    from tgolc.compiler import explain

    model, goal = pipeline.objective_for(model, objective, path, text)
    return explain.explain_model(model, goal, horizon, solver, deadline or Deadline.after(time_limit))


def continue_model(model: ir.Model, executed: list, objective: tuple | None = None, *,
                   solver: str = "HIGHS", time_limit: float | None = None, horizon: int | None = None,
                   max_actions: int | None = None) -> Continuation:
    """The best continuation of an executed prefix (actions with observed times): the MILP of every
    continuation, with the prefix fixed (compiler/passes/prefix.py), solved once. The caller times
    and checks the sequence (runtime/monitor.py does, deviations included). `unsupported` when the
    prefix walk meets something it does not model: use the interpreter's search then.
    `max_actions`: the most actions the continuation may add (the monitor's --max-extra): the
    horizon when the continuations are not provably that short."""
    goal = Objective.of(objective)
    deadline = Deadline.after(time_limit)
    seconds: dict[str, float] = {}
    t0 = _time.monotonic()
    try:
        aut = pipeline.automaton(model, deadline, prefix=executed)
        if aut is None:
            return Continuation(Status.UNSUPPORTED, None, False, "the prefix walk does not model this program's state")
        seconds["ground"] = _time.monotonic() - t0
        if max_actions is not None and horizon is None:
            most = pipeline.analyse(aut).most_actions
            horizon = None if most is not None and most <= max_actions else max_actions
        result, actions = pipeline.solve_automaton(aut, goal, Options(horizon, solver), deadline, seconds)
    except TimeLimitReached as e:
        return Continuation(Status.UNKNOWN, None, False, f"unknown: {e.message}", seconds=seconds)
    steps = None
    if actions is not None:
        steps = [(a.name, tuple(map(str, a.args))) for a in executed] + \
                [(a.name, tuple(map(str, a.args))) for a in actions]
    seconds["total"] = _time.monotonic() - t0
    return Continuation(result.status, steps, result.provably_bounded, result.message, result.stats, seconds)
