"""Negation normal form of IR formulas, shared by the reference semantics and the compiler.

In: any formula. Out: NotF only directly above an Atom, an Eq, a Cmp or an Exists (the universal
case); And/Or flattened. A negated Eq or Cmp stays a negation (rather than a disequality or the
complemented comparison) because an atom over an undefined function entry is false, so its
negation is true (negation as failure), while the complemented atom would be false too.
"""
from __future__ import annotations

from tgolc.compiler.semantics import ir

COMPLEMENT = {"<=": ">", "<": ">=", ">=": "<", ">": "<=", "=": "!=", "!=": "="}


def nnf(f: ir.Formula, positive: bool = True) -> ir.Formula:
    """Negation normal form: NotF only on atoms and on Exists (the universal case)."""
    match f:
        case ir.TrueF() | ir.FalseF():
            if positive:
                return f
            return ir.FalseF(f.span) if isinstance(f, ir.TrueF) else ir.TrueF(f.span)
        case ir.Atom():
            return f if positive else ir.NotF(f, f.span)
        case ir.Eq() | ir.Cmp():
            return f if positive else ir.NotF(f, f.span)
        case ir.NotF(arg=a):
            return nnf(a, not positive)
        case ir.AndF(args=args) | ir.OrF(args=args):
            parts = tuple(nnf(a, positive) for a in args)
            conj = isinstance(f, ir.AndF) == positive
            flat = []
            for p in parts:
                flat.extend(p.args if isinstance(p, ir.AndF if conj else ir.OrF) else (p,))
            return (ir.AndF if conj else ir.OrF)(tuple(flat), f.span)
        case ir.Exists(vars=vs, body=b):
            return ir.Exists(vs, nnf(b, True), f.span) if positive else ir.NotF(ir.Exists(vs, nnf(b, True), f.span), f.span)
        case ir.Forall(vars=vs, body=b):
            inner = ir.Exists(vs, nnf(b, False), f.span)
            return ir.NotF(inner, f.span) if positive else inner
    raise AssertionError(f)  # pragma: no cover
