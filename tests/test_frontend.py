"""The front end on good input: the grammar's structure, and what the resolver makes of it."""
from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from tgolc.compiler.api import load_model, load_model_text
from tgolc.compiler.deep_stack import on_deep_stack
from tgolc.compiler.frontend.parser import GRAMMAR_KEYWORDS, parse_file
from tgolc.compiler.semantics import ir
from tgolc.runtime.interpreter import interpret

from tests.cases import BY_ID, CASES, load

ACTIONS = "action a(t);\naction b(t);\naction c(t);\n"


def shape(p):
    """A program's structure with the actions by name."""
    match p:
        case ir.Act(action=act):
            return act.name
        case ir.Seq(items=items):
            return ("seq", *map(shape, items))
        case ir.Choice(items=items):
            return ("choice", *map(shape, items))
        case ir.Star(body=b):
            return ("star", shape(b))
        case ir.If(then=t, orelse=e):
            return ("if", shape(t), shape(e))
        case ir.While(body=b):
            return ("while", shape(b))
        case ir.Pi(vars=vs, body=b):
            return ("pi", tuple((v.name, v.sort, v.role) for v in vs), shape(b))
        case ir.Test():
            return "?"
        case ir.Nil():
            return "nil"
        case ir.Call(proc=proc):
            return ("call", proc.name)
    raise AssertionError(p)


def main_shape(body: str, decls: str = ACTIONS):
    return shape(load_model_text(decls + "main { " + body + " }\n").main)


@pytest.mark.parametrize("body, expected", [
    ("a(1); b(2) | c(3)", ("choice", ("seq", "a", "b"), "c")),               # ';' binds tighter than '|'
    ("a(1); { b(2) | c(3) }", ("seq", "a", ("choice", "b", "c"))),
    ("a(1); [ b(2) | c(3) ]", ("seq", "a", ("choice", "b", "c"))),          # [ ] is a block too
    ("a(1); b(2)*", ("seq", "a", ("star", "b"))),                           # '*' applies to one statement
    ("{ a(1); b(2) }*", ("star", ("seq", "a", "b"))),
    ("a(1);", "a"),                                                          # a trailing ';' is allowed
    ("if true then a(1) endif", ("if", "a", "nil")),                         # no else: nil
    ("if true then a(1) else b(1); c(1) endif", ("if", "a", ("seq", "b", "c"))),
    ("while true do a(now) endwhile", ("while", "a")),
    ("nil", "nil"),
    ("?(true); a(1)", ("seq", "?", "a")),
    ("a(1) | b(1) | c(1)", ("choice", "a", "b", "c")),
])
def test_program_structure(body, expected):
    assert main_shape(body) == expected


def test_pi_variable_roles():
    decls = ACTIONS + "sort S = {x, y};\nrelation r(S, number);\nr(x, 1);\naction d(s: S, t);\n"
    got = main_shape("pi s: S, u, v, w [ ?(r(u, v) and w >= v); d(s, w) ]", decls)
    assert got[0] == "pi"
    assert got[1] == (("s", "S", "enum"), ("u", "S", "bound"), ("v", "number", "bound"), ("w", "number", "real"))
    assert main_shape("pi z: real [ a(z) ]")[1] == (("z", "number", "real"),)


def test_comments_names_numbers_and_start():
    model = load_model_text("""
        // a comment
        % another comment
        action a'(t);        % primes in names
        initially start = 2.5;
        main { a'(now + 0.25) }
    """)
    assert "a'" in model.actions
    assert model.start == Fraction(5, 2)
    (ex,) = interpret(model).executions
    assert ex.schedule.actions[0].time == Fraction(11, 4)


def test_unicode_and_ascii_operators_mean_the_same():
    decls = "sort S = {x, y};\nrelation r(S);\nr(y);\naction a(s: S, t);\n"
    ascii_ = decls + "main { pi s: S [ ?((r(s) and not (s = x) or false) implies r(s)); ?(r(s) iff true); " \
                     "?(some u (r(u))); ?(all u (r(u) implies u != x)); ?(r(y) <=> true); a(s, 1) ] ; " \
                     "?(1 <= 2 and 2 >= 1 and 1 != 2) }\n"
    uni = decls + "main { pi s: S [ ?((r(s) ∧ ¬ (s = x) ∨ false) ⊃ r(s)); ?(r(s) ≡ true); " \
                  "?(∃ u (r(u))); ?(∀ u (r(u) ⊃ u ≠ x)); ?(r(y) ≡ true); a(s, 1) ] ; " \
                  "?(1 ≤ 2 ∧ 2 ≥ 1 ∧ 1 ≠ 2) }\n"
    runs = [[str(a) for e in interpret(load_model_text(src), all=True).executions for a in e.schedule.actions]
            for src in (ascii_, uni)]
    assert runs[0] == runs[1] == ["a(y, 1)"]


