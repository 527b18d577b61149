"""Chain compression (compiler/passes/chains.py) and the residual substitution it relies on
(compiler/semantics/automaton.py): the walks kept across the restarts at every cut give the same
automaton as walking everything again, and substituting nothing leaves a residual as it was, or
normalised exactly as r_and/r_or would."""
from __future__ import annotations

import pytest
from tgolc.compiler.api import load_model
from tgolc.compiler.errors import TimeLimitReached
from tgolc.compiler.passes.chains import _anchors, _Compressor, _Split, compress
from tgolc.compiler.passes.ground import ground
from tgolc.compiler.semantics.automaton import (
    FALSE,
    NOW,
    TRUE,
    RAnd,
    RLin,
    RLit,
    ROr,
    r_and,
    r_or,
    substitute_residual,
)
from tgolc.compiler.semantics.linear import Lin

from tests.cases import COMPILED_CASES
from tests.support import ExpiresAfter


def _walked_again(aut):
    """compress as it was: a fresh walk of every way at every cut."""
    anchors = _anchors(aut)
    while True:
        try:
            return _Compressor(aut, set(anchors)).run()
        except _Split as s:
            anchors.add(s.node)


def _cuts(aut) -> int:
    """How often compress restarts on this automaton."""
    compressor, cuts = _Compressor(aut, _anchors(aut)), 0
    while True:
        try:
            compressor.run()
            return cuts
        except _Split as s:
            compressor.split(s.node)
            cuts += 1


CUT = [c for c in COMPILED_CASES if c.id in ("deep_stack", "deep_recursion")]


@pytest.mark.parametrize("case", CUT, ids=str)
def test_kept_walks_give_the_automaton_of_walking_everything_again(case):
    aut = ground(load_model(case.program), horizon=case.horizon)
    assert _cuts(aut) > 1  # the case exercises the restarts
    got, expected = compress(aut), _walked_again(aut)
    assert got.root == expected.root and len(got.nodes) == len(expected.nodes)
    for a, b in zip(got.nodes, expected.nodes):
        assert (a.index, a.registers, a.ostate, a.final, a.label) == (b.index, b.registers, b.ostate, b.final, b.label)
        assert a.eps == b.eps and a.acts == b.acts


X = RLin(Lin({NOW: 1}, -3), "<=")
Y = RLit("p", (), True)


def _nothing(sym):
    return None


@pytest.mark.parametrize("r", [X, Y, TRUE, FALSE, r_and([X, Y]), r_or([X, Y]), r_and([X, r_or([X, Y])])], ids=repr)
def test_substituting_nothing_keeps_the_residual(r):
    assert substitute_residual(r, _nothing) is r


@pytest.mark.parametrize("r", [RAnd((X,)), RAnd((X, X)), RAnd((X, RAnd((Y,)))), ROr((Y,)), ROr((X, FALSE)),
                               RAnd((X, FALSE)), ROr((X, TRUE)), RAnd((Y, TRUE))], ids=repr)
def test_substituting_nothing_normalises_what_r_and_and_r_or_did_not_build(r):
    assert substitute_residual(r, _nothing) == (r_and if isinstance(r, RAnd) else r_or)(list(r.args))


def test_a_constraint_made_ground_by_the_substitution_is_decided():
    r = r_and([X, Y])
    assert substitute_residual(r, lambda s: Lin.num(2) if s is NOW else None) == Y  # 2 - 3 <= 0
    assert substitute_residual(r, lambda s: Lin.num(4) if s is NOW else None) == FALSE
    assert substitute_residual(r, _nothing, lambda f, key: False) == FALSE



def test_compression_keeps_a_time_limit_inside_a_run_not_only_between_runs():
    """A run walks every anchor; a limit that runs out during it stops it (TSPTW n60: 0.7 s of walking
    without a check, 2 s at load 9, so a 30 s limit was overrun)."""
    case = next(c for c in COMPILED_CASES if c.id == "coffee")
    aut = ground(load_model(case.program), horizon=case.horizon)
    assert _cuts(aut) == 0 and len(_anchors(aut)) > 2  # one run, over several anchors
    compress(aut, deadline=ExpiresAfter.checks(1_000_000))
    with pytest.raises(TimeLimitReached):
        compress(aut, deadline=ExpiresAfter.checks(1))
