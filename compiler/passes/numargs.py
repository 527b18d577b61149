"""Numeric action arguments (`action move(d: number, t)`) in the compiler.

The interpreter and the checker run them exactly (runtime/semantics.py: an argument is a linear
term over the store's unknowns, as a time is). The compiler encodes the arguments that grounding
knows, by substitution: an argument computed from the tables and the constants the grounding has
bound (`move(travel(l, l') * 2, now)`, `move(3, t)`, a numeric procedure parameter given a constant)
is a number, kept on the ground action like an object argument, so the precondition and the effects
are instantiated with it and the encoders see nothing new. An argument that depends on an unknown
(a `pi` over reals, `now`, a numeric fluent, a register) would need a column per step; until the
encoders carry one, grounding refuses it at the action, with the place and a caret. Exogenous
actions with numeric arguments are refused up front (the world may perform them with any value).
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
    """The action's arguments with each numeric one as its number (a Fraction); an argument that
    is not a number when the action is grounded is refused."""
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
        else:
            raise CompileError(f"the compiler does not yet encode numeric action arguments that depend on unknowns "
                               f"(`{p.name}` of `{act.name}` depends on a real-valued pi variable, `now` or a "
                               "numeric fluent here); `tgolc interpret` runs it", span,
                               hint="the compiler takes a numeric argument computed from tables and constants")
    return tuple(out)