def test_coffee_model():
    model = load(BY_ID["coffee"].program)
    assert [str(o) for o in model.domain("Person")] == ["sue", "mary", "bill", "joe"]
    assert [str(o) for o in model.domain("Location")] == ["cm", "office(sue)", "office(mary)", "office(bill)", "office(joe)"]
    assert [(str(p), lo, hi) for p, lo, hi in model.relations["wantsCoffee"].rows] == [
        ("sue", 140, 160), ("bill", 100, 110), ("joe", 90, 100), ("mary", 130, 170)]
    table = {(str(a), str(b)): v for (a, b), v in model.functions["travelTime"].table.items()}
    assert len(table) == 4 * 2 + 5  # both directions of every given time, and every location to itself
    for (a, b), v in table.items():
        assert table[(b, a)] == v
    assert table[("office(bill)", "cm")] == 8 and table[("cm", "cm")] == 0
    assert ("office(bill)", "office(joe)") not in table  # only what the rules derive
    assert model.start == 0
    assert set(model.actions) == {"pickupCoffee", "giveCoffee", "startGo", "endGo"}
    assert [v.sort for v in model.actions["startGo"].params] == ["Location", "Location"]
    loc = model.fluents["robotLocation"]
    assert not loc.relational and loc.sort == "Location" and str(loc.default) == "cm"
    assert model.fluents["going"].relational and model.fluents["going"].default is False
    assert set(model.procs) == {"deliverCoffee", "deliverOneCoffee", "goto", "goBetween"}


def test_includes_are_read_once_in_order():
    decls = parse_file(BY_ID["coffee"].program)
    files = []
    for d in decls:
        name = d.span.file.path.rsplit("/", 1)[-1]
        if not files or files[-1] != name:
            files.append(name)
    assert files == ["coffee_robot.gol", "coffee_domain.gol", "coffee.gol"]


def test_conditional_facts_and_rules():
    model = load_model_text("""
        sort S = {x, y, z};
        relation r(S);
        r(x); r(z);
        relation q(S, S);
        q(u, v) if r(u) and not r(v);
        function f(S): number;
        f(s) = 1 if r(s);
        f(s) = 2 if not r(s);
        action a(t);
        main { a(f(y)) }
    """)
    assert {(str(a), str(b)) for a, b in model.relations["q"].rows} == {("x", "y"), ("z", "y")}
    assert {str(k[0]): v for k, v in model.functions["f"].table.items()} == {"x": 1, "y": 2, "z": 1}
    assert interpret(model).executions[0].schedule.actions[0].time == 2


def test_a_relations_rows_are_told_apart_by_hash_not_by_a_scan(monkeypatch):
    """Each row of a relation was looked for in the list of the rows before it: n^2 / 2 comparisons of
    objects, 2.5 s for a table of 3,540 rows. The rows still come in source order, once each."""
    names = [f"v{i}" for i in range(30)]
    rows = [f"edge({a}, {b});" for a in names for b in names if a != b] + ["edge(v0, v1);"]
    text = f"sort V = {{{', '.join(names)}}};\nrelation edge(V, V);\n" + "\n".join(rows) + "\naction a(t);\nmain { a(1) }\n"
    compared = []
    eq = ir.Obj.__eq__
    monkeypatch.setattr(ir.Obj, "__eq__", lambda self, other: compared.append(1) or eq(self, other))
    model = load_model_text(text)
    assert [(str(a), str(b)) for a, b in model.relations["edge"].rows] == [(a, b) for a in names for b in names if a != b]
    assert len(compared) < 3 * len(rows)  # 1,742 (two per row, elsewhere); a scan made 379,757


