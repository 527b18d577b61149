"""Ground evaluation of the situation-independent part: table rules such as symmetry.

In: resolved rule heads and bodies over relations, functions and sorts (no fluents, no `now`).
Out: rows and function entries added to the symbols, to a fixpoint, in the order derived.
"""
from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from itertools import product

from tgolc.compiler.errors import ResolveError
from tgolc.compiler.semantics import ir


class Undefined(Exception):
    """A function applied outside its table: the enclosing atom is false."""


def term_value(term: ir.Term, env: dict, model_domain) -> object:
    match term:
        case ir.Const(value=v):
            return v
        case ir.Num(value=v):
            return v
        case ir.VarRef(var=v):
            return env[v]
        case ir.Ctor(name=n, args=args):
            return ir.Obj(n, tuple(term_value(a, env, model_domain) for a in args))
        case ir.FunApp(function=f, args=args):
            key = tuple(term_value(a, env, model_domain) for a in args)
            if key not in f.table:
                raise Undefined()
            return f.table[key]
        case ir.Add(left=l, right=r):
            return term_value(l, env, model_domain) + term_value(r, env, model_domain)
        case ir.Mul(left=l, right=r):
            return term_value(l, env, model_domain) * term_value(r, env, model_domain)
        case ir.Div(left=l, right=r):
            return Fraction(term_value(l, env, model_domain)) / term_value(r, env, model_domain)
        case ir.Neg(arg=a):
            return -term_value(a, env, model_domain)
    raise ResolveError("only data (objects, numbers, relations and functions) may appear in a table rule",
                       getattr(term, "span", None))


_CMP = {"<=": lambda a, b: a <= b, "<": lambda a, b: a < b, ">=": lambda a, b: a >= b,
        ">": lambda a, b: a > b, "=": lambda a, b: a == b, "!=": lambda a, b: a != b}


def holds(f: ir.Formula, env: dict, domain, rows: Callable[[ir.Relation], set]) -> bool:
    """Whether f holds under env; rows(r) is the set of r's rows so far (kept by the caller as rows are
    added: a set built from the list at every atom made a rule over a large relation quadratic)."""
    try:
        return _holds(f, env, domain, rows)
    except Undefined:
        return False


def _holds(f: ir.Formula, env: dict, domain, rows) -> bool:
    match f:
        case ir.TrueF():
            return True
        case ir.FalseF():
            return False
        case ir.Atom(symbol=ir.Relation() as r, args=args):
            return tuple(term_value(a, env, domain) for a in args) in rows(r)
        case ir.Eq(left=l, right=r, negated=neg):
            return (term_value(l, env, domain) == term_value(r, env, domain)) != neg
        case ir.Cmp(op=op, left=l, right=r):
            return _CMP[op](term_value(l, env, domain), term_value(r, env, domain))
        case ir.NotF(arg=a):
            return not holds(a, env, domain, rows)
        case ir.AndF(args=args):
            return all(_holds(a, env, domain, rows) for a in args)
        case ir.OrF(args=args):
            return any(holds(a, env, domain, rows) for a in args)
        case ir.Exists(vars=vs, body=b) | ir.Forall(vars=vs, body=b):
            test = any if isinstance(f, ir.Exists) else all
            return test(holds(b, {**env, **dict(zip(vs, vals))}, domain, rows)
                        for vals in product(*(domain(v.sort) for v in vs)))
    raise ResolveError("fluents and `now` cannot appear in a table rule", getattr(f, "span", None))


def assignments(variables: list[ir.Var], domain):
    for vals in product(*(domain(v.sort) for v in variables)):
        yield dict(zip(variables, vals))
