"""Grounding's caches (compiler/passes/ground.py) give the automaton grounding gives without them.

* a conjunction's state-free prefix (`_Grounder.conj`): enumerated once per binding and replayed in
  other control states; with the cache off (`state_free_prefix` 0) every corpus program, a small
  TSPTW instance and a test whose quantifier rebinds a variable ground to the same automaton, edge
  for edge (guards, bindings, ids, order);
* the evaluator's remembered comparison side (`Evaluator.term`, a chain `a <= x <= b`) and its one
  residual per conjunction (`conjunction`) against the same programs, through the same comparison;
* the sizes `edge_constants` reads off the edges with whole numbers as ints, against the Fraction
  formula over every corpus automaton; and the hashes registers and constraint residuals keep, which a
  copy made by pickling must compute anew (its variable is another object).
"""
from __future__ import annotations

import pickle
from fractions import Fraction

import pytest
from tgolc.compiler.api import load_model, load_model_text
from tgolc.compiler.errors import TgolcError
from tgolc.compiler.passes import ground as grounding
from tgolc.compiler.semantics import ir
from tgolc.compiler.semantics.automaton import NOW, ActEdge, RAnd, Register, RLin, ROr, edge_constants
from tgolc.compiler.semantics.evaluate import Evaluator
from tgolc.compiler.semantics.linear import Lin

from tests.cases import COMPILED_CASES

TSPTW = """sort Node = {depot, c1, c2, c3};
relation window(Node, number, number);
function dist(Node, Node): number;
fluent loc: Node { initially depot; = j after travel(i, j, t); }
fluent visited(c: Node) { true after serve(c, t); }
action travel(i: Node, j: Node, t) poss loc = i and i != j;
action serve(c: Node, t) poss loc = c and not visited(c);
action home(t) poss loc = depot and t <= 100;
proc visitAll
    {   ?(all c, a, b (window(c, a, b) implies visited(c))); travel(loc, depot, now); home(now + dist(loc, depot))
      | pi c, a, b, w [ ?(window(c, a, b) and not visited(c) and w >= 0 and a <= now + dist(loc, c) + w <= b);
                        visit(c, now + dist(loc, c) + w) ] }
endproc
proc visit(c: Node, t) travel(loc, c, now); serve(c, t); visitAll endproc
window(c1, 0, 30); window(c2, 10, 50); window(c3, 20, 90);
dist(depot, c1) = 5; dist(depot, c2) = 7; dist(depot, c3) = 9; dist(c1, depot) = 5; dist(c2, depot) = 7;
dist(c3, depot) = 9; dist(c1, c2) = 3; dist(c2, c1) = 3; dist(c1, c3) = 4; dist(c3, c1) = 4;
dist(c2, c3) = 2; dist(c3, c2) = 2;
main { visitAll }
"""

# from the second round on, the test's quantifier finds q bound by the round before (a pi rebinds r and s
# only): the prefix's cached answers bind q too, so they are not replayed there
REBIND = """sort Node = {a, b, c};
relation edge(Node, Node);
fluent at: Node { initially a; = y after go(x, y, t); }
action go(x: Node, y: Node, t) poss at = x;
edge(a, b); edge(b, c); edge(c, a);
main { { pi r, s [ ?(some q (edge(q, r)) and edge(r, s) and at != s); go(at, s, now + 1) ] }* }
"""


def _automaton(model, horizon):
    """The automaton as text (every node with its edges, the effects, registers and constants), or the
    error grounding gives."""
    try:
        aut = grounding.ground(model, horizon=horizon)
    except TgolcError as e:
        return f"error: {e}"
    return repr((aut.nodes, aut.root, sorted(map(str, aut.effects.items())),
                 sorted(map(str, aut.registers.items())), aut.constants, aut.within))