def test_a_rule_over_a_relation_looks_its_rows_up_in_one_set(monkeypatch):
    """A rule's atom over a relation looked its row up in a set built from all the rows, at every
    assignment of the rule's variables (quadratic for a rule over a large relation)."""
    names = [f"v{i}" for i in range(30)]
    rows = [f"edge({a}, {b});" for a in names for b in names if a < b]
    text = (f"sort V = {{{', '.join(names)}}};\nrelation edge(V, V);\nrelation link(V, V);\n" + "\n".join(rows)
            + "\nlink(x, y) if edge(x, y) or edge(y, x);\naction a(t);\nmain { a(1) }\n")
    hashed = []
    hash_ = ir.Obj.__hash__
    monkeypatch.setattr(ir.Obj, "__hash__", lambda self: hashed.append(1) or hash_(self))
    model = load_model_text(text)
    assert len(model.relations["link"].rows) == 2 * len(rows)
    assert len(hashed) < 50 * 900  # 13,320; a set per atom hashed 2,388,420 objects


def test_objective():
    model = load_model_text("action a(t);\nminimize now;\nmain { a(1) }\n")
    assert model.objective.sense == "minimize" and isinstance(model.objective.expr, ir.Now)
    assert load_model_text("action a(t);\nmain { a(1) }\n").objective is None


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_every_corpus_program_loads(case):
    model = load_model(case.program)
    assert model.main is not None and model.path == str(case.program)


# regression: at 142a2d9 `=` right after a function application (`f(x) = 1`) was a syntax error in every
# formula (the LALR state after `)` also accepts the `=` of a fact, and the lexer took the literal EQUAL)
@pytest.mark.parametrize("formula", ["f(x) = 1", "g(x) = l1", "not (g(x) = l2)", "true and f(x) = 1"])
def test_equality_after_a_function_application_parses(formula):
    model = load_model_text(f"""
        sort S = {{x}};
        sort L = {{l1, l2}};
        function f(S): number;
        function g(S): L;
        f(x) = 1;
        g(x) = l1;
        action a(t);
        main {{ ?({formula}); a(1) }}
    """)
    assert len(interpret(model).executions) == 1


@pytest.mark.parametrize("formula", ["f(x) <= 1", "f(x) != 2", "(f(x)) = 1", "1 = f(x)", "f(x) + 0 = 1", "g(x) != l2"])
def test_other_comparisons_after_a_function_application_parse(formula):
    model = load_model_text(f"""
        sort S = {{x}};
        sort L = {{l1, l2}};
        function f(S): number;
        function g(S): L;
        f(x) = 1;
        g(x) = l1;
        action a(t);
        main {{ ?({formula}); a(1) }}
    """)
    assert len(interpret(model).executions) == 1


# regression: at 142a2d9 the implication `=>` never parsed (the lexer split it into `=` and `>`)
@pytest.mark.parametrize("formula", ["true => true", "r(x) => r(x)", "(r(x)) => r(x)"])
def test_ascii_implication_parses(formula):
    model = load_model_text(f"sort S = {{x}};\nrelation r(S);\nr(x);\naction a(t);\nmain {{ ?({formula}); a(1) }}\n")
    assert len(interpret(model).executions) == 1


@pytest.mark.parametrize("formula", ["true implies true", "r(x) implies r(x)", "r(x) ⊃ r(x)", "r(x) <=> r(x)",
                                     "r(x) ≡ r(x)", "r(x) iff r(x)"])
def test_other_implications_parse(formula):
    model = load_model_text(f"sort S = {{x}};\nrelation r(S);\nr(x);\naction a(t);\nmain {{ ?({formula}); a(1) }}\n")
    assert len(interpret(model).executions) == 1


@pytest.mark.parametrize("formula", ["f(x) = 2", "g(x) = l2", "not (g(x) = l1)", "f(x) = 1 and g(x) = l2"])
def test_false_equalities_after_a_function_application(formula):
    model = load_model_text(f"""
        sort S = {{x}};
        sort L = {{l1, l2}};
        function f(S): number;
        function g(S): L;
        f(x) = 1;
        g(x) = l1;
        action a(t);
        main {{ ?({formula}); a(1) }}
    """)
    assert interpret(model).executions == []


# ---------------------------------------------------------------------------------------------
# long sums and deep binders (regression: a 5000-term sum ended in "nested too deeply to process")
def _depth(term) -> int:
    match term:
        case ir.Add(left=l, right=r) | ir.Mul(left=l, right=r) | ir.Div(left=l, right=r):
            return 1 + max(_depth(l), _depth(r))
        case ir.Neg(arg=a):
            return 1 + _depth(a)
    return 0


