"""The per-edge bounds of compiler/passes/timebounds.py: solving every edge's LP as one block of a
block-diagonal LP (one HiGHS object, objectives changed in place, infeasible blocks freed) gives
what each edge's LP alone gives."""
from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from tgolc.compiler.api import load_model
from tgolc.compiler.passes import timebounds
from tgolc.compiler.passes.chains import compress
from tgolc.compiler.passes.ground import ground
from tgolc.compiler.semantics.automaton import NOW, TIME, is_register

ROOT = Path(__file__).resolve().parent.parent
PROGRAMS = [ROOT / "examples" / "coffee.gol", ROOT / "examples" / "singing.gol",
            ROOT / "tests" / "cases" / "programs" / "rebind_in_chain.gol"]
BOUNDS = (1000.0, 100.0)  # at 100, some coffee deliveries cannot fit: their blocks are infeasible


def _automaton(path):
    return compress(ground(load_model(path)))


def _alone(edge, start, bound):
    """(lo, hi, wait) of one edge from its own LP, or None if its guard is infeasible."""
    blocks = timebounds._Blocks([edge], start, bound)
    time, now = blocks.col(0, TIME), blocks.col(0, NOW)
    lo, hi = blocks.optimise({time: 1.0}), blocks.optimise({time: -1.0})
    wait = blocks.optimise({time: 1.0, now: -1.0})
    if lo is None:
        return None
    return lo[time], hi[time], wait[time] - wait[now]


@pytest.mark.parametrize("bound", BOUNDS)
@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_edge_times_together_equal_each_edge_alone(path, bound):
    aut = _automaton(path)
    together = timebounds.edge_times(aut, 0.0, bound)
    edges = [e for n in aut.nodes for e in n.acts]
    assert len(together) == len(edges)
    for e in edges:
        alone = _alone(e, 0.0, bound)
        got = together[e.eid]
        assert (got is None) == (alone is None)
        if alone is not None:
            assert (got.lo, got.hi, got.wait) == pytest.approx(alone, abs=1e-6)


def test_infeasible_edges_are_found_among_feasible_ones():
    aut = _automaton(ROOT / "examples" / "coffee.gol")
    found = timebounds.edge_times(aut, 0.0, 100.0)
    assert any(v is None for v in found.values()) and any(v is not None for v in found.values())


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_register_ranges_are_the_hull_of_each_edge_alone(path):
    aut = _automaton(path)
    hull: dict = {}
    for e in (e for n in aut.nodes for e in (*n.eps, *n.acts)):
        blocks = timebounds._Blocks([e], 0.0, 1000.0)
        for (_, reg), col in list(blocks.cols.items()):
            if not is_register(reg):
                continue
            low, high = blocks.optimise({col: 1.0}), blocks.optimise({col: -1.0})
            if low is None:
                break
            old = hull.get(reg, (low[col], high[col]))
            hull[reg] = (min(old[0], low[col]), max(old[1], high[col]))
    together = timebounds.register_ranges(aut, 0.0, 1000.0)
    assert together.keys() == hull.keys()
    for reg, (lo, hi) in hull.items():
        assert together[reg] == pytest.approx((lo, hi), abs=1e-6)




def _tsptw_automaton(windows=(("0", "100"), ("1", "40"), ("5", "30"), ("0", "60"))):
    from tgolc.benchmarks.tsptw.convert import PROGRAMS as TSPTW_PROGRAMS
    from tgolc.benchmarks.tsptw.convert import Instance, to_gol
    from tgolc.compiler.api import load_model_text

    d = (("0", "4", "3", "9"), ("4", "0", "2", "5"), ("3", "2", "0", "4"), ("9", "5", "4", "0"))
    inst = Instance("tied", d, windows)
    return compress(ground(load_model_text(to_gol(inst, TSPTW_PROGRAMS["standard"]), "tied.gol")))


