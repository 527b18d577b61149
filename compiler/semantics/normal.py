"""Negation normal form of IR formulas, shared by the reference semantics and the compiler.

In: any formula. Out: NotF only directly above an Atom or an Exists (the universal case); Eq and
Cmp negated in place (disequality, complemented comparison); And/Or flattened.
"""
from __future__ import annotations

from compiler.semantics import ir

_COMPLEMENT = {"<=": ">", "<": ">=", ">=": "<", ">": "<=", "=": "!=", "!=": "="}


def nnf(f: ir.Formula, positive: bool = True) -> ir.Formula:
    """Negation normal form: NotF only on atoms and on Exists (the universal case)."""
    match f:
        case ir.TrueF() | ir.FalseF():
            if positive:
                return f
            return ir.FalseF(f.span) if isinstance(f, ir.TrueF) else ir.TrueF(f.span)
        case ir.Atom():
            return f if positive else ir.NotF(f, f.span)
        case ir.Eq(left=l, right=r, negated=n):
            return f if positive else ir.Eq(l, r, not n, f.span)
        case ir.Cmp(op=op, left=l, right=r):
            return f if positive else ir.Cmp(_COMPLEMENT[op], l, r, f.span)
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