@pytest.mark.parametrize("terms", [2, 3, 4, 7, 1000, pytest.param(20000, marks=pytest.mark.long)])
def test_a_long_sum_is_a_balanced_tree_of_the_same_value(terms):
    """`t1 - t2 + t3 - ...` keeps its value and its order, nested log2(n) deep, not n; through the Python API
    too (no deep stack there: the parser and the resolver walk the sum without recursion)."""
    signs = ["+" if i % 3 else "-" for i in range(1, terms)]
    text = "1" + "".join(f" {s} {i + 1}" for i, s in zip(range(1, terms), signs))
    model = load_model_text(f"action a(t);\nmain {{ a({text}) }}\n")
    time = model.main.time
    assert _depth(time) <= 2 * (terms - 1).bit_length() + 1
    expected = 1 + sum((i + 1) * (1 if s == "+" else -1) for i, s in zip(range(1, terms), signs))
    (ex,) = interpret(model).executions if expected >= 0 else [None]
    if ex is not None:
        assert ex.schedule.actions[0].time == expected


def test_a_long_sum_keeps_its_spans():
    model = load_model_text("action a(t);\nmain { pi x { ?(x >= 0); a(1 + 2 - x + 4) } }\n")
    time = model.main.body.items[1].time  # (1 + 2) + (-x + 4)
    assert (time.span.line, time.span.column, time.span.end_column) == (2, 28, 41)
    assert isinstance(time.left, ir.Add) and isinstance(time.right.left, ir.Neg)
    assert (time.left.span.column, time.left.span.end_column) == (28, 33)  # `1 + 2`
    assert (time.right.span.column, time.right.span.end_column) == (36, 41)  # `x + 4`, its `-` before it


def test_an_inner_binder_hides_the_outer_variable_from_inference():
    """The outer `x` is the number of w(x), not the A of the inner `some x (r(x))`."""
    model = load_model_text("sort A = {a1};\nrelation r(A);\nr(a1);\nrelation w(number);\nw(3);\naction a(t);\n"
                            "main { pi x { ?(w(x) and some x (r(x))); a(x) } }\n")
    (var,) = model.main.vars
    assert (var.sort, var.role) == ("number", "bound")
    assert interpret(model).executions[0].schedule.actions[0].time == 3


def test_deeply_nested_binders_are_inferred_in_one_walk():
    """1500 nested untyped quantifiers: each variable's sort from the one walk of the outermost body."""
    n = 1500
    formula = "".join(f"some x{i} (" for i in range(n)) + "r(x0) and w(x1) and x2 >= 0" + ")" * n
    model = on_deep_stack(load_model_text, "sort A = {a1};\nrelation r(A);\nr(a1);\nrelation w(number);\nw(3);\n"
                          f"action a(t);\nmain {{ ?({formula}); a(1) }}\n")
    quants, f = [], model.main.items[0].cond
    while isinstance(f, ir.Exists):
        quants.append(f.vars[0])
        f = f.body
    assert len(quants) == n
    assert [(v.sort, v.role) for v in quants[:4]] == [("A", "bound"), ("number", "bound"), ("number", "real"),
                                                      ("number", "real")]


@pytest.mark.parametrize("factors", [500, 2000])
def test_a_long_product_is_resolved_in_linear_work(monkeypatch, factors):
    """Regression: the resolver asked at every `*` whether its left factor is constant by walking that
    factor again, so `f1 * ... * fn` cost about n^2 / 2 steps (2000 factors: 2 million, 24 s on a
    loaded machine, and the 4000-factor fuzz case ran past its alarm). Counted in steps, not seconds."""
    from tgolc.compiler.semantics import resolve

    steps = 0
    walk = resolve._Resolver.constant

    def counted(self, t):
        nonlocal steps
        steps += 1
        return walk(self, t)

    monkeypatch.setattr(resolve._Resolver, "constant", counted)
    product = " * ".join(["x"] + ["2"] * factors)  # one factor varies, so every `*` asks about both sides
    model = on_deep_stack(load_model_text, f"action a(t);\nmain {{ pi x {{ ?(x >= 0); a({product}) }} }}\n")
    assert isinstance(model.main.body.items[1].time, ir.Mul)
    assert steps <= 6 * factors, steps


