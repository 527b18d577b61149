"""A resolved formula instantiated: some of its variables replaced by terms, the variables it binds
itself (quantifiers) by fresh copies, so that every variable of the IR is still bound in one place
(ir.py). `poss(a(args, t))` in a test is the precondition of `a` instantiated this way: the paper's
`restoreSitArg(poss(A), S, poss(A, S))`, the precondition axiom's body for those arguments.

In: a formula of ir.py and a map from its free variables to terms. Out: the same formula over the
terms, sharing no variable with the original.
"""
from __future__ import annotations

from dataclasses import fields, is_dataclass, replace

from tgolc.compiler.semantics import ir


def instantiate(formula: ir.Formula, given: dict[ir.Var, ir.Term]) -> ir.Formula:
    return _copy(formula, dict(given))


def _copy(node, given: dict):
    match node:
        case ir.VarRef(var=v) if v in given:
            term = given[v]
            return ir.VarRef(term, node.span) if isinstance(term, ir.Var) else term
        case ir.Exists() | ir.Forall():
            inner = dict(given)
            fresh = tuple(ir.Var(v.name, v.sort, v.role, v.span) for v in node.vars)
            inner.update(zip(node.vars, fresh))
            return replace(node, vars=fresh, body=_copy(node.body, inner))
    if not _is_node(node):
        return node
    changes = {}
    for f in fields(node):
        value = getattr(node, f.name)
        if isinstance(value, tuple):
            new = tuple(_copy(v, given) for v in value)
            if any(a is not b for a, b in zip(new, value)):
                changes[f.name] = new
        elif (new := _copy(value, given)) is not value:
            changes[f.name] = new
    return replace(node, **changes) if changes else node


def _is_node(value) -> bool:
    """A term or formula node (frozen, with spans), not an object, a symbol or a variable."""
    return (is_dataclass(value) and not isinstance(value, (type, ir.Obj))
            and type(value).__dataclass_params__.frozen)
