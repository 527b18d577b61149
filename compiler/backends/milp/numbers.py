"""The MILP's numeric limit: `tgolc compile` takes numbers below 10^13 in absolute value
(`MAX_COMPILED_NUMBER`, compiler/semantics/limits.py): every number written in the program or its
data, and every value computed from numbers alone (`10^12 * 100`). HiGHS and SCIP solve in floating
point, with big-M rows scaled by the largest time; with larger numbers they give up or answer wrongly.

In: a resolved model. Out: nothing, or a `CompileError` at the first number past the limit (program
text first, then data; data has no spans in the model, so the source is read again to find it).
"""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

from tgolc.compiler.errors import CompileError, TgolcError
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.limits import LIMIT_TEXT, MAX_COMPILED_NUMBER

_SYMBOLS = (ir.Relation, ir.Function, ir.Fluent, ir.Action, ir.Proc, ir.Var, ir.Obj, ir.Sort)
_TERMS = (ir.Const, ir.Ctor, ir.VarRef, ir.Num, ir.Now, ir.FunApp, ir.FluentVal, ir.Add, ir.Mul, ir.Div, ir.Neg)


def check_compilable_numbers(model: ir.Model) -> None:
    """Refuse, at its place, the first number that `tgolc compile` cannot take."""
    found = large_term(model)
    if found is None:
        found = large_datum(model)
    if found is not None:
        raise _refusal(*found)


def _refusal(value: Fraction, span) -> CompileError:
    return CompileError(f"the number {_show(value)} is too large for the MILP compiler, which takes numbers below "
                        f"{LIMIT_TEXT} in absolute value", span,
                        hint="`tgolc interpret` and `tgolc check` take any size; or measure in larger units")


def too_large(value: Fraction) -> bool:
    return abs(value) >= MAX_COMPILED_NUMBER


# ---------------------------------------------------------------------------------------------
# program text: the number literals and constant terms of main, procedures, preconditions, effects
# and the objective (each term is visited once; the tree walk around terms is iterative)
def large_term(model: ir.Model) -> tuple[Fraction, object] | None:
    """(value, span) of the first literal or constant term past the limit, in source order per root."""
    roots: list = [model.main, *(p.body for p in model.procs.values()), *(a.poss for a in model.actions.values())]
    roots += [(e.pattern, e.value, e.when) for f in model.fluents.values() for e in f.effects]
    if model.objective is not None:
        roots.append(model.objective.expr)
    stack = list(reversed(roots))
    while stack:
        node = stack.pop()
        if isinstance(node, _TERMS):
            found = _large_in_term(node)
            if found is not None:
                return found
        elif isinstance(node, (tuple, list)):
            stack.extend(reversed(node))
        elif hasattr(node, "__dataclass_fields__") and not isinstance(node, _SYMBOLS):
            stack.extend(reversed([getattr(node, n) for n in node.__dataclass_fields__ if n != "span"]))
    return None


def _large_in_term(t) -> tuple[Fraction, object] | None:
    found: list = []
    _constant(t, found)
    return found[0] if found else None


def _constant(t, found: list) -> Fraction | None:
    """The term's value if it is made of numbers alone (else None); the first subterm past the limit,
    innermost first (the literal before the product it is in), is appended to `found`."""
    match t:
        case ir.Num(value=v):
            value = v
        case ir.Neg(arg=a):
            inner = _constant(a, found)
            value = None if inner is None else -inner
        case ir.Add(left=l, right=r) | ir.Mul(left=l, right=r) | ir.Div(left=l, right=r):
            a, b = _constant(l, found), _constant(r, found)
            value = None if a is None or b is None else _apply(t, a, b)
        case ir.FunApp(args=args) | ir.FluentVal(args=args) | ir.Ctor(args=args):
            for x in args:
                _constant(x, found)
            return None
        case _:
            return None
    if value is not None and too_large(value) and not found:
        found.append((value, t.span))
    return value


def _apply(t, a: Fraction, b: Fraction) -> Fraction | None:
    if isinstance(t, ir.Add):
        return a + b
    if isinstance(t, ir.Mul):
        return a * b
    return a / b if b != 0 else None


# ---------------------------------------------------------------------------------------------
# data: relation rows, function tables, numeric fluents' initial values, the start time
def large_datum(model: ir.Model) -> tuple[Fraction, object] | None:
    """(value, span) of the first datum past the limit; the span is found in the source text."""
    for name, values in _data(model):
        for v in values:
            if isinstance(v, Fraction) and too_large(v):
                return v, _locate(model, v, name)
    return None


def _data(model: ir.Model):
    yield "start", [model.start]
    for r in model.relations.values():
        yield r.name, [v for row in r.rows for v in row]
    for f in model.functions.values():
        yield f.name, list(f.table.values())
    for fl in model.fluents.values():
        if fl.sort == ir.NUMBER:
            yield fl.name, [fl.default, *fl.initial.values()]


def _locate(model: ir.Model, value: Fraction, name: str):
    """The span of a literal of that value in the source, else of the first declaration that gives
    `name` its values (a rule that computes it); None if the source cannot be read again."""
    from tgolc.compiler.frontend import ast
    from tgolc.compiler.frontend.parser import parse_file

    try:
        decls = parse_file(Path(model.path))
    except (TgolcError, OSError):
        return None
    literal = next((n for n in _ast_nodes(decls) if isinstance(n, ast.Num) and n.value == abs(value)), None)
    if literal is not None:
        return literal.span
    for d in decls:
        if isinstance(d, (ast.Fact, ast.InitiallyDecl)) and d.name == name:
            return d.span
        if isinstance(d, ast.FluentDecl) and d.name == name:
            return d.span
    return None


def check_objective_numbers(spec: str | None) -> None:
    """The same limit for the numbers of `--objective 'minimize EXPR'` (a text of its own)."""
    from tgolc.compiler.frontend.parser import parse_string

    if spec is None or not spec.strip().startswith(("minimize ", "maximize ")):
        return
    literal = large_literal(parse_string(f"{spec.strip()};", "<--objective>"))
    if literal is not None:
        raise _refusal(literal.value, literal.span)


def large_literal(decls):
    """The first number literal past the limit in parsed declarations (an `ast.Num`), or None."""
    from tgolc.compiler.frontend import ast

    return next((n for n in _ast_nodes(decls) if isinstance(n, ast.Num) and too_large(n.value)), None)


def _ast_nodes(decls):
    from tgolc.compiler.frontend import ast

    stack = list(reversed(decls))
    while stack:
        node = stack.pop()
        if isinstance(node, tuple):
            stack.extend(reversed(node))
        elif isinstance(node, ast.Node):
            yield node
            stack.extend(reversed([v for k, v in vars(node).items() if k != "span"]))


def _show(value: Fraction) -> str:
    text = str(value)
    return text if len(text) <= 40 else f"of {len(str(abs(value.numerator)))} digits"
