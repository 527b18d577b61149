"""The printer and the parser are inverse: print(parse(print(p))) == print(p) for every generated
program, and parse(print(tree)) is the tree itself (spans aside) for every tree the parser can build,
including the precedence corners of formulas and programs."""
from __future__ import annotations

import dataclasses
from collections import Counter
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from tgolc.compiler.frontend import ast
from tgolc.compiler.frontend.parser import parse_file, parse_string
from tgolc.compiler.frontend.printer import expr, number, program_text

from tests.generators import fixed
from tests.generators.programs import SPAN, cases

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted([*(ROOT / "examples").glob("*.gol"), *(ROOT / "tests" / "cases" / "programs").glob("*.gol")])


def shape(node):
    """A tree without its spans, for comparing trees parsed from different texts."""
    if isinstance(node, tuple):
        return tuple(shape(x) for x in node)
    if isinstance(node, ast.Node):
        return (type(node).__name__,) + tuple(shape(getattr(node, f.name)) for f in dataclasses.fields(node)
                                              if f.name != "span")
    return node


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_example_and_corpus_program_prints_back_to_itself(path):
    decls = parse_file(path)
    text = program_text(decls)
    again = parse_string(text)
    assert shape(again) == shape(decls)
    assert program_text(again) == text


def test_generated_programs_round_trip_and_cover_every_construct():
    seen: Counter = Counter()

    @fixed(600)  # 150 in the default run (a quarter): fewer would not cover every construct
    @given(cases())
    def round_trip(case):
        parsed = parse_string(case.text)
        assert program_text(parsed) == case.text  # print(parse(print(p))) == print(p)
        assert shape(parsed) == shape(tuple(case.decls))
        seen.update(case.features)

    round_trip()
    wanted = {"Seq", "Choice", "Test", "If", "While", "Star", "Pi", "pi-typed", "pi-untyped", "Call", "Nil",
              "ProcDecl", "recursion", "Quant", "quant-some", "quant-all", "Not", "Or", "Implies", "Iff",
              "now", "window", "when", "ObjectiveDecl", "InitiallyDecl", "FunctionDecl", "RelationDecl"}
    assert wanted <= set(seen), f"never generated: {sorted(wanted - set(seen))}"


# ---------------------------------------------------------------------------------------------
# arbitrary trees the parser can build (not necessarily well sorted): the precedence corners
NAMES = st.sampled_from(["a", "b", "f", "x'", "loc", "now", "r_2"])
NUMBERS = st.sampled_from([0, 1, 7, 12]).map(Fraction) | st.decimals(0, 100, places=2).map(Fraction)


def _params():
    return st.lists(st.builds(ast.Param, st.just(SPAN), NAMES, st.none() | st.sampled_from(["A", "number"])),
                    min_size=1, max_size=2).map(tuple)


def _exprs():
    leaves = st.builds(ast.Num, st.just(SPAN), NUMBERS) | st.builds(ast.App, st.just(SPAN), NAMES, st.none())

    def extend(inner):
        many = st.lists(inner, min_size=2, max_size=3).map(tuple)
        return st.one_of(
            st.builds(ast.App, st.just(SPAN), NAMES, st.lists(inner, max_size=2).map(tuple)),
            st.builds(ast.Not, st.just(SPAN), inner),
            st.builds(ast.And, st.just(SPAN), many),
            st.builds(ast.Or, st.just(SPAN), many),
            st.builds(ast.Implies, st.just(SPAN), inner, inner),
            st.builds(ast.Iff, st.just(SPAN), inner, inner),
            st.builds(ast.Quant, st.just(SPAN), st.sampled_from(["some", "all"]), _params(), inner),
            st.lists(inner, min_size=2, max_size=4).flatmap(lambda xs: st.builds(
                ast.Compare, st.just(SPAN), st.lists(st.sampled_from(["<=", ">=", "!=", "<", ">", "="]),
                                                     min_size=len(xs) - 1, max_size=len(xs) - 1).map(tuple),
                st.just(tuple(xs)))),
            st.builds(ast.Arith, st.just(SPAN), st.sampled_from("+-*/"), inner, inner),
            st.builds(ast.Negate, st.just(SPAN), inner))

    return st.recursive(leaves, extend, max_leaves=12)


