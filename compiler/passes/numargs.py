"""Numeric action arguments (`action move(d: number, t)`) in the compiler: not yet encoded.

The interpreter and the checker run them exactly (runtime/semantics.py: an argument is a linear
term over the store's unknowns, as a time is). The compiler's automaton keeps only object
arguments on its edges, so until the encoders carry a column per numeric argument, a program that
performs such an action is refused here, at the first such action the main program reaches (through
its procedures), with the place and a caret.
"""
from __future__ import annotations

from tgolc.compiler.errors import CompileError
from tgolc.compiler.semantics import ir

_PROGRAMS = (ir.Test, ir.Act, ir.Call, ir.Pi, ir.Seq, ir.Choice, ir.If, ir.While, ir.Star, ir.Nil, ir.Interrupt,
             *ir.CONCURRENT)


def numeric_parameters(act: ir.Action) -> list[ir.Var]:
    return [p for p in act.params if p.sort == ir.NUMBER]


def refuse_numeric_arguments(model: ir.Model) -> None:
    """Refuse the first action with a numeric argument the main program performs (an exogenous
    one as well: the world may perform it)."""
    for act in model.actions.values():
        if act.exogenous and numeric_parameters(act):
            _refuse(act, act.span)
    stack: list = [model.main]
    seen: set[int] = set()
    while stack:
        prog = stack.pop()
        if id(prog) in seen:
            continue
        seen.add(id(prog))
        if isinstance(prog, ir.Act) and numeric_parameters(prog.action):
            _refuse(prog.action, prog.span)
        if isinstance(prog, ir.Call) and prog.proc.body is not None:
            stack.append(prog.proc.body)
        for name in prog.__dataclass_fields__:
            child = getattr(prog, name)
            children = child if isinstance(child, tuple) else (child,)
            stack.extend(c for c in reversed(children) if isinstance(c, _PROGRAMS))


def _refuse(act: ir.Action, span) -> None:
    names = ", ".join(f"`{p.name}`" for p in numeric_parameters(act))
    raise CompileError(f"the compiler does not yet encode numeric action arguments ({names} of `{act.name}`); "
                       "`tgolc interpret` runs it", span,
                       hint="interpret the program, or check a schedule of it with `tgolc check`")