@pytest.mark.parametrize("decl", ["w(x);", "w(x) if true;"])
def test_a_rule_variable_unlike_the_objects_means_every_object(decl):
    """The refusal of misspelt objects (tests/test_errors.py) leaves rules alone: `w(x);` holds for every P."""
    model = load_model_text(f"sort P = {{sue, bill}};\nrelation w(P);\n{decl}\naction a(t);\nmain {{ a(1) }}\n")
    assert [str(row[0]) for row in model.relations["w"].rows] == ["sue", "bill"]


@pytest.mark.parametrize("fluent, initially", [
    ("fluent w(x: P) { }", "initially w(y);"),
    ("fluent w(x: P) { true after go(y, t); }", ""),
    ("fluent w(x: P) { true after go(suee, t) when true; }", ""),  # a condition: meant as a variable
])
def test_initially_and_effect_pattern_variables_mean_every_object(fluent, initially):
    """After `go(sue)` (or from the start) `w` holds of bill too: the variable stands for every P."""
    model = load_model_text(f"sort P = {{sue, bill}};\n{fluent}\n{initially}\naction go(p: P, t);\n"
                            "main { go(sue, 1); ?(w(bill)); go(bill, 2) }\n")
    (ex,) = interpret(model).executions
    assert [str(a) for a in ex.schedule.actions] == ["go(sue, 1)", "go(bill, 2)"]


def test_the_stored_parser_tables_are_those_of_the_grammar():
    """compiler/frontend/grammar_tables.py must be regenerated (`python -m tgolc.compiler.frontend.parser`)
    whenever grammar.lark changes: otherwise every start-up builds the LALR tables again."""
    import lark
    from tgolc.compiler.frontend import grammar_tables, parser

    assert grammar_tables.GRAMMAR_SHA256 == parser._digest(parser.GRAMMAR.read_text(encoding="utf-8"))
    if grammar_tables.LARK_VERSION != lark.__version__:  # correct, only slower to start: the tables are built
        pytest.skip(f"the stored tables are lark {grammar_tables.LARK_VERSION}'s, this is lark {lark.__version__}: "
                    "regenerate them (python -m tgolc.compiler.frontend.parser)")


def test_the_stored_tables_parse_every_corpus_program_as_the_grammar_does():
    from pathlib import Path

    import lark
    from tgolc.compiler.frontend import parser

    built = lark.Lark(parser.GRAMMAR.read_text(encoding="utf-8"), **parser._OPTIONS,
                      lexer_callbacks={"NAME": parser._check_name})
    root = Path(__file__).resolve().parent.parent
    files = [*(root / "examples").glob("*.gol"), *(root / "tests" / "cases" / "programs").glob("*.gol")]
    assert len(files) > 10
    for f in files:
        text = f.read_text(encoding="utf-8")
        assert parser._lark().parse(text) == built.parse(text), f.name


# ---- the FACT_ROWS fast path (grammar.lark): data rows mean what `fact` makes of the same text
def _without_rows():
    import lark
    from tgolc.compiler.frontend import parser

    grammar = parser.GRAMMAR.read_text(encoding="utf-8")
    assert "     | fact_rows\n" in grammar
    return lark.Lark(grammar.replace("     | fact_rows\n", ""), **parser._OPTIONS,
                     lexer_callbacks={"NAME": parser._check_name})


_SLOW = []


def _both(text: str):
    """What parse_text makes of the text, and what the grammar without FACT_ROW makes of it: the
    declarations, or the error's class, message and place."""
    from tgolc.compiler.errors import TgolcError
    from tgolc.compiler.frontend import parser
    from tgolc.compiler.source import SourceFile

    if not _SLOW:
        _SLOW.append(_without_rows())
    file = SourceFile("rows.gol", text)
    out = []
    for run in (lambda: parser.parse_text(file), lambda: parser._parse_with(_SLOW[0], file)):
        try:
            out.append(run())
        except TgolcError as e:
            out.append((type(e).__name__, e.message, e.span and (e.span.line, e.span.column)))
    return out


def test_row_names_exclude_exactly_the_grammar_keywords():
    import re

    from tgolc.compiler.frontend import parser

    grammar = parser.GRAMMAR.read_text(encoding="utf-8")
    words = re.search(r"ROW_FREE: /\(\?!\[\^;\]\*\?\(\?<!\[A-Za-z0-9_'\]\)\(\?:([a-z_|]+)\)", grammar).group(1).split("|")
    assert set(words) == parser.GRAMMAR_KEYWORDS and len(words) == len(parser.GRAMMAR_KEYWORDS)