def _progs():
    e = _exprs()
    leaves = st.one_of(st.builds(ast.Nil, st.just(SPAN)), st.builds(ast.Test, st.just(SPAN), e),
                       st.builds(ast.Call, st.just(SPAN), NAMES.filter(lambda n: n != "now"),
                                 st.lists(e, max_size=2).map(tuple)))

    def extend(inner):
        many = st.lists(inner, min_size=2, max_size=3).map(tuple)
        return st.one_of(
            st.builds(ast.Seq, st.just(SPAN), many), st.builds(ast.Choice, st.just(SPAN), many),
            st.builds(ast.Star, st.just(SPAN), inner),
            st.builds(ast.If, st.just(SPAN), e, inner, st.none() | inner),
            st.builds(ast.While, st.just(SPAN), e, inner),
            st.builds(ast.Pi, st.just(SPAN), _params(), inner))

    return st.recursive(leaves, extend, max_leaves=10)


class Shown:
    """A tree that hypothesis reports by its text (the trees' own reprs are huge)."""

    def __init__(self, tree, text: str):
        self.tree, self.text = tree, text

    def __repr__(self) -> str:
        return self.text


@fixed(300)
@given(_exprs().map(lambda t: Shown(t, f"main {{ ?({expr(t)}) }}\n")))
def test_any_formula_tree_prints_to_text_that_parses_back_to_it(shown):
    (main,) = parse_string(shown.text)
    assert shape(main.body.cond) == shape(shown.tree)


@fixed(300)
@given(_progs().map(lambda t: Shown(t, program_text([ast.MainDecl(SPAN, t)]))))
def test_any_program_tree_prints_to_text_that_parses_back_to_it(shown):
    (main,) = parse_string(shown.text)
    assert shape(main.body) == shape(shown.tree)
    assert program_text([main]) == shown.text


# regression: `f(a) * 2` was a syntax error (two terminals for `*`)
@pytest.mark.parametrize("formula", ["f(a) * 2 >= 1", "-f(a) * 2 <= 0", "f() * 2 >= 1"])
def test_product_after_a_function_application_parses(formula):
    text = f"sort A = {{a}};\nfunction f(A): number;\nf(a) = 1;\naction go(t);\nmain {{ ?({formula}); go(1) }}\n"
    parse_string(text)


@pytest.mark.parametrize("value, text", [(Fraction(3, 2), "1.5"), (Fraction(1, 8), "0.125"), (Fraction(-5, 4), "-1.25"),
                                         (Fraction(7), "7"), (Fraction(1, 3), "(1 / 3)"), (Fraction(0), "0")])
def test_numbers_are_printed_exactly(value, text):
    assert number(value) == text


@pytest.mark.parametrize("source, printed", [
    ("?(a implies b implies c)", "?(a implies b implies c)"),
    ("?((a implies b) implies c)", "?((a implies b) implies c)"),
    ("?(not x <= 3 and p)", "?(not x <= 3 and p)"),
    ("?(1 - (2 - 3) - 4 * (5 / 6))", "?(1 - (2 - 3) - 4 * (5 / 6))"),
    ("?(- -x * 2 < 1 <= y)", "?(--x * 2 < 1 <= y)"),
    ("?((a < b) = c)", "?((a < b) = c)"),
    ("a; {b | c}; d", "a;\n    {\n        b\n        | c\n    };\n    d"),
    ("{a*}*", "{\n        a*\n    }*"),
])
def test_precedence_corners(source, printed):
    text = f"main {{ {source} }}\n"
    decls = parse_string(text)
    assert program_text(decls) == f"main {{\n    {printed}\n}}\n"