def _both_ways(load, horizon, monkeypatch) -> tuple[str, str, int]:
    """The automaton with the caches, how many prefixes they replayed, and the automaton without them."""
    replays = []
    conj = grounding._Grounder.conj

    def counting(self, args, i, env, state, acc):
        replays.append(len(self.memo("prefix answers", args, dict)))
        return conj(self, args, i, env, state, acc)

    with monkeypatch.context() as m:
        m.setattr(grounding._Grounder, "conj", counting)
        cached = _automaton(load(), horizon)
    with monkeypatch.context() as m:
        m.setattr(grounding._Grounder, "state_free_prefix", lambda self, args: 0)
        m.setattr(Evaluator, "term", lambda self, t, env, state: self.value(t, env, state))
        plain = _automaton(load(), horizon)
    return cached, plain, sum(1 for n in replays if n)


@pytest.mark.parametrize("case", COMPILED_CASES, ids=lambda c: c.id)
def test_the_corpus_grounds_alike_with_and_without_the_caches(case, monkeypatch):
    cached, plain, _ = _both_ways(lambda: load_model(case.program), case.horizon, monkeypatch)
    assert cached == plain


def test_a_tsptw_instance_replays_its_state_free_prefix_and_grounds_alike(monkeypatch):
    cached, plain, replays = _both_ways(lambda: load_model_text(TSPTW, "tsptw.gol"), None, monkeypatch)
    assert not cached.startswith("error"), cached
    assert replays > 0  # the window/visited/w >= 0 prefix was served from the cache
    assert cached == plain


def test_a_quantifier_that_rebinds_a_variable_grounds_alike(monkeypatch):
    cached, plain, _ = _both_ways(lambda: load_model_text(REBIND, "rebind.gol"), 4, monkeypatch)
    assert not cached.startswith("error"), cached
    assert cached == plain


def _sizes(nodes) -> set:
    """edge_constants by its definition: each linear term's |constant| + sum |coefficient|, in Fractions."""
    lins = []

    def walk(r):
        if isinstance(r, RLin):
            lins.append(r.lin)
        elif isinstance(r, (RAnd, ROr)):
            for a in r.args:
                walk(a)

    for n in nodes:
        for e in (*n.eps, *n.acts):
            walk(e.guard)
            lins.extend(v for _, v in e.binds)
            if isinstance(e, ActEdge):
                lins.append(e.time)
    return {abs(x.const) + sum(abs(c) for c in x.coeffs.values()) for x in lins}


@pytest.mark.parametrize("case", COMPILED_CASES, ids=lambda c: c.id)
def test_edge_constants_are_the_sizes_of_the_edges_terms(case):
    try:
        aut = grounding.ground(load_model(case.program), horizon=case.horizon)
    except TgolcError:
        return  # refused programs have no automaton
    assert edge_constants(aut.nodes) == _sizes(aut.nodes)


def test_sizes_with_fractions_and_whole_numbers_alike():
    x = Register(ir.Var("x", ir.NUMBER, "real"), 0)
    lins = [Lin({NOW: 1, x: -3}, 7), Lin({NOW: Fraction(1, 2)}, -1), Lin({x: 2}, Fraction(5, 3)), Lin({}, 2048)]
    node = type("N", (), {"eps": [], "acts": []})()
    node.eps = [type("E", (), {"guard": RAnd(tuple(RLin(v, "<=") for v in lins)), "binds": ()})()]
    assert edge_constants([node]) == _sizes([node]) == {Fraction(11), Fraction(3, 2), Fraction(11, 3), Fraction(2048)}


def test_a_copied_register_or_constraint_hashes_anew():
    reg = Register(ir.Var("x", ir.NUMBER, "real"), 3)
    con = RLin(Lin({reg: 1, NOW: -1}, 2), "<=")
    hash(reg), hash(con)  # computed and kept
    reg2, con2 = pickle.loads(pickle.dumps((reg, con)))
    assert hash(reg2) == hash((reg2.var, reg2.site, reg2.alternate))  # not the kept hash of the original's variable
    assert hash(con2) == hash((con2.lin, con2.op))
    assert {reg2: 1}[Register(reg2.var, 3)] == 1 and con2 == RLin(Lin({reg2: 1, NOW: -1}, 2), "<=")
