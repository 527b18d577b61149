"""Surface AST to .gol text: the inverse of the parser, up to spans, comments and layout.

In: declarations, programs or expressions of `compiler.frontend.ast`. Out: text that parses back to
the same tree (spans aside) and prints to the same text again. Parentheses and braces are written
exactly where the grammar needs them to rebuild the tree: `;` binds tighter than `|`, `|` than `||`,
`||` than `>>`; `*` and `||*` take one simple statement, comparisons chain, `implies` associates to the right, `iff` not at all.

Numbers are exact: a rational with a finite decimal expansion is written as that decimal (`1.5`);
any other rational, which no .gol literal denotes, as the quotient `(1 / 3)`.
"""
from __future__ import annotations

from fractions import Fraction

from tgolc.compiler.frontend import ast

INDENT = "    "

# ---------------------------------------------------------------------------------------------
# expressions: a precedence level per node (higher binds tighter), as in grammar.lark
IFF, IMPLIES, OR, AND, NEG, COMPARE, SUM, PRODUCT, UNARY, ATOM = range(10)


def level(e: ast.Expr) -> int:
    match e:
        case ast.Iff():
            return IFF
        case ast.Implies():
            return IMPLIES
        case ast.Or():
            return OR
        case ast.And():
            return AND
        case ast.Not() | ast.Quant():
            return NEG
        case ast.Compare():
            return COMPARE
        case ast.Arith(op="+" | "-"):
            return SUM
        case ast.Arith():
            return PRODUCT
        case ast.Negate():
            return UNARY
    return ATOM


def expr(e: ast.Expr) -> str:
    """One expression on one line."""
    match e:
        case ast.Num(value=v):
            return number(v)
        case ast.App(name=n, args=None):
            return n
        case ast.App(name=n, args=args):
            return f"{n}({', '.join(expr(a) for a in args)})"
        case ast.Poss(call=ast.Call(name=n, args=args)):
            return f"poss({n}({', '.join(expr(a) for a in args)}))"
        case ast.Iff(left=l, right=r):
            return f"{_at(l, IMPLIES)} iff {_at(r, IMPLIES)}"
        case ast.Implies(left=l, right=r):
            return f"{_at(l, OR)} implies {_at(r, IMPLIES)}"
        case ast.Or(args=args):
            return " or ".join(_at(a, AND) for a in args)
        case ast.And(args=args):
            return " and ".join(_at(a, NEG) for a in args)
        case ast.Not(arg=a):
            return f"not {_at(a, NEG)}"
        case ast.Quant(kind=k, params=ps, body=b):
            return f"{k} {params(ps)} ({expr(b)})"
        case ast.Compare(ops=ops, operands=xs):
            parts = [_at(xs[0], SUM)]
            for op, x in zip(ops, xs[1:]):
                parts += [op, _at(x, SUM)]
            return " ".join(parts)
        case ast.Arith(op=op, left=l, right=r):
            tight = SUM if op in "+-" else PRODUCT
            return f"{_at(l, tight)} {op} {_at(r, tight + 1)}"
        case ast.Negate(arg=a):
            return f"-{_at(a, UNARY)}"
    raise TypeError(f"not an expression: {e!r}")


def _at(e: ast.Expr, least: int) -> str:
    """e as an operand that must bind at least as tightly as `least`; parenthesised if not."""
    text = expr(e)
    return text if level(e) >= least else f"({text})"


def number(v: Fraction) -> str:
    v = Fraction(v)
    if v < 0:
        return f"-{number(-v)}"
    if v.denominator == 1:
        return str(v.numerator)
    digits = _decimal_places(v.denominator)
    if digits is None:
        return f"({v.numerator} / {v.denominator})"
    scaled = v.numerator * 10**digits // v.denominator
    whole, frac = divmod(scaled, 10**digits)
    return f"{whole}.{frac:0{digits}d}"


def _decimal_places(d: int) -> int | None:
    """How many decimal places 1/d needs, or None if its expansion does not terminate."""
    twos = fives = 0
    while d % 2 == 0:
        d, twos = d // 2, twos + 1
    while d % 5 == 0:
        d, fives = d // 5, fives + 1
    return max(twos, fives) if d == 1 else None


def param(p: ast.Param) -> str:
    return p.name if p.sort is None else f"{p.name}: {p.sort}"


def params(ps) -> str:
    return ", ".join(param(p) for p in ps)


# ---------------------------------------------------------------------------------------------
# programs: PCONC (items are CONC), CONC (items are choices), CHOICE (items are sequences), SEQ
# (items are statements), STMT (simple or starred), SIMPLE (anything else); a lower-level program
# in a tighter place gets braces
PCONC, CONC, CHOICE, SEQ, STMT, SIMPLE = range(6)


def prog_level(p: ast.Prog) -> int:
    match p:
        case ast.PConc():
            return PCONC
        case ast.Conc():
            return CONC
        case ast.Choice():
            return CHOICE
        case ast.Seq():
            return SEQ
        case ast.Star() | ast.ConcStar():
            return STMT
    return SIMPLE