_ROW_NAMES = st.one_of(st.sampled_from(["dist", "c1", "depot", "x'", "if'", "true", "_a", "window"]),
                       st.sampled_from(sorted(GRAMMAR_KEYWORDS)))
_ROW_NUMBERS = st.sampled_from(["0", "17", "2.5", "007", "1" * 401, "3."])
_ROW_ARGS = st.one_of(_ROW_NAMES, _ROW_NUMBERS, st.sampled_from(["-1", "a + 1", "f(b)", "% c\n"]))
_ROW_SPACE = st.sampled_from(["", " ", "  ", "\n", "\t", " \n  ", "% note\n"])


@st.composite
def _rows(draw):
    space = lambda: draw(_ROW_SPACE)  # noqa: E731
    text = draw(_ROW_NAMES)
    if draw(st.booleans()):
        args = draw(st.lists(_ROW_ARGS, max_size=3))
        text += space() + "(" + space() + (space() + "," + space()).join(args) + space() + ")"
    if draw(st.booleans()):
        text += space() + "=" + space() + draw(_ROW_ARGS)
    return text + space() + draw(st.sampled_from([";", ";", ";", "", " if a;"]))


@settings(max_examples=300, deadline=None)
@given(st.lists(_rows(), min_size=1, max_size=4), st.sampled_from(["", "\n", "  ", "\n\n  "]))
def test_a_data_row_parses_as_the_fact_it_is(rows, gap):
    fast, slow = _both("sort Node = {c1, depot};\n" + gap.join(rows) + "\n")
    assert fast == slow


def test_a_tsptw_table_takes_the_fast_path_and_means_the_same():
    from tgolc.benchmarks.tsptw.convert import Instance, to_gol
    from tgolc.compiler.frontend import parser
    from tgolc.compiler.source import SourceFile

    n = 6
    inst = Instance("tiny", tuple(tuple(str(3 * i + j) for j in range(n)) for i in range(n)),
                    tuple((str(i), str(10 * i + 50)) for i in range(n)))
    text = to_gol(inst).replace('include "', '% include "')
    fast, slow = _both(text)
    assert fast == slow
    tree = parser._lark().parse(SourceFile("t.gol", text).text)
    runs = [t.children[0] for t in tree.iter_subtrees() if t.data == "fact_rows"]
    assert len(runs) == 1  # `due`, the windows and the distances: one token
    assert runs[0].count(";") == n * (n - 1) + (n - 1) + 1


def test_the_tables_written_load_into_a_parser_that_parses_as_the_grammar_does():
    """grammar_tables.py holds the tables pickled (a bytes constant: a few milliseconds at start-up, where
    the same data written as Python literals took a tenth of a second): what `tables_source` writes must
    load into the parser the grammar builds."""
    from pathlib import Path

    import lark
    from tgolc.compiler.frontend import parser

    namespace: dict = {}
    exec(compile(parser.tables_source(), "grammar_tables.py", "exec"), namespace)
    loaded = lark.Lark._load_from_dict(namespace["DATA"], namespace["MEMO"], propagate_positions=True,
                                       lexer_callbacks={"NAME": parser._check_name})
    built = lark.Lark(parser.GRAMMAR.read_text(encoding="utf-8"), **parser._OPTIONS,
                      lexer_callbacks={"NAME": parser._check_name})
    text = (Path(__file__).resolve().parent.parent / "examples" / "coffee.gol").read_text(encoding="utf-8")
    assert loaded.parse(text) == built.parse(text)


def test_with_stale_tables_the_parser_is_built_from_the_grammar(monkeypatch):
    from pathlib import Path

    from tgolc.compiler.frontend import grammar_tables, parser

    text = (Path(__file__).resolve().parent.parent / "examples" / "coffee.gol").read_text(encoding="utf-8")
    stored = parser._lark().parse(text)
    monkeypatch.setattr(grammar_tables, "GRAMMAR_SHA256", "stale")
    parser._lark.cache_clear()
    try:
        rebuilt = parser._lark()
        assert rebuilt.parse(text) == stored
        assert rebuilt.options.propagate_positions and "NAME" in rebuilt.options.lexer_callbacks
    finally:
        parser._lark.cache_clear()