@pytest.mark.parametrize("bound", BOUNDS)
@pytest.mark.parametrize("which", ["tsptw", *PROGRAMS], ids=lambda p: getattr(p, "name", p))
def test_ranges_read_off_the_time_equal_the_optimised_ones(which, bound):
    """A register the equations tie to its action's time (timebounds._tied_to_time: TSPTW's t' and t) gets
    the range of that time's image, not two LPs: the same numbers as optimising it."""
    aut = _tsptw_automaton() if which == "tsptw" else _automaton(which)
    edges = [e for n in aut.nodes for e in (*n.eps, *n.acts)]
    acts = [i for i, e in enumerate(edges) if isinstance(e, timebounds.ActEdge)]
    blocks = timebounds._Blocks(edges, 0.0, bound)
    bad = blocks.plainly_infeasible()
    blocks.drop(bad)
    if timebounds._bounds(blocks, acts) is None:  # some block infeasible: compare over the others
        bad |= blocks.infeasible()
        blocks.drop(bad)
    read = [r for _, r in timebounds._bounds(blocks, acts)]
    optimised = [r for _, r in timebounds._bounds(blocks, acts, read_tied=False)]
    tied = sum(len(blocks.affine[i]) for i in acts if i not in bad)
    assert tied > 0 or which != "tsptw"
    for i in range(len(edges)):
        if i in bad:
            continue
        assert read[i].keys() == optimised[i].keys()
        for r, (lo, hi) in optimised[i].items():
            assert read[i][r] == pytest.approx((lo, hi), abs=1e-6), (i, r)


# c3's window closes at 6 but it is 9 from the depot: the trip there is infeasible in every state
EARLY_CLOSE = (("0", "100"), ("1", "40"), ("5", "30"), ("0", "6"))


@pytest.mark.parametrize("bound", BOUNDS)
@pytest.mark.parametrize("which", ["tsptw", "early", *PROGRAMS], ids=lambda p: getattr(p, "name", p))
def test_propagation_drops_only_blocks_infeasible_alone(which, bound):
    """_Blocks.plainly_infeasible (bound propagation, proven in exact numbers) finds blocks before any LP:
    each one it finds has no solution by its own LP, and on TSPTW with a window that closes too early
    it finds the trip that cannot reach it."""
    aut = {"tsptw": _tsptw_automaton, "early": lambda: _tsptw_automaton(EARLY_CLOSE)}.get(which, lambda: _automaton(which))()
    edges = [e for n in aut.nodes for e in (*n.eps, *n.acts)]
    found = timebounds._Blocks(edges, 0.0, bound).plainly_infeasible()
    for i in found:
        alone = timebounds._Blocks([edges[i]], 0.0, bound)
        assert alone.optimise({alone.col(0, NOW): 1.0}) is None, i
    if which == "early":
        assert found


def test_propagation_is_exact():
    """x <= 1/3 and x >= 1/3 hold together (floats would see 1/3 - 1/3 as a violation of about 1e-17 if
    they were trusted); x + y <= -1 with x, y >= 0 cannot, which takes one round to see."""
    third = Fraction(1, 3)
    lower, upper = [Fraction(-10)] * 2, [Fraction(10)] * 2
    assert not timebounds._propagate_box([({0: Fraction(1)}, third, False), ({0: Fraction(-3)}, Fraction(-1), False)],
                                         lower, upper)
    rows = [({0: Fraction(-1)}, Fraction(0), False), ({1: Fraction(-1)}, Fraction(0), False),
            ({0: Fraction(1), 1: Fraction(1)}, Fraction(-1), False)]
    assert timebounds._propagate_box(rows, lower, upper)
    assert not timebounds._propagate_box(rows[:2], lower, upper)