def prog(p: ast.Prog, indent: str = "") -> str:
    """A program; nested blocks and bodies on their own lines, indented."""
    inner = indent + INDENT
    match p:
        case ast.PConc(items=items):
            return f"\n{indent}>> ".join(_block_at(x, CONC, indent) for x in items)
        case ast.Conc(items=items):
            return f"\n{indent}|| ".join(_block_at(x, CHOICE, indent) for x in items)
        case ast.ConcStar(body=b):
            return f"{_block_at(b, SIMPLE, indent)} ||*"
        case ast.Interrupts(items=items):
            lines = "".join(f"{inner}{_interrupt(i, inner)};\n" for i in items)
            return f"prioritized_interrupts {{\n{lines}{indent}}}"
        case ast.Choice(items=items):
            return f"\n{indent}| ".join(_block_at(x, SEQ, indent) for x in items)
        case ast.Seq(items=items):
            return f";\n{indent}".join(_block_at(x, STMT, indent) for x in items)
        case ast.Star(body=b):
            return f"{_block_at(b, SIMPLE, indent)}*"  # one simple statement: `{a*}*`, `{a; b}*`
        case ast.Test(cond=c):
            return f"?({expr(c)})"
        case ast.If(cond=c, then=t, orelse=e):
            text = f"if {expr(c)} then\n{inner}{prog(t, inner)}\n{indent}"
            if e is not None:
                text += f"else\n{inner}{prog(e, inner)}\n{indent}"
            return text + "endif"
        case ast.While(cond=c, body=b):
            return f"while {expr(c)} do\n{inner}{prog(b, inner)}\n{indent}endwhile"
        case ast.Pi(params=ps, body=b):
            return f"pi {params(ps)} {_braces(b, indent)}"
        case ast.Call(name=n, args=args):
            return f"{n}({', '.join(expr(a) for a in args)})" if args else n
        case ast.Nil():
            return "nil"
    raise TypeError(f"not a program: {p!r}")


def _interrupt(i: ast.Interrupt, indent: str) -> str:
    head = f"{', '.join(p.name for p in i.params)} : " if i.params else ""
    return f"<{head}{expr(i.cond)} -> {_block_at(i.body, CONC, indent)}>"


def _block_at(p: ast.Prog, least: int, indent: str) -> str:
    return prog(p, indent) if prog_level(p) >= least else _braces(p, indent)


def _braces(p: ast.Prog, indent: str) -> str:
    inner = indent + INDENT
    return f"{{\n{inner}{prog(p, inner)}\n{indent}}}"


# ---------------------------------------------------------------------------------------------
# declarations
def decl(d: ast.Decl) -> str:
    match d:
        case ast.Include(path=path):
            return f'include "{path}";'
        case ast.SortDecl(name=n, elems=elems):
            return f"sort {n} = {{{', '.join(_sort_elem(x) for x in elems)}}};"
        case ast.RelationDecl(name=n, sorts=sorts):
            return f"relation {n}{_sort_list(sorts)};"
        case ast.FunctionDecl(name=n, sorts=sorts, result=res):
            return f"function {n}{_sort_list(sorts)}: {res};"
        case ast.Fact():
            return _fact(d)
        case ast.FluentDecl():
            return _fluent(d)
        case ast.InitiallyDecl(name=n, args=args, value=v):
            value = f" = {expr(v)}" if v is not None else ""
            return f"initially {_applied(n, args)}{value};"
        case ast.ActionDecl(name=n, params=ps, poss=poss, exogenous=exo):
            cond = f"\n{INDENT}poss {expr(poss)}" if poss is not None else ""
            return f"{'exogenous ' if exo else ''}action {n}({params(ps)}){cond};"
        case ast.ProcDecl(name=n, params=ps, body=b):
            head = f"proc {n}({params(ps)})" if ps else f"proc {n}"
            return f"{head}\n{INDENT}{prog(b, INDENT)}\nendproc"
        case ast.MainDecl(body=b):
            return f"main {_braces(b, '')}"
        case ast.ObjectiveDecl(sense=s, expr=e):
            return f"{s} {expr(e)};"
    raise TypeError(f"not a declaration: {d!r}")


def _sort_elem(x: ast.SortElem) -> str:
    return x.name if x.arg_sorts is None else f"{x.name}({', '.join(x.arg_sorts)})"


def _sort_list(sorts) -> str:
    return f"({', '.join(sorts)})" if sorts else ""


def _applied(name: str, args) -> str:
    return f"{name}({', '.join(expr(a) for a in args)})" if args else name


def _fact(f: ast.Fact) -> str:
    text = _applied(f.name, f.args)
    if f.value is not None:
        text += f" = {expr(f.value)}"
    if f.cond is not None:
        text += f" if {expr(f.cond)}"
    return text + ";"


def _fluent(f: ast.FluentDecl) -> str:
    head = f"fluent {f.name}" + (f"({params(f.params)})" if f.params else "") + (f": {f.sort}" if f.sort else "")
    items = ([f"initially {expr(f.initially)};"] if f.initially is not None else []) + [_effect(e) for e in f.effects]
    if not items:
        return head + ";"
    return head + " {\n" + "".join(f"{INDENT}{i}\n" for i in items) + "}"


def _effect(e: ast.Effect) -> str:
    lead = {"true": "true", "false": "false"}.get(e.kind) or f"= {expr(e.value)}"
    when = f" when {expr(e.when)}" if e.when is not None else ""
    return f"{lead} after {prog(e.action)}{when};"


def program_text(decls) -> str:
    """A whole file: one declaration after another, a blank line between multi-line ones."""
    out = []
    for d in decls:
        text = decl(d)
        out.append(text + ("\n" if "\n" in text else ""))
    return "\n".join(out).rstrip("\n") + "\n"


__all__ = ["program_text", "decl", "prog", "expr", "number", "param"]
