"""A coffee-delivery instance (.gol) as the facts of the Prolog coffee robot (prolog/coffee.pl).

    python -m tgolc.benchmarks.peers.coffee_facts INSTANCE.gol [-o FACTS.pl] [--force]

In:  a .gol file that includes the coffee robot domain (examples/coffee_domain.gol or
     benchmarks/generators/coffee_people_domain.gol) and states only its data, as the files of
     benchmarks/generators/coffee.py and examples/coffee.gol do:
         initially start = 0;   wantsCoffee(p, t1, t2);   travelTime(cm, office(p)) = d;
         main { deliverCoffee(1) }
Out: the paper's initial situation, in the same order (the order of the wantsCoffee facts is the
     order in which both interpreters try the people, so it decides their first answer):
         robotLocation(cm, s0).  start(s0, 0).  wantsCoffee(p, t1, t2).
         travelTime0(cm, office(p), d).  golog_main(deliverCoffee(1)).

Only the instance file's own declarations are read (through tgolc's parser, so a syntax error
is reported at its place); the domain file is checked by name, not translated: coffee.pl is the
paper's domain and the two .gol domains are its transcription. Anything else in the file is
refused with its place.
"""
from __future__ import annotations

import argparse
import re
import sys
from fractions import Fraction
from pathlib import Path

from tgolc.benchmarks.peers.common import write_output
from tgolc.compiler.errors import TgolcError, UsageError
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.parser import parse_text, read_source

DOMAINS = ("coffee_domain.gol", "coffee_people_domain.gol")
_PLAIN_ATOM = re.compile(r"[a-z][A-Za-z0-9_]*\Z")


def prolog_atom(name: str) -> str:
    """A .gol name as a Prolog atom: as it is when Prolog reads it as an atom, else quoted."""
    if _PLAIN_ATOM.match(name):
        return name
    return "'" + name.replace("\\", "\\\\").replace("'", "\\'") + "'"


def prolog_number(value: Fraction) -> str:
    """An exact number: an integer, or N/D (clpr evaluates it exactly as the quotient)."""
    if value.denominator == 1:
        return str(value.numerator)
    return f"({value.numerator}/{value.denominator})"


_ARITH = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b}


def constant(expr: ast.Expr) -> Fraction | None:
    """The exact value of a number written with + - * / and signs (`1/2`, `-3`), else None."""
    if isinstance(expr, ast.Num):
        return expr.value
    if isinstance(expr, ast.Negate):
        v = constant(expr.arg)
        return None if v is None else -v
    if isinstance(expr, ast.Arith):
        a, b = constant(expr.left), constant(expr.right)
        if a is None or b is None:
            return None
        if expr.op == "/":
            if b == 0:
                raise UsageError("division by zero", expr.span)
            return a / b
        return _ARITH[expr.op](a, b)
    return None


def prolog_term(expr: ast.Expr) -> str:
    """A ground .gol term (objects, constructors, numbers) as a Prolog term."""
    value = constant(expr)
    if value is not None:
        return prolog_number(value)
    if isinstance(expr, ast.App):
        if expr.args is None:
            return prolog_atom(expr.name)
        return f"{prolog_atom(expr.name)}({', '.join(prolog_term(a) for a in expr.args)})"
    raise UsageError("only objects, constructors and numbers can be translated to Prolog facts", expr.span)


def _fact(decl: ast.Fact) -> str:
    if decl.cond is not None:
        raise UsageError("a rule (`if ...`) is not instance data", decl.span)
    if decl.name == "wantsCoffee" and decl.value is None and len(decl.args) == 3:
        return f"wantsCoffee({', '.join(prolog_term(a) for a in decl.args)})."
    if decl.name == "travelTime" and decl.value is not None and len(decl.args) == 2:
        # the domain's travelTime/3 adds symmetry and travelTime(L, L, 0) to these
        return f"travelTime0({', '.join(prolog_term(a) for a in (*decl.args, decl.value))})."
    raise UsageError(f"{decl.name}: not a fact of the coffee robot's data",
                     decl.span, hint="expected wantsCoffee(p, t1, t2); or travelTime(l, l') = d;")


def _main(decl: ast.MainDecl) -> str:
    body = decl.body
    if isinstance(body, ast.Seq) and len(body.items) == 1:
        body = body.items[0]
    if not (isinstance(body, ast.Call) and body.name == "deliverCoffee" and len(body.args) == 1):
        raise UsageError("main must be one call deliverCoffee(t)", decl.span)
    return f"golog_main(deliverCoffee({prolog_term(body.args[0])}))."


def _check_include(decl: ast.Include) -> None:
    if Path(decl.path).name not in DOMAINS:
        raise UsageError(f"{decl.path}: not the coffee robot's domain", decl.span,
                         hint=f"the Prolog port has the paper's coffee robot only ({', '.join(DOMAINS)})")


def facts(path: str | Path) -> str:
    """The Prolog facts file for one coffee instance (see the module docstring)."""
    start, data, main, included = "0", [], None, False
    for decl in parse_text(read_source(path)):
        if isinstance(decl, ast.Include):
            _check_include(decl)
            included = True
        elif isinstance(decl, ast.SortDecl):
            continue  # Prolog has no sorts: the people are those of the wantsCoffee facts
        elif isinstance(decl, ast.InitiallyDecl) and decl.name == "start" and not decl.args:
            start = prolog_term(decl.value)
        elif isinstance(decl, ast.Fact):
            data.append(_fact(decl))
        elif isinstance(decl, ast.MainDecl):
            main = _main(decl)
        else:
            raise UsageError("not part of a coffee instance's data", decl.span)
    if not included:
        raise UsageError(f"{path} does not include the coffee robot's domain ({' or '.join(DOMAINS)})")
    lines = [f"/* {Path(path).name} as facts of benchmarks/peers/prolog/coffee.pl "
             "(written by benchmarks/peers/coffee_facts.py) */",
             ":- multifile robotLocation/2, start/2.", "",
             f"robotLocation(cm, s0). start(s0, {start}).", *data]
    if main is not None:
        lines.append(main)
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="write a coffee instance (.gol) as Prolog facts for prolog/coffee.pl")
    p.add_argument("instance")
    p.add_argument("-o", "--output", help="the facts file (default: stdout)")
    p.add_argument("--force", action="store_true", help="let -o overwrite an existing file")
    args = p.parse_args(argv)
    try:
        write_output(facts(args.instance).rstrip("\n"), args.output, args.force)
    except TgolcError as e:
        print(e.render(), file=sys.stderr)
        return e.exit_status
    return 0


if __name__ == "__main__":
    sys.exit(main())