def test_the_time_bound_keeps_a_time_limit_while_it_gathers_the_rows():
    """time_bound asks the deadline per control state (TSPTW n60: 1 s of gathering rows without a check
    was part of a 30 s --time-limit overrun to 36.7 s at load 9)."""
    from tgolc.compiler.errors import TimeLimitReached

    from tests.cases import COMPILED_CASES
    from tests.support import ExpiresAfter
    case = next(c for c in COMPILED_CASES if c.id == "coffee")
    aut = compress(ground(load_model(case.program), horizon=case.horizon))
    assert timebounds.time_bound(aut, 9, ExpiresAfter.checks(1_000_000)) == timebounds.time_bound(aut, 9)
    with pytest.raises(TimeLimitReached):
        timebounds.time_bound(aut, 9, ExpiresAfter.checks(1))


def _float_rows(blocks, i: int) -> list[tuple[dict, float, bool]]:
    """Block i's rows as `_Blocks` holds them (column -> coefficient, rhs, equation), in their order."""
    out = []
    for A, b, owner, eq in ((blocks.A_ub, blocks.b_ub, blocks.ub_block, False), (blocks.A_eq, blocks.b_eq, blocks.eq_block, True)):
        for r in (r for r, blk in enumerate(owner) if blk == i):
            span = slice(A.indptr[r], A.indptr[r + 1])
            out.append((dict(zip(A.indices[span].tolist(), A.data[span].tolist())), float(b[r]), eq))
    return out


def _synthetic_edges() -> list:
    """Edges with what the corpus lacks: a register defined from itself (`r := 2 r + 1`: its row's own
    coefficient 1 - 2 = -1), one whose coefficient cancels (`s := s + 3`: 0), and a guard row whose constant
    is zero (its rhs must be 0.0, not -0.0)."""
    from tgolc.compiler.semantics.automaton import Eps, RAnd, Register, RLin
    from tgolc.compiler.semantics.ir import Var
    from tgolc.compiler.semantics.linear import Lin
    r, s = Register(Var("r", "number", "real"), 0), Register(Var("s", "number", "real"), 1)
    guard = RAnd((RLin(Lin({r: 1, NOW: -1}), "<="), RLin(Lin({s: Fraction(1, 3)}, Fraction(-2, 7)), "=")))
    return [Eps(0, 1, guard, ((r, Lin({r: 2}, 1)), (s, Lin({s: 1}, 3))), eid=0),
            Eps(1, 2, RAnd((RLin(Lin({r: -1}, 5), "<="),)), ((s, Lin({r: Fraction(-1, 3), s: 1}, Fraction(1, 3))),), eid=1)]


@pytest.mark.parametrize("which", ["tsptw", "synthetic", *PROGRAMS], ids=lambda p: getattr(p, "name", p))
def test_the_lp_rows_are_the_exact_rows_in_floats(which):
    """`_Blocks` writes each block's rows in floats straight from the edge (no Fraction negated): they must
    be `_block_rows`' exact rows, each number converted once (the same floats, bit for bit, sign of zero
    included), and every block's columns in the order its rows first mention its symbols."""
    edges = (_synthetic_edges() if which == "synthetic" else
             [e for n in (_tsptw_automaton() if which == "tsptw" else _automaton(which)).nodes for e in (*n.eps, *n.acts)])
    blocks = timebounds._Blocks(edges, 0.0, 1000.0)
    for i, e in enumerate(edges):
        rows = timebounds._block_rows(e)
        order = list(dict.fromkeys([NOW, *(s for coeffs, _, _ in rows for s in coeffs)]))
        assert [blocks.cols[(i, s)] for s in order] == sorted(c for (b, _), c in blocks.cols.items() if b == i)
        expected = [({blocks.cols[(i, s)]: float(v) for s, v in coeffs.items()}, float(rhs), eq) for coeffs, rhs, eq in rows]
        expected = [x for x in expected if not x[2]] + [x for x in expected if x[2]]  # A_ub's rows, then A_eq's
        got = _float_rows(blocks, i)
        assert [(sorted(c.items()), repr(b), eq) for c, b, eq in got] == \
               [(sorted(c.items()), repr(b), eq) for c, b, eq in expected], i
