"""Numeric action arguments (`action move(d: number, t)`) in the compiler.

The interpreter and the checker run them exactly (runtime/semantics.py: an argument is a linear
term over the store's unknowns, as a time is). The compiler does the same with its own symbols:
grounding evaluates an argument to a number when it knows it (`move(travel(l, l') * 2, now)`,
`move(3, t)`, a numeric procedure parameter given a constant) or else to a linear term over the
symbols of the automaton's edges (a real-valued `pi` register, `now`, a numeric fluent's value:
`pi d [?(d >= 2 and d <= fuel); move(d, now)]`). The ground action keeps it like an object argument,
so the precondition and the effects are instantiated with it: `d <= fuel` and `fuel - d` become
rows over the register's column, as the action's time does. Liveness (passes/liveness.py) counts
the registers an argument or an effect reads, chains (passes/chains.py) note them, and the re-timing
of an answer (runtime/retime.py) leaves such an argument free, so the exact re-time solves it with
the times (`unknown_arguments`), and the schedule carries the values it chose.

Still refused: exogenous actions with numeric arguments (the world may perform them with any
value), here up front; and the MILP continuations of `tgolc monitor` (compiler/passes/prefix.py
gives up, the monitor uses the interpreter's search).
"""
from __future__ import annotations

from fractions import Fraction

from tgolc.compiler.errors import CompileError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.linear import Lin


def numeric_parameters(act: ir.Action) -> list[ir.Var]:
    return [p for p in act.params if p.sort == ir.NUMBER]


def refuse_numeric_arguments(model: ir.Model) -> None:
    """Refuse an exogenous action with a numeric argument (the world performs it with a value
    the automaton does not know)."""
    for act in model.actions.values():
        if act.exogenous and numeric_parameters(act):
            names = ", ".join(f"`{p.name}`" for p in numeric_parameters(act))
            raise CompileError(f"the compiler does not yet encode numeric arguments of exogenous actions ({names} of "
                               f"`{act.name}`); `tgolc interpret` and `tgolc check` run them", act.span)


def known_numeric_arguments(act: ir.Action, args: tuple, span) -> tuple:
    """The action's arguments with each numeric one as its number (a Fraction) when grounding knows
    it, else as its linear term over the edge's symbols (a Lin); an argument that is neither (an
    object where a number is wanted) is refused."""
    if not any(p.sort == ir.NUMBER for p in act.params):
        return args
    out = []
    for p, a in zip(act.params, args):
        if p.sort != ir.NUMBER:
            out.append(a)
        elif isinstance(a, Lin) and a.is_const:
            out.append(a.const)
        elif isinstance(a, (Fraction, int)):
            out.append(Fraction(a))
        elif isinstance(a, Lin):
            out.append(a)
        else:
            raise CompileError(f"the numeric argument `{p.name}` of `{act.name}` is not a number here", span)
    return tuple(out)


def is_unknown_argument(arg) -> bool:
    """A numeric argument that is a term over unknowns (not a number known when grounding)."""
    return isinstance(arg, Lin) and not arg.is_const


def unknown_arguments(aut) -> bool:
    """Does some action edge of the automaton have a numeric argument over unknowns?"""
    return any(is_unknown_argument(x) for n in aut.nodes for e in n.acts for a in e.actions for x in a.args)


def shown_action(ga) -> str:
    """The ground action as a message names it: a numeric argument over unknowns as `_` (its value is
    the execution's to choose), as the interpreter shows it."""
    if not any(is_unknown_argument(x) for x in ga.args):
        return str(ga)
    return f"{ga.name}({', '.join('_' if is_unknown_argument(x) else str(x) for x in ga.args)})"
